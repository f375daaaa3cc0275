"""Response and request bodies of the HTTP API (the package and plan formats live in their own layers)."""
from __future__ import annotations

from datetime import datetime
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from assembly_service.package.models import AssemblyPackage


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
    return {**summary(row), "meshes": meshes, "package": row.package}
