"""A progress bar with an ETA on stderr (redrawn in place on a terminal, a line per 10 % otherwise)."""
from __future__ import annotations

import sys
import time
from typing import TextIO


def _clock(seconds: float) -> str:
    s = int(round(seconds))
    return f"{s // 3600}:{s // 60 % 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


class Progress:
    def __init__(self, total: int, done: int = 0, label: str = "trials", stream: TextIO | None = None,
                 width: int = 28, enabled: bool = True) -> None:
        self.total, self.done, self.start_done = total, done, done
        self.failed = 0
        self.label, self.width, self.enabled = label, width, enabled
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.monotonic()
        self._last_decile = -1

    def line(self) -> str:
        frac = self.done / self.total if self.total else 1.0
        fill = int(round(frac * self.width))
        ran, elapsed = self.done - self.start_done, time.monotonic() - self.t0
        per_s = ran / elapsed if elapsed > 0 else 0.0
        eta = _clock((self.total - self.done) / per_s) if per_s > 0 else "?"
        return (f"[{'#' * fill}{'.' * (self.width - fill)}] {self.done}/{self.total} {self.label}, "
                f"{self.failed} failed, {per_s:.2f}/s, ETA {eta}")

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += not ok
        if not self.enabled:
            return
        if self.tty:
            self.stream.write("\r" + self.line())
        elif (decile := int(10 * self.done / max(self.total, 1))) != self._last_decile or self.done == self.total:
            self._last_decile = decile
            self.stream.write(self.line() + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled and self.tty:
            self.stream.write("\n")
            self.stream.flush()
