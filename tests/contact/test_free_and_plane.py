"""Behaviours 1 and 2: free motion gives zero wrench (up to the noise); pressing on a plane gives
the normal force of its stiffness and the friction of its μ, sticking below μN and slipping at it."""
from __future__ import annotations

import numpy as np
import pytest

from skills.contact import ContactModel, ContactParams, FTSensor, MaterialPair
from skills.contact import testbed as tb

from .conftest import rotor_model
from .driver import AdmittanceDriver

DOWN_TASK = np.diag([1.0, -1.0, -1.0, 1.0])  # task frame on the block's origin, z pointing down


def test_free_motion_gives_zero_wrench_up_to_the_noise(package):
    model, pair = rotor_model(package, "big_rotor")
    world, _ = package
    sensor = FTSensor(noise_std=(0.05, 0.005), seed=7)
    # From 30 mm above the mouth, straight down the bore axis to 150 mm deep, while turning about it.
    T0 = tb.pose_above(world, pair, 0.03)
    drv = AdmittanceDriver(model, T0, pair.T_peg_part_frame, gains=[0.0] * 6, setpoint=[0.0] * 6,
                           feed=[0.0, 0.0, 0.06, 0.0, 0.0, 0.3], sensor=sensor)
    tr = drv.run(3.0)
    true, meas = tr.array("wrench_task"), tr.array("measured")
    assert pair.insertion_depth(drv.T, model.part_pose("housing")) > 0.15
    assert np.all(true == 0.0)
    n = len(meas)
    assert np.all(np.abs(meas[:, :3].mean(axis=0)) < 4 * 0.05 / np.sqrt(n))
    assert np.all(np.abs(meas[:, 3:].mean(axis=0)) < 4 * 0.005 / np.sqrt(n))
    assert np.allclose(meas[:, :3].std(axis=0), 0.05, rtol=0.1)


def test_nothing_held_gives_zero_wrench(package):
    model, _ = rotor_model(package, "big_rotor")
    model.set_held(None)
    res = model.step(np.eye(4), np.zeros(6), 1e-3)
    assert np.all(res.wrench == 0.0) and res.contacts == []


def _press(plate_world, force, mu=0.3, k=2e5, lateral=None, feed_x=0.0, seconds=1.5):
    params = ContactParams(stiffness=k, damping=100.0, mu=0.1, pairs=[MaterialPair(a="steel", b="aluminium", mu=mu)])
    model = ContactModel(plate_world, params)
    model.set_held("block")
    T0 = np.eye(4)
    T0[2, 3] = 0.001  # 1 mm above the plate
    gains = [0.0, 0.0, 2e-3, 0.0, 0.0, 0.0]
    setpoint = [0.0, 0.0, -force, 0.0, 0.0, 0.0]
    if lateral is not None:
        gains[0], setpoint[0] = 2e-3, lateral
    drv = AdmittanceDriver(model, T0, DOWN_TASK, gains=gains, setpoint=setpoint, feed=[feed_x, 0, 0, 0, 0, 0],
                           keep_results=True)
    drv.run(seconds)
    return model, drv


def test_pressing_on_a_plane_gives_the_normal_force_of_its_stiffness(plate_world):
    k, force = 2e5, 20.0
    model, drv = _press(plate_world, force, k=k)
    w = drv.trace.wrench_task[-1]
    assert w[2] == pytest.approx(-force, abs=0.05)  # the plate pushes up: −z in the task frame
    assert np.allclose(w[:2], 0.0, atol=1e-6)
    bottom = drv.T[2, 3]  # the block's bottom face is its origin
    assert -bottom == pytest.approx(force / k, rel=0.02)  # penetration = F / k
    assert drv.trace.results[-1].contacts[0].source == "mesh:block/plate"


def test_sliding_on_a_plane_gives_the_friction_of_its_mu(plate_world):
    force, mu, speed = 20.0, 0.3, 0.01
    model, drv = _press(plate_world, force, mu=mu, feed_x=speed)
    res = drv.trace.results[-1]
    (contact,) = res.contacts
    assert contact.sliding
    fx = drv.trace.wrench_task[-1][0]  # task x = world x
    assert fx == pytest.approx(-mu * force, rel=0.02)  # opposes the motion, at μN (the pair's μ, not the default)


def test_friction_sticks_below_mu_n_and_slips_at_it(plate_world):
    force, mu, K = 20.0, 0.3, 2e-3
    _, stuck = _press(plate_world, force, mu=mu, lateral=0.5 * mu * force, seconds=2.0)
    x = stuck.trace.array("T_held")[:, 0, 3]
    assert abs(x[-1] - x[-500]) < 1e-7                       # at rest: stick
    assert not stuck.trace.results[-1].contacts[0].sliding
    assert abs(x[-1]) < 2 * mu * force / (2e5 / 4)           # only the stick spring's stretch
    _, slipping = _press(plate_world, force, mu=mu, lateral=1.5 * mu * force, seconds=2.0)
    x = slipping.trace.array("T_held")[:, 0, 3]
    v = (x[-1] - x[-501]) / 0.5
    # the admittance moves at K (f − f_des): with friction saturated at μN the speed is K·0.5·μN
    assert abs(v) == pytest.approx(K * 0.5 * mu * force, rel=0.05)
    assert slipping.trace.results[-1].contacts[0].sliding


def test_lid_on_the_housing_and_rotor_tops_gets_one_vertical_patch_each(package):
    """FCL on the package meshes: the lid, lowered 0.1 mm onto the assembled housing and rotors and
    shifted 2 mm, gets k·δ from each part and no side force (FCL's coplanar side-face artefacts,
    reported 0.2 m deep, are dropped)."""
    world, _ = package
    k, depth = 1e5, 1e-4
    model = ContactModel(world, ContactParams(stiffness=k))
    model.set_held("lid")
    T = world.part("lid").pose.matrix()
    T[0, 3] += 2e-3
    T[2, 3] -= depth
    res = model.step(T, np.zeros(6), 1e-3)
    loaded = {c.source: c for c in res.contacts if c.normal_force > 0}
    assert set(loaded) == {"mesh:lid/housing", "mesh:lid/small_rotor", "mesh:lid/big_rotor"}
    assert all(c.normal == pytest.approx((0.0, 0.0, 1.0), abs=1e-6) for c in loaded.values())
    assert res.force[2] == pytest.approx(3 * k * depth, rel=1e-4)  # STL vertices are float32
    assert np.allclose(res.force[:2], 0.0, atol=1e-6)
