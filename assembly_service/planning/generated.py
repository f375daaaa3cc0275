"""A generated test assembly: a stack of plates and pins whose precedence is known by construction.

Plate 0 is the fixed base. Plate i (i >= 1) is placed down onto plate i-1 and has one square
through-hole, at position A for odd i and B for even i; pin i is inserted down through that hole,
flush with the plate's top, and stands on plate i-1 (solid there), its fixed part. Removing a part upwards:
- plate i meets every plate above it, and every pin above it that stands over its solid (j - i odd);
  it slides freely past pins over its hole (its own, and j - i even);
- pin i meets the plates above it that are solid over it (j - i odd), and the pins above it at the
  same position (j - i even); plates with a hole there let it pass.
So task(x) comes before task(y) exactly when y's part is one of those blockers of x's part. Support adds
nothing: pin i stands on plate i-1's solid, so plate i-1 already meets pin i on its way up.
"""
from __future__ import annotations

import hashlib

import numpy as np
import trimesh

from assembly_service.package.models import AssemblyPackage

THICKNESS = 0.01  # m
HALF_WIDTH = 0.05  # m
PIN_RADIUS = 0.004  # m
RADIAL_GAP = 1e-4  # m, pin to hole wall
HOLE_X = 0.025  # m, positions A = -HOLE_X, B = +HOLE_X
IDENTITY = [1.0, 0.0, 0.0, 0.0]
DOWN = [0.0, 1.0, 0.0, 0.0]  # 180 deg about x: z points down


def _hole_x(i: int) -> float:
    return -HOLE_X if i % 2 else HOLE_X


def _box(lo: tuple[float, float, float], hi: tuple[float, float, float]) -> trimesh.Trimesh:
    lo_a, hi_a = np.asarray(lo), np.asarray(hi)
    return trimesh.creation.box(extents=hi_a - lo_a, transform=trimesh.transformations.translation_matrix((lo_a + hi_a) / 2))


def plate_mesh(hole_x: float | None) -> trimesh.Trimesh:
    """A square plate, bottom at z=0, with a square through-hole at (hole_x, 0); separate boxes, not merged."""
    w, t, h = HALF_WIDTH, THICKNESS, PIN_RADIUS + RADIAL_GAP
    if hole_x is None:
        boxes = [_box((-w, -w, 0), (w, w, t))]
    else:
        boxes = [_box((-w, -w, 0), (hole_x - h, w, t)), _box((hole_x + h, -w, 0), (w, w, t)),
                 _box((hole_x - h, -w, 0), (hole_x + h, -h, t)), _box((hole_x - h, h, 0), (hole_x + h, w, t))]
    verts, faces, offset = [], [], 0
    for b in boxes:
        verts.append(b.vertices)
        faces.append(b.faces + offset)
        offset += len(b.vertices)
    return trimesh.Trimesh(np.concatenate(verts), np.concatenate(faces), process=False)


def pin_mesh() -> trimesh.Trimesh:
    m = trimesh.creation.cylinder(radius=PIN_RADIUS, height=THICKNESS, sections=32)
    m.apply_translation((0, 0, THICKNESS / 2))
    return m


def _levels(n_parts: int) -> tuple[int, bool]:
    """(number of plate+pin levels, whether a last plate without a pin tops the stack)."""
    if n_parts < 2:
        raise ValueError("generated_stack needs at least 2 parts")
    return (n_parts - 1) // 2, (n_parts - 1) % 2 == 1


def generated_stack(n_parts: int) -> tuple[AssemblyPackage, dict[str, trimesh.Trimesh], set[tuple[str, str]]]:
    """(package, meshes, ground-truth precedence as (before, after) task pairs) of an n_parts stack."""
    levels, top_plate = _levels(n_parts)
    n_plates = levels + 1 + (1 if top_plate else 0)
    parts, frames, tasks, meshes = [], [], [], {}

    def frame(name: str, part: str, role: str, xyz: list[float], wxyz: list[float] = IDENTITY) -> None:
        frames.append({"name": name, "role": role, "part": part,
                       "pose": {"xyz": xyz, "wxyz": wxyz, "relative_to": part}})

    def part(name: str, mesh: trimesh.Trimesh, xyz: list[float], fixed: bool = False) -> None:
        meshes[name] = mesh
        lo, hi = mesh.bounds
        parts.append({"name": name, "mesh": f"meshes/{name}.stl", "fixed": fixed,
                      "placement": {"xyz": xyz, "wxyz": IDENTITY, "relative_to": "assembly"},
                      "volume": float(abs(mesh.volume)), "center_of_mass": [float(c) for c in mesh.center_mass],
                      "bounding_box": {"min": [float(c) for c in lo], "max": [float(c) for c in hi]}})

    for i in range(n_plates):
        name = f"plate_{i}"
        part(name, plate_mesh(None if i == 0 else _hole_x(i)), [0.0, 0.0, i * THICKNESS], fixed=i == 0)
        frame(f"{name}_bottom", name, "feature", [0.0, 0.0, 0.0], DOWN)
        frame(f"{name}_top", name, "feature", [0.0, 0.0, THICKNESS])
        if i > 0:
            frame(f"{name}_grasp", name, "grasp", [0.0, 0.0, THICKNESS], DOWN)
            frame(f"{name}_hole", name, "feature", [_hole_x(i), 0.0, THICKNESS], DOWN)
            tasks.append({"name": f"place_plate_{i}", "type": "place", "moving_part": name,
                          "fixed_part": f"plate_{i - 1}", "moving_frame": f"{name}_bottom",
                          "fixed_frame": f"plate_{i - 1}_top", "task_frame": f"{name}_bottom",
                          "grasp_frame": f"{name}_grasp", "assembly_direction": [0.0, 0.0, -1.0],
                          "parameters": {"type": "place", "seat_normal": [0.0, 0.0, 1.0],
                                         "contact_area": (2 * HALF_WIDTH) ** 2 - (2 * (PIN_RADIUS + RADIAL_GAP)) ** 2}})
    for i in range(1, levels + 1):
        name = f"pin_{i}"
        part(name, pin_mesh(), [_hole_x(i), 0.0, i * THICKNESS])
        frame(f"{name}_tip", name, "feature", [0.0, 0.0, 0.0], DOWN)
        frame(f"{name}_grasp", name, "grasp", [0.0, 0.0, THICKNESS], DOWN)
        frame(f"plate_{i - 1}_pin_{i}_seat", f"plate_{i - 1}", "feature", [_hole_x(i), 0.0, THICKNESS])
        tasks.append({"name": f"insert_pin_{i}", "type": "insert", "moving_part": name, "fixed_part": f"plate_{i - 1}",
                      "moving_frame": f"{name}_tip", "fixed_frame": f"plate_{i - 1}_pin_{i}_seat",
                      "task_frame": f"{name}_tip",
                      "grasp_frame": f"{name}_grasp", "assembly_direction": [0.0, 0.0, -1.0],
                      "parameters": {"type": "insert", "peg_diameter": 2 * PIN_RADIUS,
                                     "hole_diameter": 2 * (PIN_RADIUS + RADIAL_GAP), "clearance": 2 * RADIAL_GAP,
                                     "insertion_length": THICKNESS}})
    doc = {"name": f"generated_stack_{n_parts}",
           "source": {"model": "generated", "sha256": hashlib.sha256(f"stack{n_parts}".encode()).hexdigest(),
                      "freecad_version": "none", "exporter": "assembly_service.planning.generated"},
           "tessellation": {"linear_deflection": 2e-5, "angular_deflection": 0.2},
           "parts": parts, "frames": frames, "tasks": tasks}
    return AssemblyPackage.model_validate(doc), meshes, stack_ground_truth(n_parts)


def stack_ground_truth(n_parts: int) -> set[tuple[str, str]]:
    """The (before, after) task pairs of the stack, by the rule in the module docstring."""
    levels, top_plate = _levels(n_parts)
    n_plates = levels + 1 + (1 if top_plate else 0)
    truth: set[tuple[str, str]] = set()
    for i in range(1, n_plates):
        for j in range(i + 1, n_plates):
            truth.add((f"place_plate_{i}", f"place_plate_{j}"))
        for j in range(i + 1, levels + 1):
            if (j - i) % 2:
                truth.add((f"place_plate_{i}", f"insert_pin_{j}"))
    for i in range(1, levels + 1):
        for j in range(i + 1, n_plates):
            if (j - i) % 2:
                truth.add((f"insert_pin_{i}", f"place_plate_{j}"))
        for j in range(i + 2, levels + 1, 2):
            truth.add((f"insert_pin_{i}", f"insert_pin_{j}"))
    return truth
