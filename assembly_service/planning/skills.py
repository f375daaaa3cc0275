"""Skill selection: each task type has candidate composed skills; documented rules pick one.

Rules (all thresholds configurable in `SkillSelectionRules`):
- insert: force-controlled `grasp_and_insert` when the clearance is tight, i.e. the diametral
  clearance is at most `tight_clearance` OR the clearance ratio c = (D - d) / D is at most
  `tight_clearance_ratio` (Whitney: wedging risk grows as c shrinks); otherwise position-controlled
  `grasp_and_insert_position` with a guarded approach.
- place: `grasp_and_place` (a guarded move onto the seat).
- screw: `grasp_and_screw` (screw_insert at the thread pitch).
- motions use `move_cartesian_symmetric` instead of `move_cartesian` when the moving part has a
  symmetry annotation and `use_symmetric_moves` is on.
"""
from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from assembly_service.package.models import AssemblyPackage, InsertParameters, Task
from assembly_service.planning.errors import PlanningError

SCHEMA_VERSION = "1.0"
ATOMIC_SKILLS = ("move_cartesian", "move_cartesian_symmetric", "guarded_cartesian", "cylinder_insert",
                 "screw_insert", "open_gripper", "close_gripper")


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def _default_candidates() -> dict[str, list[str]]:
    return {"insert": ["grasp_and_insert", "grasp_and_insert_position"], "place": ["grasp_and_place"],
            "screw": ["grasp_and_screw"]}


# The composed skills the planner can lay out as steps (paper 4, Table I, plus the position and screw
# variants), with their motion skills in order. Fixed: the step builder implements exactly these.
COMPOSED_SKILLS: dict[str, tuple[str, ...]] = {
    "grasp_and_insert": ("move_cartesian", "guarded_cartesian", "cylinder_insert"),
    "grasp_and_insert_position": ("move_cartesian", "guarded_cartesian", "move_cartesian"),
    "grasp_and_place": ("move_cartesian", "guarded_cartesian"),
    "grasp_and_screw": ("move_cartesian", "guarded_cartesian", "screw_insert"),
}


class SkillSelectionRules(_Model):
    """The configurable rules and the application-parameter defaults the plan fills in."""

    schema_version: Literal["1.0"] = SCHEMA_VERSION
    candidates: dict[str, list[str]] = Field(default_factory=_default_candidates,
                                             description="task type -> candidate composed skills; a rule may only "
                                                         "choose a candidate")
    tight_clearance: float = Field(default=3e-4, ge=0, le=0.1, description="diametral clearance at or below which an "
                                   "insertion is force-controlled, m")
    tight_clearance_ratio: float = Field(default=5e-3, ge=0, le=1, description="clearance ratio (D-d)/D at or below "
                                         "which an insertion is force-controlled")
    use_symmetric_moves: bool = True
    pregrasp_offset: float = Field(default=0.05, gt=0, le=1, description="TCP stand-off back along the grasp approach, m")
    postgrasp_offset: float = Field(default=0.05, gt=0, le=1, description="lift after grasping, m")
    prehole_offset: float = Field(default=0.02, gt=0, le=1, description="stand-off before the guarded approach, m")
    retract_offset: float = Field(default=0.05, gt=0, le=1, description="retreat after releasing, m")
    guard_force_threshold: float = Field(default=10.0, gt=0, le=1000, description="|F| that ends a guarded motion, N")
    guard_speed: float = Field(default=0.01, gt=0, le=2, description="m/s")
    move_speed: float = Field(default=0.1, gt=0, le=2, description="m/s")
    position_insertion_speed: float = Field(default=0.005, gt=0, le=2, description="m/s")
    dither_frequency: float = Field(default=2.0, gt=0, le=100, description="Hz of the dither torques in cylinder_insert")
    screw_torque_limit: float = Field(default=2.0, gt=0, le=100, description="N m")

    @model_validator(mode="after")
    def _known(self) -> "SkillSelectionRules":
        for ttype, names in self.candidates.items():
            for n in names:
                if n not in COMPOSED_SKILLS:
                    raise ValueError(f"candidates['{ttype}']: '{n}' is not a composed skill {list(COMPOSED_SKILLS)}")
        return self


class SkillChoice(_Model):
    skill: str
    candidates: list[str]
    rule: str = Field(description="the rule that chose it")
    reason: str = Field(description="the rule with the task's values")
    values: dict[str, float | str | bool]
    symmetric_moves: bool


def select_skill(pkg: AssemblyPackage, task: Task, rules: SkillSelectionRules) -> SkillChoice:
    candidates = rules.candidates.get(task.type, [])
    if not candidates:
        raise PlanningError(f"task '{task.name}': no candidate composed skills for type '{task.type}'")
    part = pkg.part(task.moving_part)
    symmetric = rules.use_symmetric_moves and part.symmetry is not None
    if isinstance(task.parameters, InsertParameters):
        p = task.parameters
        ratio = p.clearance / p.hole_diameter
        tight = p.clearance <= rules.tight_clearance or ratio <= rules.tight_clearance_ratio
        skill = "grasp_and_insert" if tight else "grasp_and_insert_position"
        rule = ("insert.tight_clearance: clearance <= tight_clearance or (D-d)/D <= tight_clearance_ratio "
                "-> force-controlled grasp_and_insert; else position-controlled grasp_and_insert_position")
        cmp_abs = "<=" if p.clearance <= rules.tight_clearance else ">"
        cmp_rel = "<=" if ratio <= rules.tight_clearance_ratio else ">"
        reason = (f"clearance {p.clearance * 1e3:.3f} mm {cmp_abs} {rules.tight_clearance * 1e3:.3f} mm, ratio "
                  f"{ratio:.4f} {cmp_rel} {rules.tight_clearance_ratio:.4f}: "
                  + ("tight, force-controlled insertion" if tight else "loose, position control with a guarded approach"))
        values: dict[str, float | str | bool] = {"clearance": p.clearance, "clearance_ratio": ratio,
                                                 "tight_clearance": rules.tight_clearance,
                                                 "tight_clearance_ratio": rules.tight_clearance_ratio, "tight": tight}
    elif task.type == "place":
        skill, rule = "grasp_and_place", "place -> grasp_and_place"
        reason, values = "a place task: guarded motion onto the seat", {}
    else:
        skill, rule = "grasp_and_screw", "screw -> grasp_and_screw"
        reason, values = "a screw task: screw_insert at the thread pitch", {}
    if skill not in candidates:
        raise PlanningError(f"task '{task.name}': the rules chose '{skill}', which is not among the candidates "
                            f"{candidates} for '{task.type}' tasks")
    if symmetric:
        reason += f"; part '{part.name}' is {part.symmetry.kind}: moves use move_cartesian_symmetric"
        values["symmetry"] = part.symmetry.kind
    return SkillChoice(skill=skill, candidates=list(candidates), rule=rule, reason=reason, values=values,
                       symmetric_moves=symmetric)
