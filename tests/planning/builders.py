"""Small packages built in memory from trimesh boxes, for the planning tests."""
from __future__ import annotations

import hashlib
from typing import Any

import trimesh

from assembly_service.package.models import AssemblyPackage

IDENTITY = [1.0, 0.0, 0.0, 0.0]


def box_part(name: str, lo, hi, *, fixed: bool = False) -> tuple[dict[str, Any], trimesh.Trimesh]:
    """A part whose frame is the assembly frame (placement identity), meshed as the box [lo, hi]."""
    mesh = trimesh.creation.box(bounds=[lo, hi])
    doc = {"name": name, "mesh": f"meshes/{name}.stl", "fixed": fixed,
           "placement": {"xyz": [0.0, 0.0, 0.0], "wxyz": IDENTITY, "relative_to": "assembly"},
           "volume": float(mesh.volume), "center_of_mass": [float(c) for c in mesh.center_mass],
           "bounding_box": {"min": [float(c) for c in lo], "max": [float(c) for c in hi]}}
    return doc, mesh


def frame(name: str, part: str, xyz=(0.0, 0.0, 0.0), role: str = "feature") -> dict[str, Any]:
    return {"name": name, "role": role, "part": part, "pose": {"xyz": list(xyz), "wxyz": IDENTITY, "relative_to": part}}


def place_task(name: str, moving: str, fixed: str, direction) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    frames = [frame(f"{moving}_face", moving), frame(f"{fixed}_seat_{name}", fixed),
              frame(f"{moving}_grasp", moving, role="grasp")]
    task = {"name": name, "type": "place", "moving_part": moving, "fixed_part": fixed,
            "moving_frame": f"{moving}_face", "fixed_frame": f"{fixed}_seat_{name}", "task_frame": f"{moving}_face",
            "grasp_frame": f"{moving}_grasp", "assembly_direction": list(direction),
            "parameters": {"type": "place", "seat_normal": [-c for c in direction], "contact_area": 1e-4}}
    return task, frames


def package(name: str, parts, tasks=(), frames=(), precedence=()) -> AssemblyPackage:
    doc = {"name": name,
           "source": {"model": "test", "sha256": hashlib.sha256(name.encode()).hexdigest(),
                      "freecad_version": "none", "exporter": "tests"},
           "tessellation": {"linear_deflection": 1e-5, "angular_deflection": 0.1},
           "parts": list(parts), "frames": list(frames), "tasks": list(tasks), "precedence": list(precedence)}
    return AssemblyPackage.model_validate(doc)


def rebuild(pkg: AssemblyPackage, **changes: Any) -> AssemblyPackage:
    """A validated copy of `pkg` with top-level fields replaced (as JSON-like data)."""
    doc = pkg.model_dump(mode="json")
    doc.update(changes)
    return AssemblyPackage.model_validate(doc)


def tag_under_bridge() -> tuple[AssemblyPackage, dict[str, trimesh.Trimesh]]:
    """A tag annotated as going onto the plate, but it sits under the bridge that the plate rests on: by the
    blocking relations the tag goes in before the bridge, and the bridge before the plate (a subassembly)."""
    base, base_mesh = box_part("base", (-0.1, -0.1, -0.01), (0.1, 0.1, 0.0), fixed=True)
    tag, tag_mesh = box_part("tag", (-0.01, -0.01, 0.0), (0.01, 0.01, 0.01))
    bridge, bridge_mesh = box_part("bridge", (-0.03, -0.03, 0.015), (0.06, 0.03, 0.02))
    plate, plate_mesh = box_part("plate", (0.03, -0.03, 0.02), (0.06, 0.03, 0.03))
    tasks, frames = zip(place_task("place_bridge", "bridge", "base", (0.0, 0.0, -1.0)),
                        place_task("place_plate", "plate", "bridge", (0.0, 0.0, -1.0)),
                        place_task("place_tag", "tag", "plate", (0.0, 0.0, -1.0)))
    pkg = package("tagged", [base, tag, bridge, plate], tasks, [f for fs in frames for f in fs])
    return pkg, {"base": base_mesh, "tag": tag_mesh, "bridge": bridge_mesh, "plate": plate_mesh}
