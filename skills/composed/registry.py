"""The atomic skills a composed-skill state may run: each one's spec builder, its events and its frame arguments.

The events are those of the builder's monitors (a test checks the table against the built specs), plus
`state_timeout`, which the executor raises for any state that outlives its `timeout`.
"""
from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass

from skills.atomic import library as L
from skills.atomic.spec import AtomicSkillSpec

STATE_TIMEOUT = "state_timeout"
ROBOT_FRAMES = ("tcp", "flange", "ft_sensor", "@start")


@dataclass(frozen=True)
class AtomicEntry:
    build: Callable[..., AtomicSkillSpec]
    success: tuple[str, ...]
    failure: tuple[str, ...]
    frame_arguments: tuple[str, ...]
    signature_of: Callable | None = None  # the function whose keywords `build` passes on (for **kw builders)
    fixed: tuple[str, ...] = ()           # keywords `build` sets itself

    @property
    def events(self) -> tuple[str, ...]:
        return self.success + self.failure + (STATE_TIMEOUT,)

    @property
    def failures(self) -> tuple[str, ...]:
        return self.failure + (STATE_TIMEOUT,)

    def arguments(self) -> set[str]:
        """The builder's keyword arguments (a state's `parameters` may name only these)."""
        return {n for n, p in self._signature().items()
                if p.kind is not inspect.Parameter.VAR_KEYWORD and n not in ("name", *self.fixed)}

    def required(self) -> set[str]:
        return {n for n, p in self._signature().items() if p.default is inspect.Parameter.empty
                and p.kind is not inspect.Parameter.VAR_KEYWORD and n not in self.fixed}

    def _signature(self) -> dict[str, inspect.Parameter]:
        return dict(inspect.signature(self.signature_of or self.build).parameters)


ATOMIC_SKILLS: dict[str, AtomicEntry] = {
    "move_cartesian": AtomicEntry(L.move_cartesian, ("reached",), ("timeout", "collision"), ("goal", "frame")),
    "move_cartesian_symmetric": AtomicEntry(L.move_cartesian_symmetric, ("reached",), ("timeout", "collision"),
                                            ("goal", "frame"),
                                            signature_of=L.move_cartesian, fixed=("symmetric",)),
    "guarded_cartesian": AtomicEntry(L.guarded_cartesian, ("contact",), ("too_far",), ("frame",)),
    "cylinder_insert": AtomicEntry(L.cylinder_insert, ("inserted",), ("safety_wrench", "tipped", "jammed", "stalled",
                                                                      "timeout"),
                                   ("frame", "hole_frame")),
    "screw_insert": AtomicEntry(L.screw_insert, ("engaged", "torque_reached", "stroke_done", "search_stroke_done"),
                                ("cross_thread", "not_engaged", "thread_start_not_found", "safety_wrench", "timeout"),
                                ("frame", "hole_frame")),
    "open_gripper": AtomicEntry(L.open_gripper, ("gripper_opened",), ("timeout",), ("frame",),
                                signature_of=L.gripper, fixed=("close",)),
    "close_gripper": AtomicEntry(L.close_gripper, ("gripper_closed",), ("grasp_missed", "timeout"), ("frame",),
                                 signature_of=L.gripper, fixed=("close",)),
}
