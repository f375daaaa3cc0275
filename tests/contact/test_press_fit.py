"""Interference: a peg wider than its bore is squeezed all round, and the press fit's friction stops it at the mouth.

Checked against physics: a coaxial oversize peg feels no net lateral force or torque (the squeeze is symmetric);
the press fit's squeeze is fit_stiffness x radial interference x engaged length; a sliding peg's axial friction is
μ x its total radial squeeze; and a clearance sweep into interference stops the peg within 1 mm of the mouth.
"""
from __future__ import annotations

import numpy as np
import pytest

from skills.atomic.library import FORCE_GAINS
from skills.contact import ContactModel, ContactParams, compiled
from skills.contact import testbed as tb
from skills.contact.oversize import push_oversize_peg
from skills.contact.peg_hole import FIT_STIFFNESS, PRESS_POINTS, RING_POINTS
from skills.sim.cell import CELL_CONTACT_STIFFNESS

from .conftest import AWAY
from .insertion import TABLE_II

PATHS = [False, True] if compiled.module() is not None else [False]
STEP_TRAVEL = FORCE_GAINS[2] * 33.5 * 1e-3  # m: one 1 ms step of cylinder_insert's free travel under 33.5 N


def oversize_model(package, oversize: float, compiled_path: bool, mu: float = 0.15, part: str = "big_rotor"):
    world, inserts = package
    task = inserts[part]
    pair = tb.package_pair(task, hole_diameter=task["parameters"]["peg_diameter"] - oversize)
    model = ContactModel(world, ContactParams(stiffness=CELL_CONTACT_STIFFNESS, mu=mu), [pair], compiled=compiled_path)
    model.set_part_pose("lid", AWAY)
    model.set_held(part)
    return world, model, pair


def torque_about(res, point) -> np.ndarray:
    """The contact wrench's torque about a world point (the result's is about the held part's origin)."""
    return np.sum([np.cross(np.asarray(c.point) - point, c.force) for c in res.contacts], axis=0)


@pytest.mark.parametrize("compiled_path", PATHS)
@pytest.mark.parametrize("oversize", [1e-5, 5e-4])
def test_a_coaxial_oversize_peg_is_squeezed_symmetrically(package, oversize, compiled_path):
    """On the mouth edge (the peg's chamfer) and deeper (its side in the wall): contacts all round, no net lateral
    force or torque, and the press fit's squeeze is fit_stiffness x interference x engaged length."""
    world, model, pair = oversize_model(package, oversize, compiled_path)
    delta = oversize / 2
    for tip_depth in (pair.peg_chamfer - delta / 2, pair.peg_chamfer + 5e-4, pair.peg_chamfer + 0.02):
        T = tb.pose_above(world, pair, -tip_depth)
        res = model.step(T, np.zeros(6), 1e-3)
        total = res.total_normal_force
        assert len(res.contacts) >= RING_POINTS and total > 0
        assert np.hypot(*res.force[:2]) <= 1e-9 * total  # symmetric: not two contacts on +x
        tip = (T @ pair.T_peg_part_frame)[:3, 3]
        assert np.linalg.norm(torque_about(res, tip)) <= 1e-9 * total * pair.peg_radius
        press = [c for c in res.contacts if c.source.endswith("/press_fit")]
        engaged = tip_depth - pair.peg_chamfer  # the peg's side below the mouth (the bore has no chamfer)
        if engaged > 0:
            assert len(press) == PRESS_POINTS
            assert sum(c.normal_force for c in press) == pytest.approx(FIT_STIFFNESS * delta * engaged, rel=1e-9)
        else:
            assert not press and {c.source.rsplit("/", 1)[1] for c in res.contacts} == {"peg_chamfer"}


@pytest.mark.parametrize("compiled_path", PATHS)
def test_a_sliding_press_fit_resists_with_mu_times_its_squeeze(package, compiled_path):
    """Pushed down at a steady 5 mm/s until every contact slides (a light interference, 0.2 µm, whose friction the
    stick springs soon exceed): the axial force equals μ x the total radial squeeze (every normal is radial), and
    the press fit's squeeze is fit_stiffness · δ · engaged length."""
    mu, oversize, speed = 0.2, 2e-7, 5e-3
    world, model, pair = oversize_model(package, oversize, compiled_path, mu=mu)
    axis = model.part_pose(pair.hole_part)[:3, :3] @ pair.T_hole_part_frame[:3, 2]  # out of the hole
    twist = np.concatenate([-speed * axis, np.zeros(3)])
    start = pair.peg_chamfer + 1e-3
    for i in range(200):
        tip_depth = start + i * speed * 1e-3
        res = model.step(tb.pose_above(world, pair, -tip_depth), twist, 1e-3)
    assert all(c.sliding for c in res.contacts) and len(res.contacts) > PRESS_POINTS
    radial = [abs(np.dot(c.normal, axis)) for c in res.contacts]
    assert max(radial) < 1e-12
    squeeze = res.total_normal_force
    assert np.dot(res.force, axis) == pytest.approx(mu * squeeze, rel=1e-9)
    press = sum(c.normal_force for c in res.contacts if c.source.endswith("/press_fit"))
    engaged = tip_depth - pair.peg_chamfer
    assert press == pytest.approx(FIT_STIFFNESS * oversize / 2 * engaged, rel=1e-9)
    assert press > 0.9 * squeeze  # the cell-stiffness ring contacts carry the rest


def test_the_depth_reached_falls_off_with_the_interference_and_stays_under_1_mm(package):
    """Clearance +0.1 .. -0.5 mm on the diameter, the big rotor under its Table II force with the cell's stiffness
    and force gain: the clearance fits slide in, every interference stalls within 1 mm of the mouth, and the depth
    never grows as the fit tightens (to within a tenth of one control step's free travel)."""
    force = TABLE_II["big_rotor"][0]
    sweep = [1e-4, 5e-5, 0.0, -1e-5, -2e-5, -5e-5, -1e-4, -2e-4, -5e-4]  # clearance, m
    runs = [push_oversize_peg(oversize=-c, force=force, seconds=1.5) for c in sweep]
    depths = [r.depth_mm for r in runs]
    free_speed = FORCE_GAINS[2] * abs(force)  # the admittance law's speed with no contact resisting, m/s
    for c, r in zip(sweep, runs):
        if c >= 0:  # sliding in at the free speed for most of the 1.5 s
            assert r.depth_mm > 0.8 * free_speed * 1.5e3 and r.final_speed > 0.9 * free_speed, r
        else:
            assert r.depth_mm < 1.0 and abs(r.final_speed) < 1e-9, r  # stalled within 1 mm of the mouth
            assert r.max_lateral_force_n < 1e-9 * r.press_fit_squeeze_n
    assert all(b <= a + 0.1 * STEP_TRAVEL * 1e3 for a, b in zip(depths, depths[1:])), depths


@pytest.mark.parametrize("part", ["small_rotor", "big_rotor"])
def test_a_peg_0_01_mm_oversize_stops_within_1_mm_of_the_mouth(part):
    """The issue's case: 0.01 mm oversize, the paper's force for 5 s, the cell's stiffness. Without the squeeze
    it went 158 mm in; the press fit holds it where its friction carries the whole force."""
    run = push_oversize_peg(oversize=1e-5, force=TABLE_II[part][0], seconds=5.0, part=part)
    assert 0 < run.depth_mm < 1.0 and abs(run.final_speed) < 1e-9
    assert run.press_fit_friction_n == pytest.approx(-run.force_n, rel=0.02)  # it carries (nearly) all of it
    assert run.press_fit_friction_n <= 0.15 * run.press_fit_squeeze_n  # static friction within μ N
