"""The tip face seated on the bottom: its force and moment do not depend on the number of rim samples.

The face is carried by `face_points` rim samples of stiffness k/n each. For n >= 3 equally spaced
samples Σ cos θ_i = 0 and Σ cos² θ_i = n/2, so a fully seated face (every sample pressed) gets the
normal force k·δ_centre and the tilt moment k·r²/2·θ whatever n is: the default of 4 samples gives
the same seat as 8 or 16, and only a face touching on part of its rim depends on n.
"""
from __future__ import annotations

import numpy as np
import pytest

from skills.contact import testbed as tb

from .conftest import rotor_model

STIFFNESS = 5e5


@pytest.mark.parametrize("tilt", [0.0, 1e-4, -1.5e-4])  # below the wall contact (c/L ≈ 2e-4)
def test_a_fully_seated_face_is_the_same_with_4_8_or_16_samples(package, tilt):
    world, _ = package
    depth, wrenches = 6e-5, {}
    for n in (4, 8, 16):
        model, pair = rotor_model(package, "big_rotor", face_points=n)
        T = tb.pose_above(world, pair, -pair.hole_depth - depth, (0.0, 0.0), (tilt, 0.0))
        res = model.step(T, np.zeros(6), 1e-3)
        faces = [c for c in res.contacts if c.source.endswith("/bottom")]
        assert len(faces) == n and len(res.contacts) == n, f"{n} samples: {[c.source for c in res.contacts]}"
        wrenches[n] = res.wrench
    f_axial = np.linalg.norm(wrenches[8][:3])
    assert f_axial == pytest.approx(STIFFNESS * depth, rel=1e-6)  # the tip centre is `depth` in
    for n in (4, 16):
        np.testing.assert_allclose(wrenches[n], wrenches[8], rtol=1e-9, atol=1e-9 * f_axial)


def test_a_tilted_seat_pushes_back_with_the_rim_ring_stiffness(package):
    """The moment about the tip centre of a seated, tilted face is k·r²/2·θ (its rotational stiffness)."""
    world, _ = package
    tilt, depth = 1.5e-4, 6e-5
    model, pair = rotor_model(package, "big_rotor")
    T = tb.pose_above(world, pair, -pair.hole_depth - depth, (0.0, 0.0), (tilt, 0.0))
    res = model.step(T, np.zeros(6), 1e-3)
    assert {c.source.split("/")[-1] for c in res.contacts} == {"bottom"}
    T_tip = T @ pair.T_peg_part_frame
    r = T_tip[:3, 3] - T[:3, 3]
    moment_at_tip = res.wrench[3:] - np.cross(r, res.wrench[:3])
    mouth_x = (model.part_pose("housing") @ pair.T_hole_part_frame)[:3, 0]
    assert abs(moment_at_tip @ mouth_x) == pytest.approx(STIFFNESS * pair.r_tip ** 2 / 2 * tilt, rel=1e-3)
    assert np.sign(moment_at_tip @ mouth_x) == -np.sign(tilt)  # it turns the face back flat
