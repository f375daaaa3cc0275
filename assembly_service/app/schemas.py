"""Response and request bodies of the HTTP API (the package and plan formats live in their own layers)."""
from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from assembly_service.package.loader import package_warnings
from assembly_service.package.models import AssemblyPackage
from assembly_service.planning import CellConfig, Plan, SkillSelectionRules
from assembly_service.planning.plan import load_plan


class ApiModel(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PartMesh(ApiModel):
    part: str
    mesh_sha256: str = Field(description="sha256 of the part's STL in the content-addressed store")


class AssemblySummary(ApiModel):
    id: str
    name: str
    content_sha256: str = Field(description="identity of the uploaded content; the same upload finds this assembly")
    created_at: datetime
    parts: list[str]
    tasks: list[str]
    links: dict[str, str] = Field(description="URLs of this assembly's sub-resources")


class AssemblyDetail(AssemblySummary):
    meshes: list[PartMesh]
    package: AssemblyPackage
    warnings: list[str] = Field(default=[], description="what the loader assumed, e.g. an estimated chord error")


class AssemblyPage(ApiModel):
    items: list[AssemblySummary]
    total: int = Field(ge=0)
    limit: int = Field(ge=1)
    offset: int = Field(ge=0)
    next: str | None = Field(description="URL of the next page, null on the last")


class Health(ApiModel):
    status: str
    database: str
    version: str


def assembly_links(assembly_id: str) -> dict[str, str]:
    base = f"/v1/assemblies/{assembly_id}"
    return {"self": base, "liaison_graph": f"{base}/liaison-graph",
            "precedence_graph": f"{base}/precedence-graph", "plans": f"{base}/plans"}


def summary(row: Any) -> dict[str, Any]:
    pkg = row.package
    return {"id": row.id, "name": row.name, "content_sha256": row.content_sha256, "created_at": row.created_at,
            "parts": [p["name"] for p in pkg.get("parts", [])], "tasks": [t["name"] for t in pkg.get("tasks", [])],
            "links": assembly_links(row.id)}


def detail(row: Any) -> dict[str, Any]:
    meshes = [{"part": m.part, "mesh_sha256": m.mesh_sha256} for m in sorted(row.meshes, key=lambda m: m.part)]
    warnings = package_warnings(AssemblyPackage.model_validate(row.package))
    return {**summary(row), "meshes": meshes, "package": row.package, "warnings": warnings}


class PlanRequest(ApiModel):
    """Options for a new plan; each defaults to the planner's own (the compressor cell, the default rules)."""

    cell: CellConfig | None = Field(default=None, description="the robot cell; default: the compressor cell")
    rules: SkillSelectionRules | None = Field(default=None, description="skill-selection rules and offsets")


class PlanResource(ApiModel):
    id: str
    assembly_id: str
    created_at: datetime
    plan: Plan
    links: dict[str, str]


class PlanSummary(ApiModel):
    id: str
    created_at: datetime
    sequence: list[str]
    links: dict[str, str]


class PlanList(ApiModel):
    items: list[PlanSummary]
    total: int = Field(ge=0)


def plan_links(row: Any, tasks: list[str] | None = None) -> dict[str, str]:
    """The plan's links; `tasks` (its entries' tasks, which are its sequence) spares reading the whole plan."""
    base = f"/v1/plans/{row.id}"
    links = {"self": base, "assembly": f"/v1/assemblies/{row.assembly_id}"}
    for task in tasks if tasks is not None else [e["task"] for e in row.plan.get("entries", [])]:
        links[f"skill:{task}"] = f"{base}/skills/{task}"
    return links


def plan_resource(row: Any) -> dict[str, Any]:
    # a plan stored by an older version is served as the current one (load_plan migrates it)
    return {"id": row.id, "assembly_id": row.assembly_id, "created_at": row.created_at, "plan": load_plan(row.plan),
            "links": plan_links(row)}


def plan_summary(row: Any) -> dict[str, Any]:
    """A plan's list entry from a row of `id`, `assembly_id`, `created_at` and `sequence` (the plan's, or None)."""
    sequence = list(row.sequence or [])
    return {"id": row.id, "created_at": row.created_at, "sequence": sequence, "links": plan_links(row, sequence)}
