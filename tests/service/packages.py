"""Small assembly packages built from trimesh primitives, for the service tests.

`stack_package()` is a base with a plate placed on it and a cap placed on the plate (so the cap
must come after the plate), plus a peg inserted into the base beside them. Tests mutate the
returned document or meshes to build each bad case.
"""
from __future__ import annotations

import copy
import io
import json
import zipfile
from dataclasses import dataclass, field
from typing import Any

import trimesh
from trimesh.exchange.stl import load_stl

IDENTITY = [1.0, 0.0, 0.0, 0.0]
DOWN = [0.0, 0.0, -1.0]


@dataclass
class Package:
    doc: dict[str, Any]
    meshes: dict[str, bytes] = field(default_factory=dict)  # path inside the package -> STL bytes

    def copy(self) -> "Package":
        return Package(copy.deepcopy(self.doc), dict(self.meshes))

    def part(self, name: str) -> dict[str, Any]:
        return next(p for p in self.doc["parts"] if p["name"] == name)

    def zip(self, root: str = "", extra: dict[str, bytes] | None = None) -> bytes:
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
            zf.writestr(root + "assembly.json", json.dumps(self.doc, indent=1))
            for path, data in self.meshes.items():
                zf.writestr(root + path, data)
            for path, data in (extra or {}).items():
                zf.writestr(path, data)
        return buf.getvalue()

    def write(self, folder) -> None:
        (folder / "meshes").mkdir(parents=True, exist_ok=True)
        (folder / "assembly.json").write_text(json.dumps(self.doc, indent=1))
        for path, data in self.meshes.items():
            (folder / path).write_bytes(data)


def stl(mesh: trimesh.Trimesh) -> bytes:
    return mesh.export(file_type="stl")


def _part(name: str, mesh: trimesh.Trimesh, z: float, fixed: bool = False) -> dict[str, Any]:
    lo, hi = mesh.bounds
    return {
        "name": name, "mesh": f"meshes/{name}.stl",
        "placement": {"xyz": [0.0, 0.0, z], "wxyz": IDENTITY, "relative_to": "assembly"},
        "fixed": fixed, "volume": float(mesh.volume), "center_of_mass": [0.0, 0.0, 0.0],
        "bounding_box": {"min": lo.tolist(), "max": hi.tolist()},
    }


def _frame(name: str, part: str, z: float, role: str = "feature", **extra: Any) -> dict[str, Any]:
    return {"name": name, "role": role, "part": part,
            "pose": {"xyz": [0.0, 0.0, z], "wxyz": IDENTITY, "relative_to": part}, **extra}


def _place(name: str, moving: str, fixed: str, area: float) -> dict[str, Any]:
    return {"name": name, "type": "place", "moving_part": moving, "fixed_part": fixed,
            "moving_frame": f"{moving}_bottom", "fixed_frame": f"{fixed}_top", "task_frame": f"{moving}_bottom",
            "grasp_frame": f"{moving}_grasp", "assembly_direction": DOWN,
            "parameters": {"type": "place", "seat_normal": [0.0, 0.0, 1.0], "contact_area": area}}


def stack_package(name: str = "stack") -> Package:
    base = trimesh.creation.box((0.20, 0.20, 0.02))
    plate = trimesh.creation.box((0.10, 0.10, 0.01))
    cap = trimesh.creation.box((0.05, 0.05, 0.01))
    peg = trimesh.creation.cylinder(radius=0.005, height=0.03, sections=32)
    parts = [_part("base", base, 0.01, fixed=True), _part("plate", plate, 0.025), _part("cap", cap, 0.035),
             _part("peg", peg, 0.035)]
    parts[3]["placement"]["xyz"] = [0.08, 0.08, 0.035]
    frames = [
        _frame("base_top", "base", 0.01), _frame("base_hole", "base", 0.01),
        _frame("plate_bottom", "plate", -0.005), _frame("plate_top", "plate", 0.005),
        _frame("plate_grasp", "plate", 0.005, role="grasp", approach=DOWN),
        _frame("cap_bottom", "cap", -0.005), _frame("cap_top", "cap", 0.005),
        _frame("cap_grasp", "cap", 0.005, role="grasp", approach=DOWN),
        _frame("peg_tip", "peg", -0.015), _frame("peg_grasp", "peg", 0.015, role="grasp", approach=DOWN),
    ]
    tasks = [
        _place("place_plate", "plate", "base", 0.01),
        _place("place_cap", "cap", "plate", 0.0025),
        {"name": "insert_peg", "type": "insert", "moving_part": "peg", "fixed_part": "base",
         "moving_frame": "peg_tip", "fixed_frame": "base_hole", "task_frame": "peg_tip", "grasp_frame": "peg_grasp",
         "assembly_direction": DOWN,
         "parameters": {"type": "insert", "peg_diameter": 0.0099, "hole_diameter": 0.01, "clearance": 0.0001,
                        "insertion_length": 0.001, "peg_chamfer": 0.0005}},
    ]
    doc = {
        "schema_version": "1.0", "name": name,
        "source": {"model": f"{name}.FCStd", "sha256": "0" * 64, "freecad_version": "0.20.2",
                   "exporter": "tests.service.packages"},
        "tessellation": {"linear_deflection": 1e-5, "angular_deflection": 0.1},
        "parts": parts, "frames": frames, "tasks": tasks, "precedence": [],
    }
    meshes = {f"meshes/{n}.stl": stl(m) for n, m in (("base", base), ("plate", plate), ("cap", cap), ("peg", peg))}
    return Package(doc, meshes)


def blocked_package(name: str = "blocked") -> Package:
    """The stack with a fixed roof right on top of the peg: the peg can never leave (a task-blocked problem)."""
    pkg = stack_package(name=name)
    roof = trimesh.creation.box((0.02, 0.02, 0.01))
    pkg.meshes["meshes/roof.stl"] = stl(roof)
    pkg.doc["parts"].append({"name": "roof", "mesh": "meshes/roof.stl", "fixed": True,
                             "placement": {"xyz": [0.08, 0.08, 0.055], "wxyz": IDENTITY, "relative_to": "assembly"},
                             "volume": float(roof.volume), "center_of_mass": [0.0, 0.0, 0.0],
                             "bounding_box": {"min": roof.bounds[0].tolist(), "max": roof.bounds[1].tolist()}})
    return pkg


def open_stl(data: bytes) -> bytes:
    """The same mesh with its top faces removed: same bounds, loads fine, but encloses no volume."""
    mesh = trimesh.Trimesh(**load_stl(io.BytesIO(data)))
    keep = [i for i in range(len(mesh.faces)) if mesh.face_normals[i][2] < 0.99]
    return stl(trimesh.Trimesh(mesh.vertices, mesh.faces[keep], process=False))


def upload(client, package: Package, **kw):
    """POST the package as a zip body."""
    return client.post("/v1/assemblies", content=package.zip(**kw), headers={"content-type": "application/zip"})
