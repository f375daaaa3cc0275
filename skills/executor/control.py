"""Pause, resume, step (one transition), abort and speed of a running execution, from any thread."""
from __future__ import annotations

import threading
import time
from typing import Literal

from skills.executor.exceptions import ControlConflict

Command = Literal["pause", "resume", "step", "abort"]


class Control:
    """The executor polls `checkpoint()` every control step and `transition_done()` after each transition."""

    def __init__(self, speed: float = 0.0) -> None:
        self._cond = threading.Condition()
        self.paused = False
        self.aborted = False
        self.finished = False
        self._step_budget = 0
        self.set_speed(speed)
        self._pace_wall = time.monotonic()
        self._pace_sim = 0.0

    # -- commands (any thread) -------------------------------------------------------------------
    def command(self, cmd: Command) -> None:
        with self._cond:
            if self.finished or self.aborted:
                raise ControlConflict(f"cannot {cmd}: the execution has already ended")
            if cmd == "pause":
                if self.paused:
                    raise ControlConflict("cannot pause: the execution is already paused")
                self.paused = True
            elif cmd == "resume":
                if not self.paused:
                    raise ControlConflict("cannot resume: the execution is not paused")
                self.paused, self._step_budget = False, 0
                self._restart_pace()
            elif cmd == "step":
                if not self.paused:
                    raise ControlConflict("cannot step: pause the execution first")
                self._step_budget = 1
                self._restart_pace()
            elif cmd == "abort":
                self.aborted = True
            else:
                raise ControlConflict(f"unknown command '{cmd}'")
            self._cond.notify_all()

    def set_speed(self, speed: float) -> None:
        """1: real time, 5: five times real time, 0: as fast as possible."""
        if speed < 0:
            raise ControlConflict("speed must be >= 0 (0: as fast as possible)")
        with self._cond:
            self.speed = float(speed)
            self._restart_pace()

    # -- executor side ---------------------------------------------------------------------------
    def _restart_pace(self, sim_t: float | None = None) -> None:
        self._pace_wall = time.monotonic()
        self._pace_sim = getattr(self, "_sim_t", 0.0) if sim_t is None else sim_t

    def checkpoint(self, sim_t: float) -> bool:
        """Block while paused (with no step granted); keep the pace; True when aborted."""
        self._sim_t = sim_t
        if self.paused and self._step_budget == 0:
            with self._cond:
                self._cond.wait_for(lambda: not self.paused or self._step_budget > 0 or self.aborted)
                self._restart_pace(sim_t)
        if self.speed > 0:
            ahead = (sim_t - self._pace_sim) / self.speed - (time.monotonic() - self._pace_wall)
            if ahead > 0.002:
                time.sleep(ahead)
        return self.aborted

    def transition_done(self) -> None:
        with self._cond:
            if self._step_budget > 0:
                self._step_budget -= 1

    def finish(self) -> None:
        with self._cond:
            self.finished = True
            self._cond.notify_all()
