"""The ordered atomic steps of one task, with the work-cell steps (tool change, gripper) around them.

Targets are poses relative to named frames, resolved at run time against the world model:
`{"frame": F, "target": {"relative_to": R, "xyz": ..., "wxyz": ...}}` means "bring frame F to
that pose in frame R". The state-machine form of these steps belongs to the skills layer.
"""
from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict

from assembly_service.planning.cell import CellConfig
from assembly_service.planning.errors import PlanningError
from assembly_service.planning.parameters import ApplicationParameters
from assembly_service.planning.process import ProcessParameters
from assembly_service.planning.skills import SkillChoice, SkillSelectionRules
from skills.world import matrix_to_wxyz

IDENTITY = [1.0, 0.0, 0.0, 0.0]


class Step(BaseModel):
    model_config = ConfigDict(extra="forbid")

    skill: str
    kind: Literal["atomic", "cell"]
    purpose: str
    parameters: dict[str, Any]


def _target(relative_to: str, xyz: list[float], wxyz: list[float] = IDENTITY) -> dict[str, Any]:
    return {"relative_to": relative_to, "xyz": [float(c) + 0.0 for c in xyz], "wxyz": [float(c) + 0.0 for c in wxyz]}


def tool_change_steps(cell: CellConfig, current: str, new: str, rules: SkillSelectionRules) -> list[Step]:
    old_t, new_t = cell.tool(current), cell.tool(new)
    return [
        Step(skill="move_cartesian", kind="atomic", purpose=f"bring '{current}' to its stand",
             parameters={"frame": old_t.tcp_frame, "target": _target(old_t.stand_frame, [0, 0, 0]),
                         "speed": rules.move_speed}),
        Step(skill="detach_tool", kind="cell", purpose=f"leave '{current}' in the stand",
             parameters={"tool": current, "stand_frame": old_t.stand_frame}),
        Step(skill="move_cartesian", kind="atomic", purpose=f"go to '{new}' in its stand",
             parameters={"frame": cell.robot.flange_frame, "target": _target(new_t.stand_frame, [0, 0, 0]),
                         "speed": rules.move_speed}),
        Step(skill="attach_tool", kind="cell", purpose=f"take '{new}' from the stand",
             parameters={"tool": new, "stand_frame": new_t.stand_frame, "tcp_frame": new_t.tcp_frame}),
    ]


def task_steps(choice: SkillChoice, app: ApplicationParameters, process: ProcessParameters | None,
               cell: CellConfig, rules: SkillSelectionRules, grasp_in_part: np.ndarray) -> list[Step]:
    move = "move_cartesian_symmetric" if choice.symmetric_moves else "move_cartesian"
    sym = {"symmetry_frame": app.symmetry_frame} if choice.symmetric_moves else {}
    tool = cell.tool(app.tool)
    tcp = app.tcp_frame
    lifted = grasp_in_part[:3, 3] + np.array([0.0, 0.0, app.postgrasp_offset])
    steps = [
        Step(skill="open_gripper", kind="atomic", purpose="open before grasping",
             parameters={"tool": tool.name, "width": tool.max_opening}),
        Step(skill=move, kind="atomic", purpose="pregrasp: back off along the grasp approach",
             parameters={"frame": tcp, "target": app.pregrasp_tcp_pose.model_dump(), "speed": rules.move_speed,
                         **sym}),
        Step(skill=move, kind="atomic", purpose="grasp",
             parameters={"frame": tcp, "target": app.grasp_tcp_pose.model_dump(), "speed": rules.guard_speed, **sym}),
        Step(skill="close_gripper", kind="atomic", purpose="grasp the part",
             parameters={"tool": tool.name, "force": tool.grasp_force, "grasp_frame": app.grasp_frame}),
        Step(skill=move, kind="atomic", purpose="postgrasp: lift the part off its presentation",
             parameters={"frame": app.grasp_frame,
                         "target": _target(app.presentation_frame, list(lifted), matrix_to_wxyz(grasp_in_part[:3, :3])),
                         "speed": rules.move_speed, **sym}),
        Step(skill=move, kind="atomic", purpose="prehole: the task frame stands off the mating frame",
             parameters={"frame": app.task_frame, "target": app.prehole_pose.model_dump(),
                         "speed": rules.move_speed, **sym}),
        Step(skill="guarded_cartesian", kind="atomic", purpose="guarded approach until contact",
             parameters={"frame": app.task_frame, "relative_to": app.fixed_frame,
                         "direction": app.direction_in_fixed_frame, "speed": rules.guard_speed,
                         "force_threshold": app.guard_force_threshold, "max_travel": app.guard_max_travel}),
    ]
    if choice.skill == "grasp_and_insert":
        if process is None:
            raise PlanningError(f"grasp_and_insert for '{app.task_frame}' needs process parameters")
        steps.append(Step(skill="cylinder_insert", kind="atomic", purpose="force-controlled insertion",
                          parameters={"task_frame": app.task_frame, "relative_to": app.fixed_frame,
                                      "direction": app.direction_in_fixed_frame,
                                      "force_setpoint": process.insertion_force,
                                      "dither_amplitude": process.dither_amplitude,
                                      "dither_frequency": rules.dither_frequency,
                                      "insertion_length": app.insertion_length}))
    elif choice.skill == "grasp_and_insert_position":
        steps.append(Step(skill="move_cartesian", kind="atomic", purpose="position-controlled insertion",
                          parameters={"frame": app.task_frame, "target": app.assembled_pose.model_dump(),
                                      "speed": rules.position_insertion_speed}))
    elif choice.skill == "grasp_and_screw":
        steps.append(Step(skill="screw_insert", kind="atomic", purpose="screw in",
                          parameters={"task_frame": app.task_frame, "relative_to": app.fixed_frame,
                                      "direction": app.direction_in_fixed_frame, "pitch": app.pitch,
                                      "turns": app.turns, "engagement_length": app.engagement_length,
                                      "torque_limit": rules.screw_torque_limit}))
    steps += [
        Step(skill="open_gripper", kind="atomic", purpose="release the part",
             parameters={"tool": tool.name, "width": tool.max_opening}),
        Step(skill="move_cartesian", kind="atomic", purpose="retract along the grasp approach",
             parameters={"frame": tcp, "target": app.retract_tcp_pose.model_dump(), "speed": rules.move_speed}),
    ]
    return steps
