"""The plan: a sequence, and per task the selected composed skill, why, its parameters, and the bound machine."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import trimesh
from pydantic import Field

from assembly_service.package.models import AssemblyPackage, InsertParameters, Model
from assembly_service.planning.cell import CellConfig, default_cell
from assembly_service.planning.clearance import clearance_depths
from assembly_service.planning.errors import PlanningError
from assembly_service.planning.parameters import ApplicationParameters, application_parameters
from assembly_service.planning.precedence import PrecedenceGraph
from assembly_service.planning.process import ProcessParameters, insertion_process_parameters
from assembly_service.planning.sequence import SequenceChoice, choose_sequence
from assembly_service.planning.skills import COMPOSED_SKILLS, SkillChoice, SkillSelectionRules, select_skill
from assembly_service.planning.composed import task_machine, tool_change_machine
from assembly_service.planning.stability import Stability, assess
from skills.composed import ComposedSkillSpec

SCHEMA_VERSION = "1.2"  # 1.1: composed_skill (the bound machine) in place of 1.0's steps; 1.2: clearance_depth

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
    composed_skill: ComposedSkillSpec = Field(description="the library machine with this task's parameters bound: "
                                              "exactly what the executor runs")
    tool_change_skill: ComposedSkillSpec | None = Field(default=None, description="run before composed_skill when "
                                                        "tool_change")


class Plan(Model):
    schema_version: Literal["1.2"] = SCHEMA_VERSION
    assembly: str
    cell: CellConfig
    rules: SkillSelectionRules
    sequence: list[str]
    sequence_choice: SequenceChoice
    feasible_sequences: int | float
    entries: list[PlanEntry]
    stability: Stability | None = Field(default=None, description="after each step: the parts that need holding, "
                                        "and any not connected to a fixed part")
    warnings: list[str] = []


def make_plan(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh] | None, precedence: PrecedenceGraph, *,
              cell: CellConfig | None = None, rules: SkillSelectionRules | None = None) -> Plan:
    """Sequence the tasks, select a composed skill for each and bind its parameters.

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
    clearances = clearance_depths(pkg, meshes, seq.order)
    for i, name in enumerate(seq.order):
        task = pkg.task(name)
        choice = select_skill(pkg, task, rules)
        presentation, fallback = cell.presentation_for(task.moving_part)
        if fallback:
            warnings.append(f"part '{task.moving_part}': no presentation in cell '{cell.name}'; "
                            f"using '{presentation.frame}'")
        app = application_parameters(pkg, task, cell, rules, tools[name], presentation.frame, clearances.get(name))
        process = None
        if isinstance(task.parameters, InsertParameters):
            process = insertion_process_parameters(task.parameters, name, cell.rulebase)
            for o in process.out_of_universe:
                warnings.append(f"task '{name}': fuzzy input {o.variable} = {o.value:g} mm is outside the universe "
                                f"[{o.universe[0]:g}, {o.universe[1]:g}]; inferred at {o.used:g}")
        change = tools[name] != current
        changer = tool_change_machine(cell, current, tools[name], rules, name) if change else None
        current = tools[name]
        machine = task_machine(choice, app, process, rules, name)
        entries.append(PlanEntry(index=i, task=name, type=task.type, moving_part=task.moving_part,
                                 fixed_part=task.fixed_part, tool=tools[name], tool_change=change, skill=choice.skill,
                                 atomic_skills=_atomic(COMPOSED_SKILLS[choice.skill], choice.symmetric_moves),
                                 selection=choice,
                                 application_parameters=app, process_parameters=process,
                                 composed_skill=machine, tool_change_skill=changer))
    stability = assess(pkg, precedence, seq.order, cell)
    warnings += [f"part '{s.part}' {s.detail}" for s in stability.parts if s.held_from is not None]
    warnings += [f"after step {s.index + 1} ('{s.task}'): {', '.join(map(repr, s.unsupported))} not connected to a fixed "
                 f"part" for s in stability.steps if s.unsupported]
    return Plan(assembly=pkg.name, cell=cell, rules=rules, sequence=seq.order, sequence_choice=seq,
                feasible_sequences=precedence.feasible_sequences, entries=entries, stability=stability,
                warnings=warnings)


def _atomic(skills: tuple[str, ...], symmetric: bool) -> list[str]:
    """The composed skill's atoms; its approach move is the symmetric variant for a symmetric part."""
    out = list(skills)
    if symmetric and out and out[0] == "move_cartesian":
        out[0] = "move_cartesian_symmetric"
    return out


def load_plan(doc: dict) -> Plan:
    """A plan document of any version: 1.0 plans (atomic `steps`) are migrated by binding each entry's selected
    composed skill from its own application and process parameters; their steps are dropped. A 1.1 plan is a 1.2
    plan without clearance depths: its machines, bound then, run as they are."""
    if doc.get("schema_version") == "1.0":
        doc = migrate_1_0(doc)
    elif doc.get("schema_version") == "1.1":
        doc = {**doc, "schema_version": SCHEMA_VERSION}
    return Plan.model_validate(doc)


def migrate_1_0(doc: dict) -> dict:
    doc = {**doc, "schema_version": SCHEMA_VERSION}
    cell = CellConfig.model_validate(doc["cell"])
    rules = SkillSelectionRules.model_validate(doc["rules"])
    current = cell.initial_tool
    entries = []
    for e in doc["entries"]:
        e = {k: v for k, v in e.items() if k != "steps"}
        choice = SkillChoice.model_validate(e["selection"])
        app = ApplicationParameters.model_validate(e["application_parameters"])
        process = ProcessParameters.model_validate(e["process_parameters"]) if e.get("process_parameters") else None
        e["composed_skill"] = task_machine(choice, app, process, rules, e["task"]).model_dump(mode="json")
        e["tool_change_skill"] = (tool_change_machine(cell, current, e["tool"], rules, e["task"]).model_dump(mode="json")
                                  if e.get("tool_change") else None)
        current = e["tool"]
        entries.append(e)
    doc["entries"] = entries
    return doc

