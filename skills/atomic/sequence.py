"""Fixed chains of atomic skills for the control tests, the control benchmark and the recorded trace only.

What runs a plan is the composed-skill state machine (`skills/composed/`, run by `skills/executor/`); this
is the happy path of grasp_and_insert / grasp_and_place as a list, run until the first failure event, so the
control layer can be tested and benchmarked without the machines.
"""
from __future__ import annotations

from skills.atomic import library as L
from skills.atomic.runner import SkillResult, SkillRunner
from skills.atomic.spec import AtomicSkillSpec
from skills.world import Pose, WorldModel

PREGRASP = 0.10   # m back along the approach
PREHOLE = 0.02    # m above the mouth


def _frame(world: WorldModel, name: str):
    part, _ = world.frame_owner(name)
    return next(f for f in part.frames if f.name == name)


def grasp_specs(world: WorldModel, grasp_frame: str, grasp_offset: Pose | None = None) -> list[AtomicSkillSpec]:
    """pregrasp → grasp → close → postgrasp. `grasp_offset` (TCP axes) models a bad grasp."""
    frame = _frame(world, grasp_frame)
    goal, off = L.grasp_goal(frame)
    if grasp_offset is not None:
        off = Pose.from_matrix(off.matrix() @ grasp_offset.matrix())
    pre_goal, pre = L.grasp_goal(frame, PREGRASP)
    return [L.move_cartesian(pre_goal, pre, symmetric=True, name="pregrasp"),
            L.move_cartesian(goal, off, symmetric=True, name="grasp"),
            L.close_gripper(),
            L.move_cartesian(pre_goal, pre, symmetric=True, name="postgrasp")]


def insert_specs(task_frame: str, hole_frame: str, depth: float, insertion_force: float, dither_amplitude: float,
                 **insert_kw) -> list[AtomicSkillSpec]:
    """prehole → guarded_cartesian → cylinder_insert (depth counted from the mouth)."""
    return [L.move_cartesian(hole_frame, L.above(PREHOLE), frame=task_frame, symmetric=True, name="prehole"),
            L.guarded_cartesian(frame=task_frame, max_travel=PREHOLE + 0.02),
            L.cylinder_insert(task_frame, insertion_force, dither_amplitude, depth=depth, hole_frame=hole_frame,
                              **insert_kw)]


def run_chain(runner: SkillRunner, specs: list[AtomicSkillSpec], last_duration: float | None = None) -> list[SkillResult]:
    """Run specs in order until one ends in failure; `last_duration` keeps the last one running that long."""
    results = []
    for i, spec in enumerate(specs):
        last = i == len(specs) - 1
        if last and last_duration is not None:
            results.append(runner.run(spec, stop_on_event=False, duration=last_duration))
        else:
            results.append(runner.run(spec))
        if not results[-1].ok:
            break
    return results
