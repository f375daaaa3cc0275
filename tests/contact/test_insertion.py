"""Behaviours 3–6 on the committed compressor package's rotors and housing (insertion.py drives them).

3. a peg offset laterally by less than its chamfer slides into the hole under axial force;
4. with a small grasp tilt the walls carry normal force, the axial drag is μ times it, and on the
   rotors it is roughly constant and of the order of paper 4's 10 N — from the holder's stiffness,
   the tilt, the contact stiffness and μ, nothing hard-coded;
5. at the bottom the velocity goes to zero and the measured force settles at the setpoint;
6. a tilt well beyond c/μ with axial force alone wedges (two-point contact inside μD, Whitney) and
   stalls; the same case with the paper's quadrature dither gets at least twice as far.
"""
from __future__ import annotations

import numpy as np
import pytest

from .insertion import TABLE_II, clearance_ratio, insert

FREE_SPEED = K = 1.5e-3 * 33.5  # the driver's speed in free space for the big rotor, m/s


def two_point_depth(run) -> float:
    both = [r.normal_force("wall") > 0.5 and r.normal_force("peg_side") > 0.5 for r in run.driver.trace.results]
    idx = np.flatnonzero(both)
    assert len(idx), "no two-point contact happened"
    return float(run.depth[idx[0]])


@pytest.mark.parametrize("offset", [0.4e-3, 0.8e-3])
def test_lateral_offset_within_the_chamfer_slides_in(package, offset):
    run = insert(package, "big_rotor", lateral=(offset, 0.0), holder_stiffness=0.0, rotation_gain=0.0, seconds=1.5)
    chamfered = [r for r in run.driver.trace.results if any(c.source.endswith("/peg_chamfer") or
                                                           c.source.endswith("/chamfer") for c in r.contacts)]
    assert chamfered, "the peg never touched a chamfer"
    assert run.final_depth > 0.05
    tip = run.driver.task_pose()[:3, 3]
    mouth = run.model.part_pose("housing") @ run.pair.T_hole_part_frame
    lateral = np.linalg.inv(mouth)[:3, :3] @ (tip - mouth[:3, 3])
    assert np.hypot(lateral[0], lateral[1]) <= run.pair.hole_radius - run.pair.peg_radius + 1e-5


def test_lateral_offset_beyond_the_chamfer_rests_on_the_top_face(package):
    run = insert(package, "big_rotor", lateral=(1.5e-3, 0.0), holder_stiffness=0.0, rotation_gain=0.0, seconds=1.0)
    assert -1e-3 < run.final_depth < 1e-3
    assert run.drag[-1] == pytest.approx(-TABLE_II["big_rotor"][0], rel=0.01)
    assert run.driver.trace.results[-1].normal_force("top_face") > 30.0


@pytest.fixture(scope="module")
def tilted_insertions(package):
    """Both rotors with a 5 mrad grasp tilt (below c/μ = 7 mrad) in a stiff holder, run to the bottom."""
    return {part: insert(package, part, tilt=0.005, seconds=7.0, noise=(0.2, 0.02), seed=11)
            for part in ("small_rotor", "big_rotor")}


@pytest.mark.parametrize("part", ["small_rotor", "big_rotor"])
def test_tilted_insertion_drag_is_mu_times_the_wall_force_and_about_10_newton(tilted_insertions, part):
    run = tilted_insertions[part]
    mu = run.model.coefficients(part, "housing").mu
    window = (run.depth > 0.06) & (run.depth < 0.18)
    drag, walls, speed = run.drag[window], run.wall_normal[window], run.speed[window]
    assert np.all(walls > 20.0)                                   # the walls carry the misalignment
    assert np.allclose(drag, mu * walls, rtol=0.05)               # Coulomb drag along the axis
    assert 5.0 < np.median(drag) < 20.0                           # of the order of paper 4's 10 N
    assert drag.max() / drag.min() < 1.6                          # roughly constant
    assert speed.std() / speed.mean() < 0.1                       # at about constant velocity
    # Whitney: two-point contact begins at a depth of about c·D/θ
    c, D = clearance_ratio(run.pair), 2 * run.pair.hole_radius
    assert two_point_depth(run) == pytest.approx(c * D / 0.005, rel=0.3)


@pytest.mark.parametrize("part", ["small_rotor", "big_rotor"])
def test_at_the_bottom_velocity_goes_to_zero_and_force_settles_at_the_setpoint(tilted_insertions, part):
    run = tilted_insertions[part]
    setpoint = TABLE_II[part][0]
    last = slice(-500, None)
    assert run.final_depth == pytest.approx(run.pair.hole_depth, abs=2e-4)
    assert abs(run.speed[last].mean()) < 1e-5              # from ~33 mm/s to zero, up to the sensor noise
    assert np.ptp(run.depth[last]) < 2e-6
    assert run.measured_fz[last].mean() == pytest.approx(setpoint, abs=0.05)   # the sensor's noisy reading
    assert run.driver.trace.results[-1].normal_force("bottom") > 0.5 * abs(setpoint)


WEDGE = dict(mu=0.3, holder_stiffness=150.0, rotation_gain=0.1, seconds=6.0, noise=(0.2, 0.02), seed=5)


@pytest.fixture(scope="module")
def wedging(package):
    run = insert(package, "big_rotor", tilt=0.0, **WEDGE)  # only for c
    c = clearance_ratio(run.pair)
    return {
        "c": c,
        "below": insert(package, "big_rotor", tilt=0.5 * c / WEDGE["mu"], **WEDGE),
        "wedged": insert(package, "big_rotor", tilt=6 * c / WEDGE["mu"], **WEDGE),
        "dithered": insert(package, "big_rotor", tilt=6 * c / WEDGE["mu"], dither=TABLE_II["big_rotor"][1], **WEDGE),
    }


def test_tilt_below_c_over_mu_goes_in(wedging):
    run = wedging["below"]
    assert run.final_depth == pytest.approx(run.pair.hole_depth, abs=2e-4)


def test_tilt_beyond_c_over_mu_wedges_and_stalls(wedging):
    run = wedging["wedged"]
    mu_d = WEDGE["mu"] * 2 * run.pair.hole_radius
    assert two_point_depth(run) < 0.5 * mu_d          # two-point contact well inside μD (Whitney)
    assert run.final_depth < 1.5 * mu_d               # and stuck near it
    assert abs(run.speed[-1000:].mean()) < 0.01 * FREE_SPEED
    assert run.drag[-1000:].mean() == pytest.approx(-TABLE_II["big_rotor"][0], rel=0.05)  # friction holds it all


def test_dither_frees_the_wedged_peg(wedging):
    stuck, dithered = wedging["wedged"], wedging["dithered"]
    assert dithered.final_depth > 2 * stuck.final_depth
    assert dithered.speed[-1000:].mean() > 0.1 * FREE_SPEED  # and still moving in


def test_the_insertion_is_deterministic_for_a_seed(package, wedging):
    tilt = 6 * wedging["c"] / WEDGE["mu"]
    args = dict(WEDGE, seconds=1.0)
    a = insert(package, "big_rotor", tilt=tilt, dither=1.33, **args)
    b = insert(package, "big_rotor", tilt=tilt, dither=1.33, **args)
    other = insert(package, "big_rotor", tilt=tilt, dither=1.33, **dict(args, seed=6))
    assert np.array_equal(a.driver.trace.array("measured"), b.driver.trace.array("measured"))
    assert np.array_equal(a.driver.T, b.driver.T)
    assert not np.array_equal(a.driver.T, other.driver.T)
