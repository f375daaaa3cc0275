"""The plan: a sequence, and per task the selected composed skill, why, its parameters and its steps."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import trimesh
from pydantic import Field

from assembly_service.package.models import AssemblyPackage, InsertParameters, Model
from assembly_service.planning.cell import CellConfig, default_cell
from assembly_service.planning.errors import PlanningError
from assembly_service.planning.parameters import ApplicationParameters, application_parameters, grasp_in_part
from assembly_service.planning.precedence import PrecedenceGraph
from assembly_service.planning.process import ProcessParameters, insertion_process_parameters
from assembly_service.planning.sequence import SequenceChoice, choose_sequence
from assembly_service.planning.skills import COMPOSED_SKILLS, SkillChoice, SkillSelectionRules, select_skill
from assembly_service.planning.steps import Step, task_steps, tool_change_steps

SCHEMA_VERSION = "1.0"



class PlanEntry(Model):
    index: int
    task: str
    type: Literal["insert", "place", "screw"]
    moving_part: str
    fixed_part: str
    tool: str
    tool_change: bool = Field(description="the tool is changed before this task")
    skill: str = Field(description="the selected composed skill")
    atomic_skills: list[str] = Field(description="the composed skill's motion skills, in order")
    selection: SkillChoice
    application_parameters: ApplicationParameters
    process_parameters: ProcessParameters | None = Field(default=None, description="from fuzzy/, for insertions")
    steps: list[Step]


class Plan(Model):
    schema_version: Literal["1.0"] = SCHEMA_VERSION
    assembly: str
    cell: CellConfig
    rules: SkillSelectionRules
    sequence: list[str]
    sequence_choice: SequenceChoice
    feasible_sequences: int | float
    entries: list[PlanEntry]
    warnings: list[str] = []


def make_plan(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh] | None, precedence: PrecedenceGraph, *,
              cell: CellConfig | None = None, rules: SkillSelectionRules | None = None) -> Plan:
    """Sequence the tasks, select and parameterise a composed skill for each, and list its steps.

    `meshes` is accepted for the API's symmetry and may be None: the geometry has already gone into
    `precedence`; the plan needs only the package's frames and task parameters.
    """
    cell = cell or default_cell()
    rules = rules or SkillSelectionRules()
    known = {t.name for t in pkg.tasks}
    stray = sorted({n for e in precedence.edges for n in (e.before, e.after)} - known)
    if stray or precedence.assembly != pkg.name:
        raise PlanningError(f"the precedence graph is not of assembly '{pkg.name}'"
                            + (f": unknown tasks {stray}" if stray else ""))
    tools = {t.name: cell.tool_for(t.type, t.name).name for t in pkg.tasks}
    dirs = {t.name: tuple(t.assembly_direction) for t in pkg.tasks}
    seq = choose_sequence([t.name for t in pkg.tasks], precedence.pairs(), tools, dirs, cell.initial_tool)
    warnings = list(precedence.warnings)
    entries: list[PlanEntry] = []
    current = cell.initial_tool
    for i, name in enumerate(seq.order):
        task = pkg.task(name)
        choice = select_skill(pkg, task, rules)
        presentation, fallback = cell.presentation_for(task.moving_part)
        if fallback:
            warnings.append(f"part '{task.moving_part}': no presentation in cell '{cell.name}'; "
                            f"using '{presentation.frame}'")
        app = application_parameters(pkg, task, cell, rules, tools[name], presentation.frame)
        process = None
        if isinstance(task.parameters, InsertParameters):
            process = insertion_process_parameters(task.parameters, name)
            for o in process.out_of_universe:
                warnings.append(f"task '{name}': fuzzy input {o.variable} = {o.value:g} mm is outside the universe "
                                f"[{o.universe[0]:g}, {o.universe[1]:g}]; inferred at {o.used:g}")
        steps: list[Step] = []
        change = tools[name] != current
        if change:
            steps += tool_change_steps(cell, current, tools[name], rules)
            current = tools[name]
        steps += task_steps(choice, app, process, cell, rules, grasp_in_part(pkg, app.grasp_frame))
        entries.append(PlanEntry(index=i, task=name, type=task.type, moving_part=task.moving_part,
                                 fixed_part=task.fixed_part, tool=tools[name], tool_change=change, skill=choice.skill,
                                 atomic_skills=_atomic(COMPOSED_SKILLS[choice.skill], choice.symmetric_moves),
                                 selection=choice,
                                 application_parameters=app, process_parameters=process, steps=steps))
    return Plan(assembly=pkg.name, cell=cell, rules=rules, sequence=seq.order, sequence_choice=seq,
                feasible_sequences=precedence.feasible_sequences, entries=entries, warnings=warnings)


def _atomic(skills: tuple[str, ...], symmetric: bool) -> list[str]:
    """The composed skill's atoms; its approach move is the symmetric variant for a symmetric part."""
    out = list(skills)
    if symmetric and out and out[0] == "move_cartesian":
        out[0] = "move_cartesian_symmetric"
    return out
