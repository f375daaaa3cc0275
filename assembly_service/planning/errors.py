"""Errors of the planning layer; each message names the tasks, parts or frames at fault."""
from __future__ import annotations

from collections.abc import Sequence


class PlanningError(Exception):
    """Base class of every error the planner raises on purpose."""


class PrecedenceCycleError(PlanningError):
    """No feasible sequence: the precedence relations form a cycle."""

    def __init__(self, tasks: Sequence[str], parts: Sequence[str], detail: str = ""):
        self.tasks = list(tasks)
        self.parts = list(parts)
        msg = (f"precedence cycle: no feasible sequence; tasks {' -> '.join(self.tasks + self.tasks[:1])}"
               f" (parts {', '.join(self.parts)})")
        super().__init__(msg + (f": {detail}" if detail else ""))


class BlockedTaskError(PlanningError):
    """A task's moving part cannot leave its assembled pose: a part that never moves is in the way,
    or its own mating part interferes with it deeper than the sweep tolerance."""

    def __init__(self, task: str, part: str, blockers: Sequence[str], direction: Sequence[float],
                 mate: str | None = None, free_directions: Sequence[Sequence[float]] = ()):
        self.task = task
        self.part = part
        self.blockers = list(blockers)
        self.direction = [float(c) for c in direction]
        self.mate = mate
        self.free_directions = [[float(c) for c in v] for v in free_directions]
        d = ", ".join(f"{c:g}" for c in self.direction)
        why = []
        static = [b for b in self.blockers if b != mate]
        if static:
            why.append(f"blocked by {', '.join(repr(b) for b in static)}, which no task moves")
        if mate is not None and mate in self.blockers:
            why.append(f"it interferes with its own mating part '{mate}' beyond the tolerance")
        if self.free_directions:
            alt = ", ".join("(" + ", ".join(f"{c:g}" for c in v) + ")" for v in self.free_directions)
            why.append(f"with everything else in place it could leave along {alt}")
        super().__init__(f"task '{task}': part '{part}' cannot be removed along ({d}), the reverse of its assembly "
                         f"direction; " + "; ".join(why))
