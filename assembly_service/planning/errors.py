"""Errors of the planning layer; each message names the tasks, parts or frames at fault."""
from __future__ import annotations

from collections.abc import Mapping, Sequence

AT_THE_START = 1e-4  # m: a removal path that meets the mate within this travel met it in the assembled pose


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
    or its removal path runs into its own mating part deeper than the sweep tolerance.

    `mate_probe` (m): `gap` between the two in the assembled pose, `contact_after` (the travel before the
    path meets the mate) and `depth` (how far the part would have to shrink to pass)."""

    def __init__(self, task: str, part: str, blockers: Sequence[str], direction: Sequence[float],
                 mate: str | None = None, free_directions: Sequence[Sequence[float]] = (),
                 mate_probe: Mapping[str, float] | None = None):
        self.task = task
        self.part = part
        self.blockers = list(blockers)
        self.direction = [float(c) + 0.0 for c in direction]
        self.mate = mate
        self.free_directions = [[float(c) + 0.0 for c in v] for v in free_directions]
        self.mate_probe = dict(mate_probe) if mate_probe else None
        d = ", ".join(f"{c:g}" for c in self.direction)
        why = []
        static = [b for b in self.blockers if b != mate]
        if static:
            why.append(f"blocked by {', '.join(repr(b) for b in static)}, which no task moves")
        if mate is not None and mate in self.blockers:
            why.append(_mate_reason(mate, self.mate_probe))
        if self.free_directions:
            alt = ", ".join("(" + ", ".join(f"{c:g}" for c in v) + ")" for v in self.free_directions)
            why.append(f"with everything else in place it could leave along {alt}")
        super().__init__(f"task '{task}': part '{part}' cannot be removed along ({d}), the reverse of its assembly "
                         f"direction; " + "; ".join(why))


def _mate_reason(mate: str, probe: Mapping[str, float] | None) -> str:
    if probe is None:
        return f"it interferes with its own mating part '{mate}' beyond the tolerance"
    mm = {k: v * 1e3 for k, v in probe.items()}
    depth = f"{'at least ' if probe.get('depth_capped') else ''}{mm['depth']:.2f} mm"
    if probe["contact_after"] > AT_THE_START:
        apart = f"; the parts are {mm['gap']:.2f} mm apart when assembled" if probe["gap"] > AT_THE_START else ""
        return (f"its removal path hits its own mating part '{mate}' after {mm['contact_after']:.2f} mm of travel, "
                f"{depth} deep (the part would have to be that much narrower to pass){apart}")
    return f"it interferes with its own mating part '{mate}' by {depth} in the assembled pose, beyond the tolerance"


class SubassemblyError(PlanningError):
    """A task needs its fixed part in place, but that part can only be placed after the task's own part:
    the two would have to be joined first, off the assembly, and the plan is linear (one robot, one assembly)."""

    def __init__(self, task: str, part: str, fixed_part: str, fixed_task: str, path: Sequence[str]):
        self.task, self.part, self.fixed_part, self.fixed_task = task, part, fixed_part, fixed_task
        self.tasks = list(dict.fromkeys([task, *path]))
        self.parts = [part, fixed_part]
        super().__init__(f"task '{task}' puts '{part}' onto '{fixed_part}', but '{fixed_part}' can only be "
                         f"placed (by '{fixed_task}') after '{part}' is in: "
                         f"{' before '.join(repr(p) for p in path)} by the blocking relations. That needs "
                         f"'{part}' and '{fixed_part}' joined first as a subassembly; a linear plan (one "
                         f"robot, one assembly) does not do that")
