"""Bind a library composed skill to a task: the one description of what will run.

The skills layer's library (`skills/composed/library/*.json`) holds each machine with its parameters
unbound; here the task's application parameters (frames by name, offsets as poses relative to named
frames, lengths) and process parameters (fuzzy force and dither) fill them in, and the bound machine is
checked against the frames of the package and the cell.
"""
from __future__ import annotations

from assembly_service.planning.cell import CellConfig
from assembly_service.planning.errors import PlanningError
from assembly_service.planning.parameters import ApplicationParameters
from assembly_service.planning.process import ProcessParameters
from assembly_service.planning.skills import SkillChoice, SkillSelectionRules
from skills import composed
from skills.composed import ComposedSkillError, ComposedSkillSpec
from skills.world import Pose

STAND_CLEARANCE = 0.10   # m the flange stays above a tool stand before docking
SEAT_FRACTION = 0.98     # the seat push stops at this share of |F_z,des| (the force rises ~0.2 N a step at the bottom)


def _pose(p) -> dict:
    return {"xyz": [float(c) for c in p.xyz], "wxyz": [float(c) for c in p.wxyz]}


def _backed_off(grasp_tcp: Pose, distance: float) -> dict:
    T = grasp_tcp.matrix()
    T[:3, 3] = T[:3, 3] - distance * T[:3, 2]
    return _pose(Pose.from_matrix(T))


def _clearance_pose(app: ApplicationParameters) -> dict:
    """The task frame, relative to the fixed frame, where the transfer ends: the assembled pose backed off by the
    clearance depth against the assembly direction (the prehole pose when there is nothing to pass over)."""
    if app.clearance_depth is None or app.clearance_depth <= app.approach_depth:
        return _pose(app.prehole_pose)
    xyz = [a - app.clearance_depth * d for a, d in zip(app.assembled_pose.xyz, app.direction_in_fixed_frame)]
    return {"xyz": [float(c) + 0.0 for c in xyz], "wxyz": [float(c) for c in app.assembled_pose.wxyz]}


def task_machine(choice: SkillChoice, app: ApplicationParameters, process: ProcessParameters | None,
                 rules: SkillSelectionRules, task: str) -> ComposedSkillSpec:
    """The library entry `choice.skill` with this task's parameters bound."""
    grasp_tcp = Pose(xyz=app.grasp_tcp_pose.xyz, wxyz=app.grasp_tcp_pose.wxyz)
    values: dict = {
        "grasp_frame": app.grasp_frame, "task_frame": app.task_frame, "fixed_frame": app.fixed_frame,
        "pregrasp_offset": _pose(app.pregrasp_tcp_pose), "grasp_offset": _pose(app.grasp_tcp_pose),
        "postgrasp_offset": _backed_off(grasp_tcp, app.postgrasp_offset), "retract_offset": _pose(app.retract_tcp_pose),
        "prehole_offset": _pose(app.prehole_pose), "clearance_offset": _clearance_pose(app),
        "symmetric": choice.symmetric_moves,
        "move_speed": rules.move_speed, "guard_speed": rules.guard_speed,
        "guard_force_threshold": app.guard_force_threshold, "guard_max_travel": app.guard_max_travel,
    }
    if choice.skill == "grasp_and_insert":
        if process is None:
            raise PlanningError(f"task '{task}': grasp_and_insert needs process parameters")
        values |= {"insertion_force": process.insertion_force, "dither_amplitude": process.dither_amplitude,
                   "dither_frequency": rules.dither_frequency, "insertion_length": app.travel or app.insertion_length,
                   "seat_force": SEAT_FRACTION * abs(process.insertion_force),
                   # where the task frame sits below the hole frame when seated (the CAD assembled pose)
                   "seat_depth": -float(app.assembled_pose.xyz[2])}
    elif choice.skill == "grasp_and_insert_position":
        values |= {"assembled_offset": _pose(app.assembled_pose), "insertion_speed": rules.position_insertion_speed}
    elif choice.skill == "grasp_and_screw":
        values |= {"pitch": app.pitch, "engagement_length": app.travel or app.engagement_length,
                   "final_torque": rules.screw_torque_limit}
    return _bind(choice.skill, values, task)


def tool_change_machine(cell: CellConfig, current: str, new: str, rules: SkillSelectionRules,
                        task: str) -> ComposedSkillSpec:
    """The library's tool_change between two tools of the cell, flange to each stand frame."""
    above = {"xyz": [0.0, 0.0, STAND_CLEARANCE], "wxyz": [0.0, 1.0, 0.0, 0.0]}
    dock = {"xyz": [0.0, 0.0, 0.0], "wxyz": [0.0, 1.0, 0.0, 0.0]}
    return _bind("tool_change", {"old_tool": current, "new_tool": new, "old_stand": cell.tool(current).stand_frame,
                                 "new_stand": cell.tool(new).stand_frame, "above_stand": above, "stand_offset": dock,
                                 "move_speed": rules.move_speed}, task)


def _bind(name: str, values: dict, task: str) -> ComposedSkillSpec:
    try:
        machine = composed.get(name).bind(values)
    except ComposedSkillError as exc:
        raise PlanningError(f"task '{task}': {exc}") from None
    if machine.unbound():
        raise PlanningError(f"task '{task}': composed skill '{name}' leaves {', '.join(machine.unbound())} unbound")
    return machine


def check_frames(machine: ComposedSkillSpec, frames: set[str], task: str) -> None:
    try:
        machine.check_frames(frames)
    except ComposedSkillError as exc:
        raise PlanningError(f"task '{task}': {exc}") from None

