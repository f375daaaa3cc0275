"""The F/T sensor (bias, noise, determinism per seed) and the contact parameters (pair overrides, bad input)."""
from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from skills.contact import ContactError, ContactModel, ContactParams, FTSensor, MaterialPair, PegInHole
from skills.contact import testbed as tb


def test_sensor_adds_bias_and_noise_deterministically_per_seed():
    bias = [0.5, -0.2, 1.0, 0.01, 0.0, -0.02]
    w = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.3])
    first = FTSensor(bias, (0.1, 0.01), seed=3).measure(w)
    s1, s2, s3 = (FTSensor(bias, (0.1, 0.01), seed=s) for s in (3, 3, 4))
    m1 = np.array([s1.measure(w) for _ in range(4000)])
    m2 = np.array([s2.measure(w) for _ in range(4000)])
    m3 = np.array([s3.measure(w) for _ in range(4000)])
    assert np.array_equal(m1, m2) and not np.array_equal(m1, m3)
    assert np.array_equal(first, m1[0])
    assert np.allclose(m1.mean(axis=0), w + bias, atol=4 * 0.1 / np.sqrt(4000))
    assert np.allclose(m1.std(axis=0), [0.1] * 3 + [0.01] * 3, rtol=0.06)
    s1.reset()
    assert np.array_equal(s1.measure(w), m1[0])


def test_noiseless_sensor_returns_wrench_plus_bias():
    assert np.array_equal(FTSensor([1.0] * 6).measure(np.zeros(6)), np.ones(6))
    with pytest.raises(ValueError, match="noise_std"):
        FTSensor(noise_std=(-1.0, 0.0))


def test_material_pair_overrides_the_defaults_in_either_order():
    p = ContactParams(stiffness=1e5, mu=0.1, pairs=[MaterialPair(a="steel", b="aluminium", mu=0.4, stiffness=3e5)])
    for a, b in (("steel", "aluminium"), ("aluminium", "steel")):
        c = p.resolve(a, b)
        assert (c.mu, c.stiffness, c.damping) == (0.4, 3e5, p.damping)
    c = p.resolve("steel", "steel")
    assert (c.mu, c.stiffness) == (0.1, 1e5)
    assert c.tangential_stiffness == pytest.approx(1e5 / 4)


def test_bad_parameters_are_refused_with_the_field_named():
    with pytest.raises(ValidationError, match="stiffness"):
        ContactParams(stiffness=-1.0)
    with pytest.raises(ContactError, match="peg_chamfer"):
        PegInHole("a", "af", "b", "bf", peg_radius=0.01, hole_radius=0.0101, hole_depth=0.05, peg_chamfer=0.02)
    with pytest.raises(ContactError, match="hole_radius"):
        PegInHole("a", "af", "b", "bf", peg_radius=0.01, hole_radius=0.0, hole_depth=0.05)


def test_pairs_name_frames_that_exist_on_their_parts(package):
    world, inserts = package
    wrong = PegInHole("big_rotor", "small_rotor_body", "housing", "housing_big_bore",
                      peg_radius=0.0377, hole_radius=0.0378, hole_depth=0.192)
    with pytest.raises(ContactError, match="'small_rotor_body' belongs to part 'small_rotor'"):
        ContactModel(world, ContactParams(), [wrong], load_meshes=False)
    missing = PegInHole("big_rotor", "nope", "housing", "housing_big_bore",
                        peg_radius=0.0377, hole_radius=0.0378, hole_depth=0.192)
    with pytest.raises(ContactError, match="no frame named 'nope'"):
        ContactModel(world, ContactParams(), [missing], load_meshes=False)
    model = ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], load_meshes=False)
    with pytest.raises(ContactError, match="no part named 'gear'"):
        model.set_held("gear")


def test_reset_forgets_the_friction_anchors(plate_world):
    model = ContactModel(plate_world, ContactParams(stiffness=2e5, mu=0.3))
    model.set_held("block")
    T = np.eye(4)
    T[2, 3] = -1e-4
    model.step(T, np.zeros(6), 1e-3)
    stuck = model.step(T, np.array([1e-3, 0, 0, 0, 0, 0]), 1e-3)  # the anchor stretches
    assert abs(stuck.force[0]) > 0
    model.reset()
    fresh = model.step(T, np.zeros(6), 1e-3)
    assert fresh.force[0] == 0.0


def test_a_released_part_stays_as_an_obstacle_where_it_was_left(plate_world):
    model = ContactModel(plate_world, ContactParams(stiffness=2e5))
    model.set_held("block")
    T = np.eye(4)
    T[:3, 3] = (0.1, 0.0, 0.0)  # resting on the plate, 10 cm along x
    model.step(T, np.zeros(6), 1e-3)
    model.set_held(None)
    assert np.array_equal(model.part_pose("block"), T)
    model.set_held("plate")     # now move the plate up into the left block
    up = np.eye(4)
    up[2, 3] = 1e-4
    res = model.step(up, np.zeros(6), 1e-3)
    assert [c.source for c in res.contacts] == ["mesh:plate/block"]
    assert res.force[2] < 0     # the block pushes the plate back down


def test_step_refuses_malformed_poses_and_twists(plate_world):
    model = ContactModel(plate_world, ContactParams())
    model.set_held("block")
    with pytest.raises(ContactError, match="T_world_held must be a 4x4"):
        model.step(np.eye(3), np.zeros(6), 1e-3)
    with pytest.raises(ContactError, match="twist_world must have 6"):
        model.step(np.eye(4), np.zeros(3), 1e-3)
