"""What the viewer shows, folded from an execution's records (COMMON interface 3; pure, no viser).

`ViewState.apply(record)` advances the view by one record; `Timeline` folds a finished run up to any
time for playback. Records are plain dicts, exactly as the executor persists and the API streams them.
"""
from __future__ import annotations

import bisect
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Iterable

from skills.viewer.models import PlanSummary, summaries_from_execution

FINAL_STATUSES = ("succeeded", "failed", "aborted", "interrupted")
PLOT_WINDOW_S = 5.0           # seconds of force/torque history in the live plot
EVENT_LOG_LENGTH = 12


@dataclass
class TaskView:
    name: str
    skill: str
    status: str = "pending"    # pending | running | succeeded | failed | aborted
    attempts: int = 0


@dataclass
class ViewState:
    """The latest of everything an execution has said, plus the last seconds of force history."""

    plan: PlanSummary
    status: str = "queued"
    t: float = 0.0
    task: str | None = None
    state: str | None = None
    q: list[float] | None = None
    gripper_width: float = 0.0
    held: str | None = None
    parts: dict[str, dict[str, list[float]]] = field(default_factory=dict)
    wrench: list[float] = field(default_factory=lambda: [0.0] * 6)
    setpoint: list[float] | None = None
    contacts: list[dict[str, list[float]]] = field(default_factory=list)
    events: deque = field(default_factory=lambda: deque(maxlen=EVENT_LOG_LENGTH))
    history: deque = field(default_factory=deque)   # (t, wrench[6], setpoint[6] | None)
    tasks: dict[str, TaskView] = field(default_factory=dict)
    last_seq: int = -1
    samples: int = 0

    def __post_init__(self) -> None:
        if not self.tasks:
            self.tasks = {t.name: TaskView(t.name, t.skill) for t in self.plan.tasks}

    @property
    def finished(self) -> bool:
        return self.status in FINAL_STATUSES

    def apply(self, record: dict[str, Any]) -> None:
        kind = record.get("kind")
        self.last_seq = int(record.get("seq", self.last_seq + 1))
        if "t" in record and record["t"] is not None:
            self.t = float(record["t"])
        if kind == "status":
            self.status = str(record["status"])
            if self.finished:
                self._close_running_tasks()
            return
        self._enter(record.get("task"), record.get("state"))
        if kind == "sample":
            self._sample(record)
        elif kind == "event":
            self._event(record)

    def _enter(self, task: str | None, state: str | None) -> None:
        if task is not None and task != self.task:
            if self.task in self.tasks and self.tasks[self.task].status == "running":
                self.tasks[self.task].status = "succeeded"   # the executor moves on only after a success
            view = self.tasks.setdefault(task, TaskView(task, "?"))
            view.status, view.attempts = "running", max(view.attempts, 1)
            self.task = task
        if state is not None:
            self.state = state

    def _sample(self, r: dict[str, Any]) -> None:
        self.samples += 1
        self.q = list(r["q"])
        self.gripper_width = float(r.get("gripper_width", 0.0))
        self.held = r.get("held")
        self.parts = dict(r.get("parts") or {})
        self.wrench = list(r.get("wrench_task") or [0.0] * 6)
        self.setpoint = None if r.get("setpoint") is None else list(r["setpoint"])
        self.contacts = list(r.get("contacts") or [])
        self.history.append((self.t, self.wrench, self.setpoint))
        while self.history and self.history[0][0] < self.t - PLOT_WINDOW_S:
            self.history.popleft()

    def _event(self, r: dict[str, Any]) -> None:
        name = str(r.get("event", ""))
        values = r.get("values") or {}
        self.events.append((self.t, r.get("task"), r.get("state"), name, values))
        if name == "execution_started" and values.get("tasks"):
            self.plan = self.plan.merged(summaries_from_execution(values["tasks"]))
            for t in self.plan.tasks:
                self.tasks.setdefault(t.name, TaskView(t.name, t.skill)).skill = t.skill
        view = self.tasks.get(r.get("task") or "")
        if view is None:
            return
        if name in ("task_started", "recovery") and values.get("composed_skill"):
            view.skill = str(values["composed_skill"])
        if "attempt" in values:
            view.attempts = max(view.attempts, int(values["attempt"]))
        outcome = values.get("task_status") or _TASK_OUTCOME_EVENTS.get(name)
        if outcome is not None:
            view.status = str(outcome)

    def _close_running_tasks(self) -> None:
        for view in self.tasks.values():
            if view.status == "running":
                view.status = {"succeeded": "succeeded", "aborted": "aborted"}.get(self.status, "failed")


# event names that settle a task's status (values["task_status"], when present, wins)
_TASK_OUTCOME_EVENTS = {"task_started": "running", "recovery": "running", "task_succeeded": "succeeded",
                        "task_failed": "failed", "task_aborted": "aborted"}


def fold(plan: PlanSummary, records: Iterable[dict[str, Any]]) -> ViewState:
    state = ViewState(plan)
    for r in records:
        state.apply(r)
    return state


class Timeline:
    """A finished (or so-far) run for playback: the view at any time by folding its records up to it."""

    def __init__(self, plan: PlanSummary, records: list[dict[str, Any]]) -> None:
        self.plan = plan
        self.records = records
        self._times = []
        t = 0.0
        for r in records:  # status records carry no time: they belong to the time of the record before
            if r.get("t") is not None:
                t = float(r["t"])
            self._times.append(t)

    @property
    def start(self) -> float:
        return self._times[0] if self._times else 0.0

    @property
    def end(self) -> float:
        return self._times[-1] if self._times else 0.0

    def history(self, t0: float, t1: float) -> list[tuple[float, list[float], list[float] | None]]:
        """(t, wrench_task, setpoint) of the samples in [t0, t1], for the plots."""
        lo, hi = bisect.bisect_left(self._times, t0), bisect.bisect_right(self._times, t1)
        return [(self._times[i], r["wrench_task"], r.get("setpoint")) for i, r in enumerate(self.records[lo:hi], lo)
                if r.get("kind") == "sample"]

    def at(self, t: float) -> ViewState:
        n = bisect.bisect_right(self._times, t)
        return fold(self.plan, self.records[:max(n, 1)])
