"""Running the planner for a stored assembly, and keeping what it computes.

The liaison and precedence graphs depend only on the assembly's content, so each is computed once
and stored on the assembly's row; a precedence failure (a cycle, a blocked task) is stored as its
problem details and answered again without recomputing.
"""
from __future__ import annotations

from typing import Any, Callable

import trimesh
from pydantic import ValidationError
from sqlalchemy.orm import Session

from assembly_service.app.problems import ProblemError
from assembly_service.app.services import Services
from assembly_service.db.models import AssemblyRow
from assembly_service.package.loader import json_pointer
from assembly_service.package.models import AssemblyPackage
from assembly_service.planning import precedence as precedence_module
from assembly_service.planning import (
    BlockedTaskError,
    CellConfig,
    LiaisonGraph,
    Plan,
    PlanningError,
    PrecedenceCycleError,
    PrecedenceGraph,
    SkillSelectionRules,
    SubassemblyError,
    liaison_graph,
    make_plan,
    precedence_graph,
)


def package_of(row: AssemblyRow) -> AssemblyPackage:
    """The stored package; one that today's format refuses (stored by an older, laxer version) is a 422."""
    try:
        return AssemblyPackage.model_validate(row.package)
    except ValidationError as exc:
        items = [{"pointer": json_pointer(e["loc"]), "detail": str(e["msg"])} for e in exc.errors()]
        raise ProblemError(422, "schema-validation", "The stored package does not match the schema",
                           f"assembly '{row.id}' was stored by an older version and is no longer valid: "
                           f"{items[0]['detail']} at {items[0]['pointer']}; delete it and upload it again",
                           errors=items) from None


def meshes_of(services: Services, row: AssemblyRow) -> dict[str, trimesh.Trimesh]:
    return {m.part: services.mesh(m.mesh_sha256) for m in row.meshes}


def planning_problem(exc: PlanningError) -> dict[str, Any]:
    """The problem details (without `instance`) for a planner refusal."""
    if isinstance(exc, PrecedenceCycleError):
        return {"status": 422, "slug": "precedence-cycle", "title": "No feasible assembly sequence",
                "detail": str(exc), "tasks": exc.tasks, "parts": exc.parts,
                "errors": [{"pointer": "/tasks", "detail": f"task '{t}' is in the cycle"} for t in exc.tasks]}
    if isinstance(exc, SubassemblyError):
        return {"status": 422, "slug": "subassembly-needed", "title": "The task needs a subassembly",
                "detail": str(exc), "tasks": exc.tasks, "parts": exc.parts,
                "errors": [{"pointer": "/tasks", "detail": str(exc), "part": exc.part}]}
    if isinstance(exc, BlockedTaskError):
        return {"status": 422, "slug": "task-blocked", "title": "A task cannot be done", "detail": str(exc),
                "tasks": [exc.task], "parts": [exc.part, *exc.blockers], "direction": exc.direction,
                "errors": [{"pointer": "/tasks", "detail": str(exc), "part": exc.part}]}
    return {"status": 422, "slug": "planning-failed", "title": "The planner refused this assembly",
            "detail": str(exc), "errors": []}


def raise_problem(problem: dict[str, Any]) -> None:
    p = dict(problem)
    raise ProblemError(p.pop("status"), p.pop("slug"), p.pop("title"), p.pop("detail"), errors=p.pop("errors", []), **p)


def liaison(services: Services, session: Session, row: AssemblyRow) -> LiaisonGraph:
    if row.liaison is not None:
        return LiaisonGraph.model_validate(row.liaison)
    try:
        graph = liaison_graph(package_of(row), meshes_of(services, row))
    except PlanningError as exc:
        raise_problem(planning_problem(exc))
    row.liaison = graph.model_dump(mode="json")
    session.commit()
    return graph


def precedence(services: Services, session: Session, row: AssemblyRow,
               progress: Callable[[float, str], None] | None = None) -> PrecedenceGraph:
    """The stored precedence graph, or compute and store it (`progress(fraction, message)` while sweeping)."""
    if row.precedence is not None and row.precedence.get("schema_version") == precedence_module.SCHEMA_VERSION:
        return PrecedenceGraph.model_validate(row.precedence)  # a graph of an older version is computed again
    if row.precedence_problem is not None:
        raise_problem(row.precedence_problem)
    try:
        graph = precedence_graph(package_of(row), meshes_of(services, row), progress=progress)
    except PlanningError as exc:
        row.precedence_problem = planning_problem(exc)
        session.commit()
        raise_problem(row.precedence_problem)
    row.precedence = graph.model_dump(mode="json")
    session.commit()
    return graph


def plan(services: Services, session: Session, row: AssemblyRow, cell: CellConfig | None,
         rules: SkillSelectionRules | None) -> Plan:
    """A new plan from the stored precedence graph (computed now if this is the first time)."""
    graph = precedence(services, session, row)
    try:
        return make_plan(package_of(row), meshes_of(services, row), graph, cell=cell, rules=rules)
    except PlanningError as exc:
        raise_problem(planning_problem(exc))
