"""Read an assembly package folder (assembly.json + meshes/*.stl) for the CLI, the benchmark and tests."""
from __future__ import annotations

import json
from pathlib import Path

import trimesh
from pydantic import ValidationError

from assembly_service.package.loader import with_chord_error
from assembly_service.package.models import AssemblyPackage
from assembly_service.planning.errors import PlanningError


def load_package_dir(path: str | Path) -> tuple[AssemblyPackage, dict[str, trimesh.Trimesh]]:
    root = Path(path)
    doc_path = root / "assembly.json"
    try:
        doc = json.loads(doc_path.read_text())
    except (OSError, ValueError) as exc:
        raise PlanningError(f"{doc_path}: {exc}") from None
    try:
        pkg = AssemblyPackage.model_validate(doc)
    except ValidationError as exc:
        raise PlanningError(f"{doc_path}: {exc}") from None
    meshes: dict[str, trimesh.Trimesh] = {}
    for part in pkg.parts:
        mesh_path = root / part.mesh
        try:
            mesh = trimesh.load(mesh_path, file_type="stl", force="mesh")
        except Exception as exc:  # noqa: BLE001 (trimesh raises many kinds)
            raise PlanningError(f"part '{part.name}': cannot load mesh '{part.mesh}': {exc}") from None
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            raise PlanningError(f"part '{part.name}': mesh '{part.mesh}' has no triangles")
        meshes[part.name] = mesh
    return with_chord_error(pkg, meshes), meshes
