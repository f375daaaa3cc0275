"""The robot cell: robot, base pose, tools and where parts are presented, as named frames.

Plans reference these frames by name; the package itself never holds robot-base coordinates.
The compressor's default cell is the YAML file next to this module.
"""
from __future__ import annotations

import functools
from pathlib import Path
from typing import Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, model_validator

from assembly_service.package.models import FramedPose, Name
from assembly_service.planning.errors import PlanningError

SCHEMA_VERSION = "1.1"  # 1.1 adds the optional `rulebase` and `gravity`; a 1.0 document loads unchanged
STANDARD_GRAVITY = [0.0, 0.0, -9.80665]  # m/s^2, world frame
WORLD_FRAME = "world"
ASSEMBLY_FRAME = "assembly"
DEFAULT_CELL = Path(__file__).with_name("compressor_cell.yaml")
TaskType = Literal["insert", "place", "screw"]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class CellFrame(_Model):
    name: Name
    pose: FramedPose = Field(description="relative to 'world', 'assembly' or another cell frame")


class Robot(_Model):
    model: str = Field(description="e.g. kuka_lbr_iiwa_14_r820")
    base: FramedPose = Field(description="the robot base frame, relative to 'world'")
    base_frame: Name = "robot_base"
    flange_frame: Name = "robot_flange"


class Tool(_Model):
    name: Name
    kind: Literal["gripper", "screwdriver"]
    tcp_frame: Name = Field(description="the tool centre point frame the motions move")
    stand_frame: Name = Field(description="cell frame of the tool's place in the tool stand")
    task_types: list[TaskType] = Field(min_length=1, description="the task types this tool can do")
    max_opening: float = Field(default=0.1, gt=0, le=1, description="finger opening, m")
    grasp_force: float = Field(default=40.0, gt=0, le=10000, description="N")


class Presentation(_Model):
    part: Name
    frame: Name = Field(description="name of the presentation frame; the part frame sits on it before assembly")
    pose: FramedPose


class CellConfig(_Model):
    """A work cell: a small configuration document."""

    schema_version: Literal["1.0", "1.1"] = SCHEMA_VERSION
    name: Name
    world_frame: Literal["world"] = WORLD_FRAME
    gravity: list[float] = Field(default=STANDARD_GRAVITY, min_length=3, max_length=3,
                                 description="gravity in the world frame, m/s^2; 'up' is against it")
    assembly_pose: FramedPose = Field(description="the assembly frame, relative to 'world'")
    robot: Robot
    tools: list[Tool] = Field(min_length=1)
    initial_tool: Name = Field(description="the tool mounted when the plan starts")
    frames: list[CellFrame] = []
    presentations: list[Presentation] = []
    fallback_presentation: Presentation | None = Field(
        default=None, description="where a part without its own presentation is offered (its `part` is ignored)")
    rulebase: str | None = Field(
        default=None, min_length=1, description="the insertion rule base: a YAML file, absolute or relative to the "
                                               "fuzzy/ folder (e.g. insertion_tuned.yaml); none: the hand-written "
                                               "fuzzy/insertion.yaml")

    @model_validator(mode="after")
    def _references(self) -> "CellConfig":
        if sum(c * c for c in self.gravity) < 1e-12:
            raise ValueError(f"cell '{self.name}': gravity must not be zero (it says which way is up)")
        names = [WORLD_FRAME, ASSEMBLY_FRAME, self.robot.base_frame, self.robot.flange_frame]
        names += [f.name for f in self.frames] + [t.tcp_frame for t in self.tools]
        names += [p.frame for p in self.presentations]
        if self.fallback_presentation:
            names.append(self.fallback_presentation.frame)
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"cell '{self.name}': frame name '{dup[0]}' is defined twice")
        known = set(names)
        errors = []
        if self.robot.base.relative_to != WORLD_FRAME:
            errors.append("robot.base must be relative_to 'world'")
        if self.assembly_pose.relative_to != WORLD_FRAME:
            errors.append("assembly_pose must be relative_to 'world'")
        for f in self.frames:
            if f.pose.relative_to not in known or f.pose.relative_to == f.name:
                errors.append(f"frame '{f.name}': relative_to '{f.pose.relative_to}' is not a cell frame")
        for p in self.presentations + ([self.fallback_presentation] if self.fallback_presentation else []):
            if p.pose.relative_to not in known:
                errors.append(f"presentation '{p.frame}': relative_to '{p.pose.relative_to}' is not a cell frame")
        tools = [t.name for t in self.tools]
        if self.initial_tool not in tools:
            errors.append(f"initial_tool '{self.initial_tool}' is not one of the tools {tools}")
        for t in self.tools:
            if t.stand_frame not in known:
                errors.append(f"tool '{t.name}': stand_frame '{t.stand_frame}' is not a cell frame")
        if errors:
            raise ValueError(f"cell '{self.name}': " + "; ".join(errors))
        return self

    def tool_for(self, task_type: str, task: str) -> Tool:
        """The first tool (in the cell's order) that can do `task_type`; the initial tool is preferred."""
        ordered = sorted(self.tools, key=lambda t: t.name != self.initial_tool)
        for t in ordered:
            if task_type in t.task_types:
                return t
        raise PlanningError(f"task '{task}': cell '{self.name}' has no tool for '{task_type}' tasks")

    def tool(self, name: str) -> Tool:
        return next(t for t in self.tools if t.name == name)

    def presentation_for(self, part: str) -> tuple[Presentation, bool]:
        """(presentation, is_fallback) of a part; PlanningError names the part when the cell has none."""
        for p in self.presentations:
            if p.part == part:
                return p, False
        if self.fallback_presentation is not None:
            return self.fallback_presentation, True
        raise PlanningError(f"part '{part}': cell '{self.name}' has no presentation frame for it")


def load_cell(path: str | Path) -> CellConfig:
    try:
        data = yaml.load(Path(path).read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except (OSError, yaml.YAMLError) as exc:
        raise PlanningError(f"cell file '{path}': {exc}") from None
    return CellConfig.model_validate(data)


def default_cell() -> CellConfig:
    """The compressor's work cell (compressor_cell.yaml); a fresh copy each call."""
    return _default_cell().model_copy(deep=True)


@functools.lru_cache(maxsize=1)
def _default_cell() -> CellConfig:
    return load_cell(DEFAULT_CELL)
