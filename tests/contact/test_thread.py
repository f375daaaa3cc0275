"""The helix model of a screw in a threaded hole: thread finding by a reverse turn, advance by the
pitch, the torque rise at seating, and the early torque rise of a cross-threaded start."""
from __future__ import annotations

import math

import numpy as np
import pytest

from skills.contact import ContactModel, ContactParams, ScrewThread
from skills.contact import testbed as tb

from .driver import AdmittanceDriver

AXIAL_FORCE = 10.0
RATE = 2 * math.pi * 2.0  # rad/s: two turns a second


@pytest.fixture(scope="module")
def screw_world(tmp_path_factory):
    return tb.screw_world(tmp_path_factory.mktemp("screw"))


def turn(world, rate: float, seconds: float, tilt: float = 0.0, start_height: float = 0.0015, mu: float = 0.15,
         start_turns: float = 0.0):
    thread = ScrewThread("screw", "screw_tip", "block", "block_thread", **tb.M8)
    model = ContactModel(world, ContactParams(stiffness=2e5, damping=50.0, mu=mu), [thread])
    model.set_held("screw")
    T0 = np.eye(4)
    c, s = math.cos(tilt), math.sin(tilt)
    a = -2 * math.pi * start_turns  # the tightening angle from the thread start, about the hole's −z
    T0[:3, :3] = np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, c, -s], [0, s, c]])
    T0[2, 3] = start_height
    # task frame on the tip, z into the hole; z follows the axial force, x/y comply, spin is commanded
    drv = AdmittanceDriver(model, T0, thread.T_screw_part_frame, gains=[5e-4, 5e-4, 1e-3, 0, 0, 0],
                           setpoint=[0, 0, -AXIAL_FORCE, 0, 0, 0], feed=[0, 0, 0, 0, 0, rate], keep_results=True)
    depth, engaged = [], []
    for _ in range(int(seconds / drv.dt)):
        drv.step()
        depth.append(-(np.linalg.inv(thread.T_hole_part_frame) @ drv.T @ thread.T_screw_part_frame)[2, 3])
        engaged.append(thread.engaged)
    torque = -drv.trace.array("wrench_task")[:, 5]  # the torque resisting the tightening spin
    return thread, drv, np.array(depth), np.array(engaged), torque


def test_reverse_turn_finds_the_thread_start_by_its_drop(screw_world):
    thread, drv, depth, engaged, _ = turn(screw_world, -RATE / 4, 2.5, start_turns=0.6)
    window = 200  # steps: the admittance lets the screw fall at K·F = 10 mm/s
    fall = depth[window:] - depth[:-window]
    fall[:500] = 0.0  # not the approach onto the thread
    i = int(np.argmax(fall))
    # the screw falls (deeper) by about a pitch as its thread start passes the hole's
    assert fall[i] == pytest.approx(tb.M8["pitch"], rel=0.2)
    ramp = depth[i - 400: i]
    assert np.all(np.diff(ramp) < 1e-7) and ramp[0] - ramp[-1] > 0.15 * tb.M8["pitch"]  # it rode up the ramp first
    assert not engaged.any()


def test_tightening_advances_by_the_pitch(screw_world):
    thread, drv, depth, engaged, torque = turn(screw_world, RATE, 6.5)
    assert engaged[-1] and not thread.cross_threaded
    turns = RATE * 1.0 / (2 * math.pi)
    window = slice(2000, 3000)  # engaged, before seating
    advance = depth[window.stop] - depth[window.start]
    assert advance == pytest.approx(turns * tb.M8["pitch"], rel=0.05)
    running = np.median(torque[window])
    axial = -np.median(drv.trace.array("wrench_task")[window, 2])  # what the flank carries while following
    assert 0.5 * AXIAL_FORCE < axial < AXIAL_FORCE
    # lowering the axially pushed screw along its helix: F r_m (μ' − tan λ), μ' = μ / cos β
    mu_eff = 0.15 / math.cos(thread.flank_half_angle)
    expected = axial * thread.r_pitch * (mu_eff - math.tan(thread.lead_angle))
    assert running == pytest.approx(expected, rel=0.2)
    # at the engagement length the head seats and the torque climbs far above the running torque
    seated = int(np.argmax(torque > 3 * running))
    assert seated > window.stop
    assert depth[seated] == pytest.approx(tb.M8["engagement_length"], abs=2e-4)
    assert torque[-1] > 20 * running


def test_cross_threaded_start_makes_the_torque_rise_early(screw_world):
    _, _, depth_ok, _, torque_ok = turn(screw_world, RATE, 3.0)
    thread, _, depth_x, engaged, torque_x = turn(screw_world, RATE, 3.0, tilt=math.radians(5.0))
    assert thread.cross_threaded and engaged[-1]
    at = 0.3 * tb.M8["engagement_length"]
    i_ok, i_x = np.argmax(depth_ok > at), np.argmax(depth_x > at)
    assert 0 < i_x and 0 < i_ok
    assert torque_x[i_x - 50: i_x + 50].mean() > 3 * torque_ok[i_ok - 50: i_ok + 50].mean()


def test_a_screw_far_from_its_hole_touches_no_thread(screw_world):
    """A held part that is the screw of a later task's pair (the belt_drive's pin, the nut on its feeder): no flank
    force while it is nowhere near the hole."""
    thread = ScrewThread("screw", "screw_tip", "block", "block_thread", **tb.M8)
    model = ContactModel(screw_world, ContactParams(stiffness=2e5, damping=50.0), [thread])
    model.set_held("screw")
    T_hole = screw_world.part("block").pose.matrix() @ thread.T_hole_part_frame
    far = T_hole.copy()
    far[:3, 3] += T_hole[:3, :3] @ np.array([0.2, 0.0, -0.003])  # 3 mm "deep", 0.2 m to the side
    T_far = far @ np.linalg.inv(thread.T_screw_part_frame)
    assert not any("flank" in c.source for c, _ in model.raw_contacts(T_far))
    near = T_hole.copy()
    near[:3, 3] += T_hole[:3, :3] @ np.array([0.0, 0.0, -0.003])  # on the axis, 3 mm in: the threads carry it
    assert any("flank" in c.source for c, _ in model.raw_contacts(near @ np.linalg.inv(thread.T_screw_part_frame)))


def test_the_seated_head_tightens_by_the_screw_torque_relation(screw_world):
    """Past snug each turn clamps the joint by joint_stiffness · P; the clamp is internal (the head's push on the
    plate and the thread's pull cancel: the robot still feels only its axial set-point), and the torque resisting
    the turn is the standard relation T = F (0.16 P + 0.58 μ d2 + μ r_h) at that clamp force F."""
    mu = 0.15
    thread = ScrewThread("screw", "screw_tip", "block", "block_thread", **tb.M8)
    model = ContactModel(screw_world, ContactParams(stiffness=2e5, damping=50.0, mu=mu), [thread])
    model.set_held("screw")
    T0 = np.eye(4)
    T0[2, 3] = 0.0015
    drv = AdmittanceDriver(model, T0, thread.T_screw_part_frame, gains=[5e-4, 5e-4, 1e-3, 0, 0, 0],
                           setpoint=[0, 0, -AXIAL_FORCE, 0, 0, 0], feed=[0, 0, 0, 0, 0, RATE], keep_results=True)
    checked = []
    for _ in range(int(8.0 / drv.dt)):
        drv.step()
        expected = thread.tightening_torque(mu)
        if expected > 1.0:  # well past snug: the friction at the head and the flanks slides
            w = drv.trace.array("wrench_task")[-1]
            checked.append((-w[5], expected, -w[2], thread.clamp_force()))
        if expected > 3.0:
            break
    assert checked, "the head never seated"
    torque, expected, axial, clamp = np.array(checked).T
    assert clamp[-1] > 1000.0 and expected[-1] > 3.0  # an M8 at 3 N·m clamps about 1.7 kN
    assert torque == pytest.approx(expected, rel=0.05)
    assert np.all(np.abs(axial) < 3 * AXIAL_FORCE)  # the kilonewtons of clamp never reach the robot
    d2, P, rh = 2 * thread.r_pitch, tb.M8["pitch"], thread.head_radius
    assert expected[-1] == pytest.approx(clamp[-1] * (0.16 * P + 0.58 * mu * d2 + mu * rh), rel=1e-9)


def _flank_force(model, thread, T_tip_in_hole):
    """The flanks' normal force on the screw (hole frame), k·scale·depth along each flank contact's normal."""
    T_hole = model.part_pose("block") @ thread.T_hole_part_frame
    T_part = T_hole @ T_tip_in_hole @ np.linalg.inv(thread.T_screw_part_frame)
    k = model.coefficients("screw", "block").stiffness
    f = np.zeros(3)
    for c, _ in model.raw_contacts(T_part):
        if c.source.endswith("/flank"):
            f += k * c.scale * c.depth * (T_hole[:3, :3].T @ np.array(c.normal))
    return f


def test_engaged_flanks_push_the_screw_back_to_the_thread_axis(screw_world):
    """A V thread's flank normal is tipped by the half angle β towards the axis: moving the engaged screw off
    the axis by δ closes its flanks on that side by δ sin β, so the reaction's radial part is k sin²β/2 · δ (three
    points round each ring, all pressed by the axial preload); farther off, the other side lifts and the centring
    force is what the preload's radial share gives, at most F_axial tan β."""
    thread, drv, depth, engaged, _ = turn(screw_world, RATE, 2.0)
    assert engaged[-1] and depth[-1] > 2 * tb.M8["pitch"]  # two rings engaged (the tip and the top turn)
    model = drv.model
    T = np.linalg.inv(thread.T_hole_part_frame) @ drv.T @ thread.T_screw_part_frame  # the tip in the hole frame
    T[:2, 3] = 0.0
    f0 = _flank_force(model, thread, T)
    beta, k = thread.flank_half_angle, model.coefficients("screw", "block").stiffness
    assert f0[2] > 0.5 * AXIAL_FORCE and np.hypot(f0[0], f0[1]) < 1e-6 * f0[2]  # on the axis: no radial force
    for delta in (5e-6, 1e-5):
        shifted = T.copy()
        shifted[0, 3] = delta
        f = _flank_force(model, thread, shifted)
        assert f[0] == pytest.approx(-k * math.sin(beta) ** 2 / 2 * delta, rel=0.02)  # back towards the axis
        # the flank normal leans along the helix by the lead angle λ: a tangential share cos β sin λ / sin β
        lead = math.cos(beta) * math.sin(thread.lead_angle) / math.sin(beta)
        assert abs(f[1]) == pytest.approx(lead * abs(f[0]), rel=0.02)
    far = T.copy()
    far[0, 3] = 8e-5  # inside the bore's 0.1 mm play, beyond what the preload keeps pressed all round
    f = _flank_force(model, thread, far)
    assert -f0[2] * math.tan(beta) <= f[0] < -0.3 * f0[2] * math.tan(beta)
