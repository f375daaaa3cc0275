"""An execution's record stream: events, 50 Hz samples and status changes, in order (COMMON interface 3).

The executor appends; any number of readers iterate from the start and then follow live, blocking with a
timeout. A sink (e.g. a JSON-lines writer) sees every record as it is appended.
"""
from __future__ import annotations

import json
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

Record = dict[str, Any]
STATUSES = ("queued", "running", "paused", "succeeded", "failed", "aborted", "interrupted")
FINAL_STATUSES = ("succeeded", "failed", "aborted", "interrupted")


class RecordStream:
    def __init__(self, sink: Callable[[Record], None] | None = None, records: list[Record] | None = None) -> None:
        self._records: list[Record] = list(records or [])
        self._cond = threading.Condition()
        self._closed = False
        self._sink = sink

    def __len__(self) -> int:
        return len(self._records)

    @property
    def closed(self) -> bool:
        return self._closed

    def append(self, kind: str, **fields: Any) -> Record:
        with self._cond:
            rec = {"kind": kind, "seq": len(self._records), **fields}
            self._records.append(rec)
            if self._sink is not None:
                self._sink(rec)
            self._cond.notify_all()
        return rec

    def event(self, t: float, task: str | None, state: str | None, event: str, values: dict[str, Any]) -> Record:
        return self.append("event", t=round(t, 6), task=task, state=state, event=event, values=values)

    def status(self, status: str) -> Record:
        if status not in STATUSES:
            raise ValueError(f"unknown status '{status}'")
        return self.append("status", status=status)

    def close(self) -> None:
        with self._cond:
            self._closed = True
            self._cond.notify_all()

    def snapshot(self, kind: str | None = None) -> list[Record]:
        with self._cond:
            return [r for r in self._records if kind is None or r["kind"] == kind]

    def follow(self, start: int = 0, timeout: float | None = None) -> Iterator[Record]:
        """Every record from `start`, then each new one as it comes; ends when the stream is closed, or
        when nothing new came within `timeout` s (None: wait for ever)."""
        i = start
        while True:
            with self._cond:
                if i >= len(self._records) and not self._closed:
                    self._cond.wait_for(lambda: i < len(self._records) or self._closed, timeout)
                if i >= len(self._records):
                    return
                batch = self._records[i:]
            yield from batch
            i += len(batch)


class JsonLinesSink:
    """Appends each record to a JSON-lines file, flushed per record (a crash loses at most a partial line)."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self._file = self.path.open("a", encoding="utf-8")

    def __call__(self, rec: Record) -> None:
        self._file.write(json.dumps(rec, separators=(",", ":")) + "\n")
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def read_json_lines(path: Path) -> list[Record]:
    """The records of a JSON-lines log; a torn last line (a killed writer) is dropped."""
    out = []
    for line in Path(path).read_text(encoding="utf-8").splitlines():
        try:
            out.append(json.loads(line))
        except json.JSONDecodeError:
            break
    return out
