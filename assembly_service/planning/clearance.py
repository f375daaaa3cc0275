"""How far back along its approach a part must be to pass over what is already assembled around its target.

The transfer from the presentation to the stand-off above the target is a straight move. If a part already in
place sticks up, along the approach, past the moving part's stand-off (the compressor's rotor shafts stand 40 mm
above the housing, the lid's stand-off is 20 mm), that move would drive the part sideways through it. The
clearance depth is how far from its assembled pose, against the assembly direction, the moving part's leading
face must be to be beyond every part in place whose triangles lie within the moving part's footprint (its
outline across the approach, shrunk by the sweep tolerance so that parts it only touches, a plate it slides
along, do not count), plus a margin.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import trimesh

from assembly_service.package.models import AssemblyPackage
from assembly_service.planning.geometry import pose_matrix
from assembly_service.planning.precedence import sweep_tolerance

CLEARANCE_MARGIN = 0.01  # m beyond the highest part in the footprint


def _across(r: np.ndarray) -> np.ndarray:
    """Two unit columns spanning the plane across the unit direction r."""
    a = np.array([1.0, 0.0, 0.0]) if abs(r[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = np.cross(r, a)
    u /= np.linalg.norm(u)
    return np.stack([u, np.cross(r, u)], axis=1)


def _placed_triangles(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh], part: str) -> np.ndarray:
    """The part's triangles (F, 3, 3) at its assembled placement, assembly frame."""
    m = meshes[part]
    T = pose_matrix(pkg.part(part).placement)
    return (np.asarray(m.vertices) @ T[:3, :3].T + T[:3, 3])[np.asarray(m.faces)]


def clearance_depth(pkg: AssemblyPackage, triangles: Mapping[str, np.ndarray], task: str,
                    in_place: Sequence[str]) -> float:
    """The distance (m) from the task's assembled pose, against its assembly direction, at which the moving part
    is beyond every part of `in_place` within its footprint, plus CLEARANCE_MARGIN; 0 if nothing is there.
    `triangles`: each part's placed triangles (`_placed_triangles`)."""
    t = pkg.task(task)
    r = -np.asarray(t.assembly_direction, dtype=float)
    r /= np.linalg.norm(r)
    across = _across(r)
    tol = sweep_tolerance(pkg)
    moving = triangles[t.moving_part].reshape(-1, 3)
    lo, hi = (moving @ across).min(axis=0) + tol, (moving @ across).max(axis=0) - tol
    leading = float((moving @ r).min())
    top = -np.inf
    for name in in_place:
        if name == t.moving_part:
            continue
        tri = triangles[name]
        uv = tri @ across
        inside = np.all(uv.min(axis=1) <= hi, axis=1) & np.all(uv.max(axis=1) >= lo, axis=1)
        if inside.any():
            top = max(top, float((tri[inside] @ r).max()))
    return 0.0 if top == -np.inf else max(top - leading + CLEARANCE_MARGIN, 0.0)


def clearance_depths(pkg: AssemblyPackage, meshes: Mapping[str, trimesh.Trimesh] | None,
                     order: Sequence[str]) -> dict[str, float]:
    """Each task's clearance depth, with the fixed parts and the parts of the tasks before it in `order` in place;
    empty without meshes (a plan made from the precedence graph alone keeps its stand-offs)."""
    if meshes is None:
        return {}
    triangles = {p.name: _placed_triangles(pkg, meshes, p.name) for p in pkg.parts}  # placed once, not per task
    in_place = [p.name for p in pkg.parts if p.fixed]
    depths: dict[str, float] = {}
    for name in order:
        depths[name] = clearance_depth(pkg, triangles, name, in_place)
        in_place.append(pkg.task(name).moving_part)
    return depths
