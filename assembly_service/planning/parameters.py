"""Application parameters of a task, from the package (frames by name, offsets, lengths, pitch)."""
from __future__ import annotations

from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from assembly_service.package.models import (AssemblyPackage, FramedPose, InsertParameters, PlaceParameters,
                                             ScrewParameters, Task)
from assembly_service.planning.cell import CellConfig
from assembly_service.planning.errors import PlanningError
from assembly_service.planning.geometry import pose_matrix
from assembly_service.planning.skills import SkillSelectionRules
from skills.world import Pose, WorldFrame, matrix_to_wxyz

Vec3 = list[float]


class ApplicationParameters(BaseModel):
    model_config = ConfigDict(extra="forbid")

    grasp_frame: str
    moving_frame: str
    fixed_frame: str
    task_frame: str
    presentation_frame: str
    tool: str
    tcp_frame: str
    symmetry_frame: str | None = None
    assembly_direction: Vec3 = Field(description="assembly frame")
    direction_in_fixed_frame: Vec3 = Field(description="the assembly direction in fixed_frame's axes")
    hole_on: Literal["fixed", "moving"] = Field(default="fixed", description="which part carries the hole (or the "
                                                "internal thread); 'moving': a pulley onto a shaft, a nut onto a bolt")
    hole_frame: str | None = Field(default=None, description="the hole's (or internal thread's) feature frame: "
                                   "fixed_frame, or moving_frame when hole_on is 'moving'")
    insertion_axis: Vec3 | None = Field(default=None, description="the direction the moving part travels, in "
                                        "task_frame's axes (the task frame is on the moving part's mating feature: "
                                        "its hole when hole_on is 'moving')")
    engagement: float | None = Field(default=None, description="overlap of the mating features when assembled, m")
    travel: float | None = Field(default=None, description="how far the leading end travels from the mouth to its "
                                 "place, m: the engagement for a blind hole, more for a through-insertion")
    assembled_pose: FramedPose = Field(description="task_frame relative to fixed_frame when assembled")
    prehole_pose: FramedPose = Field(description="task_frame relative to fixed_frame before the guarded approach: "
                                     "the assembled pose backed off by approach_depth against the assembly direction")
    grasp_approach: Vec3 = Field(description="direction the TCP's z points when grasping, grasp frame axes "
                                 "(the frame's `approach`, else its z)")
    grasp_tcp_pose: FramedPose = Field(description="the TCP at the grasp, relative to grasp_frame")
    pregrasp_tcp_pose: FramedPose = Field(description="the TCP pregrasp_offset back along the approach, relative to "
                                          "grasp_frame")
    retract_tcp_pose: FramedPose = Field(description="the TCP retract_offset back along the approach, relative to "
                                         "grasp_frame")
    pregrasp_offset: float
    postgrasp_offset: float
    prehole_offset: float
    retract_offset: float
    approach_depth: float = Field(description="how far the moving frame is still out of its final pose at prehole, m: "
                                  "the travel plus prehole_offset")
    clearance_depth: float | None = Field(default=None, description="how far the moving frame is out of its final "
                                          "pose, against the assembly direction, where the transfer from the "
                                          "presentation ends: past every part already in place around the target "
                                          "(planning/clearance.py), at least approach_depth, m; None: at the prehole")
    guard_force_threshold: float
    guard_max_travel: float = Field(description="a guarded motion fails if no contact within this distance, m")
    insertion_length: float | None = None
    peg_diameter: float | None = None
    hole_diameter: float | None = None
    clearance: float | None = None
    pitch: float | None = None
    engagement_length: float | None = None
    turns: float | None = None
    nominal_diameter: float | None = None
    seat_normal: Vec3 | None = None
    contact_area: float | None = None


def _frame_in_assembly(pkg: AssemblyPackage, frame: str) -> np.ndarray:
    f = pkg.frame(frame)
    return pose_matrix(pkg.part(f.part).placement) @ pose_matrix(f.pose)


def _framed(T: np.ndarray, relative_to: str) -> FramedPose:
    return FramedPose(xyz=[float(c) + 0.0 for c in T[:3, 3]], wxyz=matrix_to_wxyz(T[:3, :3]), relative_to=relative_to)


def application_parameters(pkg: AssemblyPackage, task: Task, cell: CellConfig, rules: SkillSelectionRules,
                           tool: str, presentation_frame: str, clearance: float | None = None) -> ApplicationParameters:
    grasp = task.grasp_frame or f"{task.moving_part}_grasp"
    if grasp not in {f.name for f in pkg.frames}:
        raise PlanningError(f"task '{task.name}': no grasp_frame given and no frame '{grasp}' on part "
                            f"'{task.moving_part}'")
    T_fixed = _frame_in_assembly(pkg, task.fixed_frame)
    T_task = _frame_in_assembly(pkg, task.task_frame)
    rel = np.linalg.inv(T_fixed) @ T_task
    d_fixed = T_fixed[:3, :3].T @ np.asarray(task.assembly_direction, dtype=float)
    p = task.parameters
    engagement, travel = _engagement_and_travel(p)
    approach = travel + rules.prehole_offset
    pre = rel.copy()
    pre[:3, 3] -= d_fixed * approach
    part = pkg.part(task.moving_part)
    g = pkg.frame(grasp)
    tcp = WorldFrame(name=g.name, role="grasp", pose=Pose(xyz=g.pose.xyz, wxyz=g.pose.wxyz),
                     approach=g.approach).tcp_offset()  # the control layer's one definition

    def backed_off(distance: float) -> FramedPose:
        T = tcp.copy()
        T[:3, 3] = -distance * T[:3, 2]
        return _framed(T, grasp)

    extra: dict[str, object] = {}
    if not isinstance(p, PlaceParameters):
        axis = T_task[:3, :3].T @ np.asarray(task.assembly_direction, dtype=float)
        extra = {"hole_frame": task.moving_frame if task.hole_on == "moving" else task.fixed_frame,
                 "insertion_axis": [float(c) + 0.0 for c in axis], "engagement": engagement, "travel": travel}
    if isinstance(p, InsertParameters):
        extra |= {"insertion_length": p.insertion_length, "peg_diameter": p.peg_diameter,
                  "hole_diameter": p.hole_diameter, "clearance": p.clearance}
    elif isinstance(p, ScrewParameters):
        extra |= {"pitch": p.pitch, "engagement_length": p.engagement_length, "turns": p.engagement_length / p.pitch,
                  "nominal_diameter": p.nominal_diameter}
    else:
        extra = {"seat_normal": list(p.seat_normal), "contact_area": p.contact_area}
    return ApplicationParameters(
        grasp_frame=grasp, moving_frame=task.moving_frame, fixed_frame=task.fixed_frame, task_frame=task.task_frame,
        presentation_frame=presentation_frame, tool=tool, tcp_frame=cell.tool(tool).tcp_frame, hole_on=task.hole_on,
        symmetry_frame=part.symmetry.frame if part.symmetry else None,
        assembly_direction=[float(c) for c in task.assembly_direction],
        direction_in_fixed_frame=[float(c) + 0.0 for c in d_fixed], assembled_pose=_framed(rel, task.fixed_frame),
        prehole_pose=_framed(pre, task.fixed_frame), grasp_approach=[float(c) for c in tcp[:3, 2]],
        grasp_tcp_pose=backed_off(0.0), pregrasp_tcp_pose=backed_off(rules.pregrasp_offset),
        retract_tcp_pose=backed_off(rules.retract_offset), pregrasp_offset=rules.pregrasp_offset,
        postgrasp_offset=rules.postgrasp_offset, prehole_offset=rules.prehole_offset,
        retract_offset=rules.retract_offset, approach_depth=approach,
        clearance_depth=None if clearance is None else max(approach, clearance),
        guard_force_threshold=rules.guard_force_threshold, guard_max_travel=2.0 * rules.prehole_offset, **extra)


def _engagement_and_travel(p: InsertParameters | ScrewParameters | PlaceParameters) -> tuple[float, float]:
    """(engagement, travel), m; a package without a travel describes a blind hole: the travel is the engagement."""
    if isinstance(p, PlaceParameters):
        return 0.0, 0.0
    engagement = p.insertion_length if isinstance(p, InsertParameters) else p.engagement_length
    return engagement, p.travel if p.travel is not None else engagement


def grasp_in_part(pkg: AssemblyPackage, grasp: str) -> np.ndarray:
    return pose_matrix(pkg.frame(grasp).pose)
