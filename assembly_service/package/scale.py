"""What the meshes say about the package beyond their own validity: their unit, their chord error.

A package from another producer may be left in millimetres, centimetres or inches while it declares
metres. The meshes are compared with what the package declares about them (bounding boxes, volumes,
peg and hole diameters, insertion lengths), and a mismatch by one of those factors names the unit.
"""
from __future__ import annotations

import math
from typing import Iterable

import numpy as np
import trimesh

from assembly_service.package.errors import ErrorItem
from assembly_service.package.models import AssemblyPackage

# How many of each unit make a metre: a mesh in that unit reads this many times too large.
UNIT_FACTORS = {"mm": 1000.0, "cm": 100.0, "inch": 1.0 / 0.0254}
UNIT_MATCH = 0.08  # relative: a ratio within 8 % of a factor names that unit
DIAMETER_SLACK = 1.05  # a declared diameter may exceed the mesh by tessellation and rounding, not more
CURVED_MAX_ANGLE = math.radians(45.0)  # adjacent facets bent more than this meet at an edge, not a curve


def likely_unit(ratio: float, power: int = 1) -> str | None:
    """The unit whose factor (to `power`, 3 for volumes) `ratio` = mesh / declared matches, if any."""
    if not math.isfinite(ratio) or ratio <= 0:
        return None
    for unit, factor in UNIT_FACTORS.items():
        if abs(math.log(ratio / factor ** power)) < math.log1p(UNIT_MATCH) * power:
            return unit
        if abs(math.log(ratio * factor ** power)) < math.log1p(UNIT_MATCH) * power:
            return f"m, with the declared values in {unit}"
    return None


def unit_hint(ratio: float, power: int = 1) -> str:
    unit = likely_unit(ratio, power)
    if unit is None:
        return ""
    if unit.startswith("m, "):
        return f" (the mesh is in {unit}: a unit mistake)"
    return f" (the mesh looks like it is in {unit}, {ratio:.4g}x the declared metres: a unit mistake)"


def oversize_hint(extent: float) -> str:
    """For a mesh beyond any plausible part: what it would measure in each unit."""
    sizes = ", ".join(f"{extent / f:.3g} m if in {u}" for u, f in UNIT_FACTORS.items())
    return f"; was it exported in another unit? ({sizes})"


def extents_about(mesh: trimesh.Trimesh, axis: np.ndarray) -> tuple[float, float, float]:
    """(smallest width across `axis`, largest width across it, length along it), m; `axis` in the mesh's frame."""
    axis = axis / np.linalg.norm(axis)
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    w = np.cross(axis, u)
    v = np.asarray(mesh.vertices)
    across = sorted(float(np.ptp(v @ d)) for d in (u, w))
    return across[0], across[1], float(np.ptp(v @ axis))


def declared_size_problems(pkg: AssemblyPackage, meshes: dict[str, trimesh.Trimesh]) -> list[ErrorItem]:
    """Diameters and lengths that the tasks' meshes cannot hold, with the likely unit named.

    A diameter must fit across the part (perpendicular to the task's axis), a length along it."""
    out: list[ErrorItem] = []
    for i, task in enumerate(pkg.tasks):
        p = task.parameters
        # Which part carries the hole (or the internal thread): format 1.1's hole_on, the fixed one before it.
        peg, hole = ((task.moving_part, task.fixed_part) if getattr(task, "hole_on", "fixed") == "fixed"
                     else (task.fixed_part, task.moving_part))
        sizes: Iterable[tuple[str, float, str, bool]]  # field, value, part, measured across the axis
        if p.type == "insert":
            sizes = (("peg_diameter", p.peg_diameter, peg, True), ("hole_diameter", p.hole_diameter, hole, True),
                     ("insertion_length", p.insertion_length, peg, False))
        elif p.type == "screw":
            sizes = (("nominal_diameter", p.nominal_diameter, peg, True),
                     ("engagement_length", p.engagement_length, peg, False))
        else:
            continue
        for field, value, part, across in sizes:
            mesh = meshes.get(part)
            if mesh is None:
                continue
            placement = pkg.part(part).placement
            rotation = trimesh.transformations.quaternion_matrix(placement.wxyz)[:3, :3]
            narrow, wide, along = extents_about(mesh, rotation.T @ np.asarray(task.assembly_direction))
            room, scale = (wide, narrow) if across else (along, along)
            if value > DIAMETER_SLACK * room:  # a mesh larger than a feature is normal; smaller is not
                out.append(ErrorItem(f"/tasks/{i}/parameters/{field}",
                                     f"task '{task.name}': {field} {value:g} m does not fit part '{part}', which "
                                     f"measures {room:.6g} m {'across' if across else 'along'} the task's axis"
                                     f"{unit_hint(scale / value)}", part=part))
    return out


def estimate_chord_error(mesh: trimesh.Trimesh) -> float | None:
    """The mesh's chord error, m, from its curved regions; None for a mesh of flat faces only.

    Across an edge where two facets meet at a small angle a, the facet's width w perpendicular to
    that edge spans an arc of angle a, whose sagitta is w/2 tan(a/4). The area-weighted median over
    the curved edges is robust against long fan triangles.
    """
    angles = mesh.face_adjacency_angles
    curved = (angles > 1e-4) & (angles < CURVED_MAX_ANGLE)
    if not curved.any():
        return None
    edges = mesh.face_adjacency_edges[curved]
    v = mesh.vertices
    edge_length = np.linalg.norm(v[edges[:, 0]] - v[edges[:, 1]], axis=1)
    areas = mesh.area_faces[mesh.face_adjacency[curved]]  # (k, 2)
    width = 2.0 * areas / np.maximum(edge_length, 1e-15)[:, None]
    sagitta = (width / 2.0 * np.tan(angles[curved][:, None] / 4.0)).ravel()
    weights = areas.ravel()
    order = np.argsort(sagitta)
    cumulative = np.cumsum(weights[order])
    return float(sagitta[order][np.searchsorted(cumulative, 0.5 * cumulative[-1])])


def winding_problem(part: str, mesh: trimesh.Trimesh) -> str | None:
    """Why a mesh's triangle winding is unusable, or None: inconsistent winding flips inside and outside."""
    if mesh.is_winding_consistent:
        return None
    return (f"part '{part}': the mesh's triangles are wound inconsistently (neighbouring facets disagree about "
            f"which side is outside), so its volume and normals are meaningless; fix the normals (e.g. "
            f"trimesh.repair.fix_normals) and export it again")
