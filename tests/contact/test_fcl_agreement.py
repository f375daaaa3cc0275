"""The analytic PegInHole agrees with python-fcl on the same geometry wherever both apply.

Peg and bore are meshed with equal sections starting at the same angle (FACTS.md: unequal
sections give false collisions at small clearance), and the lateral offsets point at a vertex
column, where the polygon and the circle coincide. FCL reports many triangle-pair contacts; near
each analytic contact (a peg vertex or the tip face against a hole surface) the comparison looks
for FCL contacts with the same normal (within about 6°) and compares the deepest one's depth.
FCL's contacts on the hole's edge circles are left out, and so are the analytic hole-edge-on-peg
contacts: at an edge FCL's triangle-pair depth belongs to whichever pair of triangles happens to
intersect (up to 50 % off), not to the feature.
"""
from __future__ import annotations

import fcl
import numpy as np
import pytest

from skills.contact import PegInHole
from skills.contact import testbed as tb
from skills.contact.mesh import MeshBody

R_PEG, R_HOLE, DEPTH, CHAMFER, SECTIONS = 0.03775, 0.03779, 0.192, 0.001, 256


@pytest.fixture(scope="module")
def bodies():
    peg = MeshBody("peg", tb.peg_mesh(R_PEG, DEPTH, CHAMFER, SECTIONS))
    hole = MeshBody("hole", tb.bore_block(R_HOLE, DEPTH, CHAMFER, SECTIONS, outer=0.06))
    pair = PegInHole("peg", "peg_tip", "hole", "hole_mouth", peg_radius=R_PEG, hole_radius=R_HOLE, hole_depth=DEPTH,
                     peg_chamfer=CHAMFER, hole_chamfer=CHAMFER, peg_length=DEPTH,
                     top_face_width=0.06 - R_HOLE - CHAMFER)
    # the peg mesh has its tip at its origin with the body along +z: its tip frame is a half turn about x
    pair.T_peg_part_frame = np.diag([1.0, -1.0, -1.0, 1.0])
    pair.T_hole_part_frame = np.eye(4)
    return peg, hole, pair


def peg_pose(tip_xyz, tilt_y=0.0) -> np.ndarray:
    T = np.eye(4)
    c, s = np.cos(tilt_y), np.sin(tilt_y)
    T[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    T[:3, 3] = tip_xyz
    return T


def fcl_contacts(peg: MeshBody, hole: MeshBody, T: np.ndarray):
    peg.set_pose(T)
    hole.set_pose(np.eye(4))
    req = fcl.CollisionRequest(num_max_contacts=100000, enable_contact=True)
    res = fcl.CollisionResult()
    fcl.collide(peg.obj, hole.obj, req, res)
    pos = np.array([c.pos for c in res.contacts]).reshape(-1, 3)
    depth = np.array([c.penetration_depth for c in res.contacts])
    normal = -np.array([c.normal for c in res.contacts]).reshape(-1, 3)  # push on the peg
    # leave out FCL's contacts on the hole's edge circles (see the module docstring)
    rho = np.hypot(pos[:, 0], pos[:, 1])
    edges = np.array([[R_HOLE + CHAMFER, 0.0], [R_HOLE, -CHAMFER], [R_HOLE, -DEPTH]])
    on_edge = np.min(np.hypot(rho[:, None] - edges[None, :, 0], pos[:, 2][:, None] - edges[None, :, 1]), axis=1) < 1e-4
    keep = ~on_edge
    return pos[keep], depth[keep], normal[keep]


CASES = {
    # name: (tip position, tilt about y, features to compare)
    "wall": ((1.0e-4, 0.0, -0.05), 0.0, {"wall"}),
    "wall_deep": ((2.0e-4, 0.0, -0.15), 0.0, {"wall"}),
    "chamfer": ((2.0e-3, 0.0, -0.4e-3), 0.0, {"chamfer"}),
    "chamfer_shallow": ((1.9e-3, 0.0, -0.4e-3), 0.0, {"chamfer"}),
    "two_point_tilt": ((1.2e-4, 0.0, -0.05), -0.004, {"wall"}),
    "bottom": ((0.0, 0.0, -DEPTH - 5e-5), 0.0, {"bottom"}),
    "top_face": ((4.0e-3, 0.0, -1.0e-4), 0.0, {"top_face"}),
    "tilted_tip_on_wall": ((1.0e-4, 0.0, -0.02), -0.006, {"wall"}),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_penetration_and_normal_agree_with_fcl(bodies, case):
    peg, hole, pair = bodies
    tip, tilt, features = CASES[case]
    T = peg_pose(tip, tilt)
    analytic = [c for c in pair.contacts(T, np.eye(4)) if c.source.split("/")[-1] in features]
    assert analytic, f"{case}: the analytic model found no {features} contact"
    pos, depth, normal = fcl_contacts(peg, hole, T)
    assert len(depth), f"{case}: FCL found no contact"
    for c in analytic:
        near = np.linalg.norm(pos - np.array(c.point), axis=1) < 3e-3
        assert near.any(), f"{case}: no FCL contact near the analytic {c.source}"
        same = near & (normal @ np.array(c.normal) > 0.995)
        assert same.any(), f"{case}: no FCL contact near {c.source} with its normal {c.normal}"
        assert depth[same].max() == pytest.approx(c.depth, rel=0.03, abs=2e-6), f"{case}: {c.source}"


def test_both_find_nothing_where_the_peg_is_clear(bodies):
    peg, hole, pair = bodies
    for T in (peg_pose((0.0, 0.0, -0.1)), peg_pose((1.0e-5, 0.0, -0.1)), peg_pose((0.0, 0.0, 0.002))):
        assert pair.contacts(T, np.eye(4)) == []
        assert len(fcl_contacts(peg, hole, T)[1]) == 0


def test_package_meshes_agree_with_the_package_pair(package):
    """The same check on the committed package's housing and big rotor (306 sections each)."""
    world, inserts = package
    pair = tb.package_pair(inserts["big_rotor"])
    pair.bind(world)
    housing, rotor = world.part("housing"), world.part("big_rotor")
    hb, rb = MeshBody.load("housing", world.mesh_path(housing)), MeshBody.load("big_rotor", world.mesh_path(rotor))
    T_h = housing.pose.matrix()
    hb.set_pose(T_h)
    for height, lateral, feature in ((-0.08, (4.0e-5 + 6e-5, 0.0), "wall"), (-0.192 - 4e-5, (0.0, 0.0), "bottom")):
        T = tb.pose_above(world, pair, height, lateral)
        analytic = [c for c in pair.contacts(T, T_h) if c.source.endswith("/" + feature)]
        assert analytic
        rb.set_pose(T)
        req, res = fcl.CollisionRequest(num_max_contacts=100000, enable_contact=True), fcl.CollisionResult()
        fcl.collide(rb.obj, hb.obj, req, res)
        pos = np.array([c.pos for c in res.contacts])
        depth = np.array([c.penetration_depth for c in res.contacts])
        normal = -np.array([c.normal for c in res.contacts])
        for c in analytic:
            same = (np.linalg.norm(pos - np.array(c.point), axis=1) < 3e-3) & (normal @ np.array(c.normal) > 0.995)
            assert same.any(), f"package {feature}: no FCL contact like {c.source}"
            assert depth[same].max() == pytest.approx(c.depth, rel=0.06, abs=3e-6)


def test_random_wall_and_bottom_poses_agree_with_fcl(bodies):
    """A fixed-seed sweep of offsets along vertex columns, depths and small tilts in the bore."""
    peg, hole, pair = bodies
    rng = np.random.default_rng(2018)
    step = 2 * np.pi / SECTIONS
    checked = 0
    for _ in range(40):
        angle = step * rng.integers(SECTIONS)
        offset = rng.uniform(0.06e-3, 0.25e-3)
        depth = rng.choice([rng.uniform(0.01, 0.18), DEPTH + rng.uniform(1e-5, 8e-5)])
        T = peg_pose((offset * np.cos(angle), offset * np.sin(angle), -depth))
        analytic = [c for c in pair.contacts(T, np.eye(4)) if c.source.split("/")[-1] in ("wall", "bottom")]
        pos, fdepth, normal = fcl_contacts(peg, hole, T)
        for c in analytic:
            same = (np.linalg.norm(pos - np.array(c.point), axis=1) < 3e-3) & (normal @ np.array(c.normal) > 0.995)
            assert same.any(), f"no FCL contact like {c.source} at offset {offset:.2e}, depth {depth:.4f}"
            assert fdepth[same].max() == pytest.approx(c.depth, rel=0.03, abs=2e-6)
            checked += 1
    assert checked >= 40


def test_the_clear_in_the_bore_exit_agrees_with_fcl_on_both_sides_of_the_clearance(bodies):
    """Just inside the clearance both find nothing (the analytic bounding-cylinder exit); just beyond it both touch."""
    peg, hole, pair = bodies
    rng = np.random.default_rng(11)
    step, clearance = 2 * np.pi / SECTIONS, R_HOLE - R_PEG
    for inside in (True, False) * 8:
        angle = step * rng.integers(SECTIONS)
        offset = clearance * (rng.uniform(0.5, 0.9) if inside else rng.uniform(1.2, 2.0))
        T = peg_pose((offset * np.cos(angle), offset * np.sin(angle), -rng.uniform(0.01, 0.18)))
        analytic, fcl_depth = pair.hits(T, np.eye(4)), fcl_contacts(peg, hole, T)[1]
        assert (analytic == []) == inside and (len(fcl_depth) == 0) == inside, f"offset {offset:.2e}"
