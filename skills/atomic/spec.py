"""Declarative atomic-skill specifications (the eTaSL-script analogue), as pydantic models.

A spec names its configuration parameters; any numeric field may instead hold "$name" to read a
parameter, so one spec serves every part. Frames are named and resolved against the world at run
time: robot frames (`tcp`, `flange`, `ft_sensor`), part frames, and the frames of the held part.
"""
from __future__ import annotations

import re
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from skills.world import Pose

SCHEMA_VERSION = "1.1"  # 1.1: monitors seated, tipped, jammed (with tolerance, hold, torque_threshold); 1.0 loads as is
ParamRef = Annotated[str, Field(pattern=r"^\$[A-Za-z_][A-Za-z0-9_]*$", description="a parameter, as $name")]
Num = float | ParamRef
Vec = Annotated[list[Num], Field(min_length=1, max_length=6)] | Num  # a scalar is broadcast


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FrameRef(_M):
    """A named world/robot frame, optionally offset in its own axes (e.g. pregrasp 0.1 m back along z).

    The name "@start" is the moved frame's own pose when the skill starts (hold still)."""

    frame: str = Field(min_length=1)
    offset: Pose | None = Field(default=None, description="applied in `frame`'s axes")


class OutputSpec(_M):
    """An output function e(q) of the moved frame `frame`.

    frame_position / frame_orientation / frame_axis: pose errors against `goal` (equality or set);
    task_twist: the frame's twist in its own axes (velocity constraints, force control);
    world_twist: its twist in base axes (Cartesian speed limits).
    """

    type: Literal["frame_position", "frame_orientation", "frame_axis", "task_twist", "world_twist"]
    frame: str = Field("tcp", min_length=1)
    goal: FrameRef | None = None
    axes: list[Annotated[int, Field(ge=0, le=5)]] | None = Field(default=None, description="rows kept, 0-5 = vx..wz")

    @model_validator(mode="after")
    def _goal(self) -> "OutputSpec":
        if self.type.startswith("frame_") and self.goal is None:
            raise ValueError(f"output '{self.type}' needs a goal frame")
        return self


class DitherSpec(_M):
    """Sinusoidal torque setpoints about the task x and y axes, in quadrature."""

    amplitude: Num = Field(description="N m (from the fuzzy inference)")
    frequency: Num = Field(description="Hz")


class AdmittanceSpec(_M):
    """Damping force control, paper 7 eqs. (49)-(51): ė_d = K ⊙ (w_meas − w_des) per task-frame axis."""

    gains: Vec = Field(description="[K_f x3 (m/(N s)), K_τ x3 (rad/(N m s))]")
    setpoint: Vec = Field(description="desired wrench on the held part in the task frame [f; τ], N and N m")
    feedforward: Vec | None = Field(default=None, description="twist added to ė_d, task axes (e.g. a screw's turn rate)")
    dither: DitherSpec | None = None
    rotational_stiffness: Num | Literal["grasp"] = Field(default=0.0, description=(
        "K_θ, N m/rad: ω_d gets −K_τ·K_θ·log(R_startᵀR), a pull back to the frame's orientation at the "
        "skill's start (drag and wedging need it; 0: none; \"grasp\": the stiffness of the runner's grasp "
        "model, from the gripper's parameters)"))


class ConstraintSpec(_M):
    name: str = Field(min_length=1)
    kind: Literal["equality", "set", "velocity_equality", "velocity_set"]
    output: OutputSpec
    gain: Num = 1.0
    hard: bool = False
    weight: Num = 1.0
    lower: Vec | None = Field(default=None, description="e_l (set) or ė_l (velocity_set)")
    upper: Vec | None = Field(default=None, description="e_u (set) or ė_u (velocity_set)")
    target: Vec | None = Field(default=None, description="ė_d (velocity_equality), constant")
    admittance: AdmittanceSpec | None = Field(default=None, description="ė_d from the F/T input (velocity_equality)")

    @model_validator(mode="after")
    def _fields(self) -> "ConstraintSpec":
        if self.kind in ("set", "velocity_set") and self.lower is None and self.upper is None:
            raise ValueError(f"constraint '{self.name}': a {self.kind} constraint needs lower and/or upper")
        if self.kind == "velocity_equality" and (self.target is None) == (self.admittance is None):
            raise ValueError(f"constraint '{self.name}': give exactly one of target or admittance")
        return self


MonitorType = Literal[
    "pose_reached",    # moved frame within position/angle tolerance of goal (angle about z ignored if symmetric)
    "force_above",     # |f| of the task-frame wrench above threshold
    "wrench_above",    # |f| > threshold or |τ| > torque_threshold (safety)
    "travel_above",    # moved frame travelled further than threshold from its start
    "depth_reached",   # moved frame ≥ threshold below `goal` (along −z_goal), or advanced along its start z
    "stalled",         # advanced less than `threshold` along z (the goal's, else the start's) over `duration` s, before depth
    "seated",          # no more than `tolerance` short of `depth` below `goal`, axial force within `threshold` (relative) of
                       # `setpoint` for `hold` s
    "tipped",          # the moved frame's z more than `angle_tolerance` from the hole's axis (−z of `goal`)
    "jammed",          # advanced less than `threshold` along the hole's axis over `duration` s, before `depth`,
                       # with lateral force above `force_threshold` or lateral torque above `torque_threshold`
    "torque_above",    # |τ_z| above threshold
    "torque_above_before_depth",  # |τ_z| above threshold while advanced < `depth` (cross-thread)
    "torque_above_at_depth",  # |τ_z| above threshold with the moved frame ≥ `depth` below `goal` (screwed home)
    "off_axis",        # the moved frame's origin more than `threshold` m radially off the goal's z axis
    "drop_detected",   # an axial advance of ≥ threshold within `duration` s (thread start found)
    "gripper_done",    # the gripper finished its motion
    "grasp_missed",    # the gripper closed on no part's grasp frame
    "timeout",         # the skill ran longer than `duration`
]


class MonitorSpec(_M):
    event: str = Field(min_length=1, description="the event name raised")
    outcome: Literal["success", "failure"]
    type: MonitorType
    frame: str = "tcp"
    goal: FrameRef | None = None
    threshold: Num | None = None
    torque_threshold: Num | None = None
    angle_tolerance: Num | None = None
    symmetric: bool = False
    duration: Num | None = None
    depth: Num | None = None
    tolerance: Num | None = Field(default=None, description="seated: depth tolerance, m")
    hold: Num | None = Field(default=None, description="seated: how long the force must stay in band, s")
    setpoint: Num | None = Field(default=None, description="seated: the axial force set-point, N")
    force_threshold: Num | None = Field(default=None, description="jammed: lateral force, N")
    after: Num = Field(0.0, description="armed only after this many seconds")


class AtomicSkillSpec(_M):
    schema_version: Literal["1.0", "1.1"] = SCHEMA_VERSION
    name: str = Field(min_length=1)
    skill: Literal["move_cartesian", "move_cartesian_symmetric", "guarded_cartesian", "cylinder_insert",
                   "screw_insert", "open_gripper", "close_gripper"]
    parameters: dict[str, float | str | list[float]] = {}
    gripper: Literal["open", "close"] | None = Field(default=None, description="gripper command at start")
    phases: list["PhaseSpec"] | None = Field(default=None, description="sequential constraint sets (screw_insert)")
    constraints: list[ConstraintSpec] = []
    inputs: list[Literal["wrench", "time", "joint_position"]] = ["joint_position"]
    outputs: list[str] = Field(default=["t", "q"], description="logged signals")
    monitors: list[MonitorSpec] = []
    max_duration: Num = 30.0

    @model_validator(mode="after")
    def _refs(self) -> "AtomicSkillSpec":
        missing = sorted(set(_param_refs(self.model_dump(exclude={"parameters"}))) - set(self.parameters))
        if missing:
            raise ValueError(f"skill '{self.name}': undefined parameter(s) {', '.join('$' + m for m in missing)}")
        if not self.monitors and not self.phases:
            raise ValueError(f"skill '{self.name}': needs at least one monitor")
        return self

    def resolved(self) -> "AtomicSkillSpec":
        """A copy with every $name replaced by its parameter value."""
        data = _substitute(self.model_dump(exclude={"parameters"}), self.parameters)
        return AtomicSkillSpec(**data, parameters=self.parameters)


class PhaseSpec(_M):
    """One stage of a multi-stage skill: its constraints, and the monitors that end it (`next` goes on)."""

    name: str
    constraints: list[ConstraintSpec]
    monitors: list[MonitorSpec]


AtomicSkillSpec.model_rebuild()


def _param_refs(node: Any) -> list[str]:
    if isinstance(node, str) and re.fullmatch(r"\$[A-Za-z_][A-Za-z0-9_]*", node):
        return [node[1:]]
    if isinstance(node, dict):
        return [r for v in node.values() for r in _param_refs(v)]
    if isinstance(node, list):
        return [r for v in node for r in _param_refs(v)]
    return []


def _substitute(node: Any, params: dict[str, Any]) -> Any:
    if isinstance(node, str) and re.fullmatch(r"\$[A-Za-z_][A-Za-z0-9_]*", node):
        return params[node[1:]]
    if isinstance(node, dict):
        return {k: _substitute(v, params) for k, v in node.items()}
    if isinstance(node, list):
        return [_substitute(v, params) for v in node]
    return node
