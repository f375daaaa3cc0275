"""The sweep rule: what blocks a translating part and what does not."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from assembly_service.planning.geometry import Scene, make_sweep, sweep_hits
from tests.planning.builders import box_part, package

TOL = 2e-4
UP = np.array([0.0, 0.0, 1.0])


def _scene(*boxes):
    parts, meshes = [], {}
    for name, lo, hi in boxes:
        doc, mesh = box_part(name, lo, hi)
        parts.append(doc)
        meshes[name] = mesh
    return Scene.build(package("geometry", parts), meshes)


def _hits(scene, part, obstacle, direction=UP):
    length = scene.sweep_length(part, direction, 1e-3)
    return sweep_hits(scene, make_sweep(scene.parts[part], direction, length, TOL), obstacle)


def test_sliding_face_contact_does_not_block():
    s = _scene(("mover", (0, 0, 0), (0.01, 0.01, 0.01)), ("wall", (0.01, 0, 0), (0.02, 0.01, 0.05)))
    assert not _hits(s, "mover", "wall")


def test_contact_ahead_along_the_motion_blocks():
    s = _scene(("mover", (0, 0, 0), (0.01, 0.01, 0.01)), ("cap", (0, 0, 0.01), (0.01, 0.01, 0.012)))
    assert _hits(s, "mover", "cap")
    assert not _hits(s, "mover", "cap", -UP)


def test_distant_thin_blocker_is_found_by_the_continuous_sweep():
    # 0.5 mm thick, 40 mm up: a sampled sweep with a coarse step would jump over it.
    s = _scene(("mover", (0, 0, 0), (0.01, 0.01, 0.01)), ("foil", (-0.01, -0.01, 0.05), (0.02, 0.02, 0.0505)))
    assert _hits(s, "mover", "foil")


def test_small_obstacle_wholly_inside_the_swept_volume_blocks():
    # A 1 mm cube above the middle of a 40 mm plate touches none of the sweep's surfaces.
    s = _scene(("plate", (-0.02, -0.02, 0), (0.02, 0.02, 0.005)), ("grain", (0, 0, 0.03), (0.001, 0.001, 0.031)))
    assert _hits(s, "plate", "grain")


def test_overlap_within_the_tolerance_is_allowed_and_beyond_it_blocks():
    shallow = _scene(("mover", (0, 0, 0), (0.01, 0.01, 0.01)), ("side", (0.00995, 0, 0), (0.02, 0.01, 0.05)))
    assert not _hits(shallow, "mover", "side")  # 0.05 mm overlap, as tessellation leaves in a 0.1 mm bore
    deep = _scene(("mover", (0, 0, 0), (0.01, 0.01, 0.01)), ("side", (0.0095, 0, 0), (0.02, 0.01, 0.05)))
    assert _hits(deep, "mover", "side")  # 0.5 mm overlap: a real interference


def test_peg_in_its_bore_at_0_1_mm_clearance_slides_out():
    # 0.05 mm radial gap; the 48-gon bore's flats cut 0.064 mm inside its circle, so the 96-gon peg's
    # vertices poke 0.014 mm into the bore wall at rest: a tessellation overlap, not an interference.
    bore = trimesh.creation.annulus(r_min=0.03005, r_max=0.045, height=0.05, sections=48)
    peg = trimesh.creation.cylinder(radius=0.030, height=0.05, sections=96)
    parts = []
    for name, mesh in (("bore", bore), ("peg", peg)):
        lo, hi = mesh.bounds
        parts.append({"name": name, "mesh": f"meshes/{name}.stl",
                      "placement": {"xyz": [0, 0, 0], "wxyz": [1, 0, 0, 0], "relative_to": "assembly"},
                      "volume": float(mesh.volume), "center_of_mass": [0, 0, 0],
                      "bounding_box": {"min": list(map(float, lo)), "max": list(map(float, hi))}})
    s = Scene.build(package("bore", parts), {"bore": bore, "peg": peg})
    assert s.collide(s.parts["peg"].obj, s.parts["bore"].obj)
    assert not _hits(s, "peg", "bore")
    assert _hits(s, "peg", "bore", np.array([1.0, 0.0, 0.0]))  # sideways it runs into the wall


def test_inside_out_mesh_is_still_eroded_inwards():
    doc_m, mover = box_part("mover", (0, 0, 0), (0.01, 0.01, 0.01))
    doc_s, side = box_part("side", (0.00995, 0, 0), (0.02, 0.01, 0.05))
    mover.invert()  # normals point in; volume is negative
    assert mover.volume < 0
    s = Scene.build(package("inverted", [doc_m, doc_s]), {"mover": mover, "side": side})
    assert not _hits(s, "mover", "side")
    assert np.all(s.parts["mover"].eroded(TOL).min(axis=0) > 0) and np.all(s.parts["mover"].eroded(TOL).max(axis=0) < 0.01)


def _sampled_hits(scene, part, obstacle, direction, step=5e-4):
    """Reference: the eroded part translated in small steps, one fcl query per step (slow, but plain)."""
    import fcl

    from assembly_service.planning.geometry import bvh

    g = scene.parts[part]
    length = scene.sweep_length(part, direction, 1e-3)
    model = bvh(g.eroded(TOL), g.mesh.faces)
    for s in np.arange(0.0, length + step, step):
        obj = fcl.CollisionObject(model, fcl.Transform(np.eye(3), direction * s))
        if fcl.collide(obj, scene.parts[obstacle].obj, fcl.CollisionRequest(), fcl.CollisionResult()):
            return True
    return False


@pytest.mark.parametrize("seed", range(3))
def test_exact_sweep_agrees_with_a_fine_sampled_sweep(seed):
    rng = np.random.default_rng(seed)
    boxes: list[tuple[str, np.ndarray, np.ndarray]] = []
    while len(boxes) < 6:
        lo = rng.uniform(0.0, 0.08, 3)
        hi = lo + rng.uniform(0.004, 0.03, 3)
        if all(np.any(hi <= b_lo) or np.any(b_hi <= lo) for _, b_lo, b_hi in boxes):  # no overlaps at rest
            boxes.append((f"box_{len(boxes)}", lo, hi))
    s = _scene(*[(n, tuple(lo), tuple(hi)) for n, lo, hi in boxes])
    directions = [np.array([0.0, 0.0, 1.0]), np.array([-1.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0]) / np.sqrt(3)]
    found = 0
    for mover, _, _ in boxes:
        for d in directions:
            for other, _, _ in boxes:
                if other != mover:
                    exact = _hits(s, mover, other, d)
                    assert exact == _sampled_hits(s, mover, other, d), (seed, mover, other, d)
                    found += exact
    assert found > 0  # the scenes do contain blockers


def test_missing_or_empty_mesh_is_a_planning_error():
    from assembly_service.planning import PlanningError

    doc, mesh = box_part("only", (0, 0, 0), (0.01, 0.01, 0.01))
    pkg = package("empty", [doc])
    with pytest.raises(PlanningError, match="part 'only': no mesh"):
        Scene.build(pkg, {})
    with pytest.raises(PlanningError, match="part 'only': its mesh has no triangles"):
        Scene.build(pkg, {"only": trimesh.Trimesh()})
