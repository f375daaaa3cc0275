"""The joint-velocity simulator: limits, lag and delay, gripper, grasp with pose error, determinism."""
import numpy as np
import pytest

from skills.contact import FTSensor
from skills.robot import load_robot
from skills.sim import SimConfig, Simulator
from skills.sim.cell import compressor_cell

Q0 = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.fixture(scope="module")
def cell():
    return compressor_cell(with_pairs=False)


def test_velocity_command_is_integrated_exactly(robot, cell):
    sim = Simulator(robot, cell.world, Q0)
    qd = np.array([0.1, -0.2, 0.3, 0.1, 0.0, -0.1, 0.2])
    for _ in range(100):
        sim.step(qd)
    assert np.allclose(sim.q, Q0 + qd * 0.1)
    assert sim.t == pytest.approx(0.1)
    assert not sim.events


def test_velocity_limit_clips_and_records(robot, cell):
    sim = Simulator(robot, cell.world, Q0)
    qd = np.zeros(7)
    qd[0] = 10.0
    sim.step(qd)
    assert sim.qd[0] == pytest.approx(robot.v_max[0])
    assert [e.kind for e in sim.events] == ["velocity_limit"]
    assert sim.events[0].detail["joint"] == 0


def test_position_limit_is_never_exceeded(robot, cell):
    q0 = Q0.copy()
    q0[3] = robot.q_min[3] + 0.01
    sim = Simulator(robot, cell.world, q0)
    qd = np.zeros(7)
    qd[3] = -1.0
    for _ in range(100):
        sim.step(qd)
        assert robot.q_min[3] <= sim.q[3] <= robot.q_max[3]
    assert sim.q[3] == pytest.approx(robot.q_min[3])
    assert any(e.kind == "position_limit" and e.detail["joint"] == 3 for e in sim.events)


def test_lag_and_transport_delay(robot, cell):
    qd = np.full(7, 0.1)
    sim = Simulator(robot, cell.world, Q0, SimConfig(delay_cycles=3))
    seen = []
    for _ in range(5):
        sim.step(qd)
        seen.append(sim.qd[0])
    assert seen == pytest.approx([0.0, 0.0, 0.0, 0.1, 0.1])
    sim = Simulator(robot, cell.world, Q0, SimConfig(lag_time_constant=0.01))
    for _ in range(10):  # one time constant
        sim.step(qd)
    assert sim.qd[0] == pytest.approx(0.1 * (1 - (0.01 / 0.011) ** 10), rel=1e-9)
    assert 0.06 < sim.qd[0] < 0.065


def _at_grasp(robot, sim, cell, part, error=np.zeros(3)):
    """Put the part so its grasp frame sits at the TCP (plus a position error in world axes)."""
    frame = next(f for f in cell.world.part(part).frames if f.role == "grasp")
    T_tcp = sim.T_world_tcp
    T_part = T_tcp @ np.linalg.inv(frame.pose.matrix() @ frame.tcp_offset())
    T_part[:3, 3] += error
    sim.part_pose[part] = T_part
    return T_part.copy()


def test_grasp_attaches_with_its_pose_error_and_release_leaves_the_part(robot, cell):
    sim = Simulator(robot, cell.world, Q0, SimConfig(gripper_time=0.2))
    err = np.array([0.003, -0.002, 0.0])
    T_part = _at_grasp(robot, sim, cell, "small_rotor", err)
    sim.close_gripper()
    for _ in range(199):
        sim.step(np.zeros(7))
    assert sim.held is None and sim.gripper.state == "closing"
    sim.step(np.zeros(7))
    assert sim.held == "small_rotor" and sim.gripper.state == "closed"
    grasped = [e for e in sim.events if e.kind == "grasped"][0]
    assert grasped.detail["position_error"] == pytest.approx(np.linalg.norm(err), abs=1e-9)
    # it moves rigidly with the TCP, keeping the error
    T_rel = np.linalg.inv(sim.T_world_tcp) @ T_part
    qd = np.array([0.2, 0.0, 0.0, 0.1, 0.0, 0.0, 0.3])
    for _ in range(300):
        sim.step(qd)
    assert np.allclose(sim.part_pose["small_rotor"], sim.T_world_tcp @ T_rel, atol=1e-12)
    where = sim.part_pose["small_rotor"].copy()
    sim.open_gripper()
    for _ in range(200):
        sim.step(np.zeros(7))
    assert sim.held is None and any(e.kind == "released" for e in sim.events)
    for _ in range(100):
        sim.step(-qd)
    assert np.allclose(sim.part_pose["small_rotor"], where)


def test_closing_away_from_any_grasp_frame_misses(robot, cell):
    sim = Simulator(robot, cell.world, Q0, SimConfig(gripper_time=0.1))
    _at_grasp(robot, sim, cell, "small_rotor", np.array([0.02, 0.0, 0.0]))  # beyond the 10 mm tolerance
    sim.close_gripper()
    for _ in range(100):
        sim.step(np.zeros(7))
    assert sim.held is None
    assert [e.kind for e in sim.events] == ["gripper_closed", "grasp_missed"]


def test_deterministic_for_a_seed(robot, cell):
    def run(seed):
        sim = Simulator(robot, cell.world, Q0, SimConfig(seed=seed),
                        sensor=FTSensor(bias=[0.5, 0, 0, 0, 0, 0], noise_std=(0.3, 0.01), seed=seed))
        out = []
        for i in range(50):
            sim.step(np.full(7, 0.01 * np.sin(i)))
            out.append(sim.ft.copy())
        return np.array(out), sim.q.copy()
    a, qa = run(3)
    b, qb = run(3)
    c, _ = run(4)
    assert np.array_equal(a, b) and np.array_equal(qa, qb)
    assert not np.array_equal(a, c)
    assert a[:, 0].mean() == pytest.approx(0.5, abs=0.15)  # free motion: bias plus noise only


def test_sensor_reads_the_held_part_wrench_moved_to_its_origin_and_axes(robot, cell):
    sim = Simulator(robot, cell.world, Q0, SimConfig(gripper_time=0.01))
    _at_grasp(robot, sim, cell, "big_rotor", np.array([0.001, 0.0, 0.0]))
    sim.close_gripper()
    for _ in range(10):
        sim.step(np.zeros(7))
    assert sim.held == "big_rotor"
    f, tau = np.array([1.0, -2.0, 30.0]), np.array([0.1, 0.2, -0.3])
    sim.wrench_world[:] = [*f, *tau]
    sim._sense()
    Ts, p = sim.T_world_sensor, sim.part_pose["big_rotor"][:3, 3]
    R = Ts[:3, :3]
    assert np.allclose(sim.ft[:3], R.T @ f)
    assert np.allclose(sim.ft[3:], R.T @ (tau + np.cross(p - Ts[:3, 3], f)))


def test_a_rotated_robot_base_moves_held_parts_and_the_sensor_consistently(robot, cell):
    import math

    from skills.world import FramedPose

    world = cell.world.model_copy(update={"robot_base": FramedPose(
        xyz=[0.1, -0.2, 0.05], wxyz=[math.cos(0.4), 0.0, 0.0, math.sin(0.4)], relative_to="world")})
    sim = Simulator(robot, world, Q0, SimConfig(gripper_time=0.01))
    T_part = _at_grasp(robot, sim, cell, "small_rotor")
    sim.close_gripper()
    for _ in range(10):
        sim.step(np.zeros(7))
    T_rel = np.linalg.inv(sim.T_world_tcp) @ T_part
    for _ in range(200):
        sim.step(np.array([0.3, -0.2, 0.1, 0.2, 0.0, 0.1, 0.4]))
    assert np.allclose(sim.part_pose["small_rotor"], sim.T_world_tcp @ T_rel, atol=1e-12)
    T_s = world.robot_base.matrix() @ sim.robot.fk(sim.q, sim.robot.ft_sensor)
    assert np.allclose(sim.T_world_sensor, T_s)


class _Couple:
    """A contact that puts a pure torque on the held part (world axes), ramped by the test."""

    def __init__(self) -> None:
        self.wrench = np.zeros(6)

    def set_held(self, part):
        pass

    def step(self, T, twist, dt):
        return self


def _holding_big_rotor(robot, cell, **sim_kw) -> tuple[Simulator, _Couple]:
    """A simulator whose gripper has closed on the big rotor, with a `_Couple` as its contact model."""
    contact = _Couple()
    sim = Simulator(robot, cell.world, Q0, SimConfig(gripper_time=0.01), contact=contact, **sim_kw)
    _at_grasp(robot, sim, cell, "big_rotor")
    sim.close_gripper()
    for _ in range(12):
        sim.step(np.zeros(7))
    return sim, contact


def _turn_about(axis: np.ndarray, R0: np.ndarray, R: np.ndarray) -> float:
    """The signed rotation angle of R relative to R0 about the world axis `axis` (a pure rotation about it)."""
    dR = R @ R0.T
    return float(np.arctan2(axis @ np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) / 2,
                            (np.trace(dR) - 1) / 2))


def test_a_torque_ramp_turns_the_held_part_elastically_then_it_slips_at_mu_f_span_over_2(robot, cell):
    from skills.sim.grasp import GraspModel

    grasp = GraspModel()
    sim, contact = _holding_big_rotor(robot, cell, grasp=grasp, grip_elastic=True)
    assert sim.held == "big_rotor"
    T_tcp = sim.T_world_tcp
    axis, p_tcp = T_tcp[:3, 0], T_tcp[:3, 3]  # the fingers close along the TCP's x
    T0 = sim.part_pose["big_rotor"].copy()
    point_at_tcp = np.linalg.inv(T0) @ np.append(p_tcp, 1.0)  # the part's point between the pads
    K, tau_slip = grasp.rotational_stiffness, grasp.slip_torque
    assert tau_slip == pytest.approx(0.3 * 400 * 0.04 / 2)
    # a staircase of torques, each held until the grip has settled (600 steps, twelve of its time constants)
    turned = 0.0
    for level in (0.25, 0.5, 0.75, 0.9, 0.95, 0.98, 1.02, 1.05, 1.2):
        contact.wrench[3:] = level * tau_slip * axis
        history = []
        for _ in range(600):
            sim.step(np.zeros(7))
            T = sim.part_pose["big_rotor"]
            history.append(_turn_about(axis, T0[:3, :3], T[:3, :3]))
            assert np.allclose(T @ point_at_tcp, np.append(p_tcp, 1.0), atol=1e-9)  # turns about the finger axis
        turned, creep = history[-1], history[-1] - history[-100]
        if level < 1.0:  # held by friction: elastic, θ = τ/K_θ, and it stays there
            assert turned == pytest.approx(level * tau_slip / K, rel=0.01) and abs(creep) < 1e-6
            assert not any(e.kind == "grasp_slipped" for e in sim.events)
        else:  # past μF·span/2 the part keeps turning in the fingers
            assert creep > 1e-5
            assert any(e.kind == "grasp_slipped" for e in sim.events)
    contact.wrench[:] = 0.0  # unloaded, the elastic part springs back; the slip stays
    for _ in range(400):
        sim.step(np.zeros(7))
    kept = _turn_about(axis, T0[:3, :3], sim.part_pose["big_rotor"][:3, :3])
    assert kept > 0.01 and kept == pytest.approx(turned - tau_slip / K, rel=0.02)


def test_without_the_elastic_turn_the_part_holds_still_until_it_slips_at_mu_f_span_over_2(robot, cell):
    """build_simulator's mode (the runner's admittance is the compliance): rigid below τ_slip, turning past it."""
    from skills.sim.grasp import GraspModel

    grasp = GraspModel()
    sim, contact = _holding_big_rotor(robot, cell, grasp=grasp, grip_elastic=False)
    axis, T0 = sim.T_world_tcp[:3, 0], sim.part_pose["big_rotor"].copy()
    for level, turns in ((0.97, False), (1.03, True)):
        contact.wrench[3:] = level * grasp.slip_torque * axis
        for _ in range(50):
            sim.step(np.zeros(7))
        turned = _turn_about(axis, T0[:3, :3], sim.part_pose["big_rotor"][:3, :3])
        assert (turned > 1e-6) == turns and (turns or turned == 0.0)


def test_a_slip_changes_the_parts_pose_in_the_hand_for_good(robot, cell):
    """The default grasp (no elastic turn): a load past τ_slip turns the part about the finger axis through
    the TCP; the turn stays when the load goes and rides with the hand as the robot moves; below τ_slip the
    part holds still. One grasp_slipped event per slip, however long it lasts."""
    sim, contact = _holding_big_rotor(robot, cell)
    T_tcp = sim.T_world_tcp
    axis, tau_slip = T_tcp[:3, 0], sim.grasp.slip_torque
    assert tau_slip == pytest.approx(0.3 * 400 * 0.04 / 2)  # the default gripper: μ F span / 2
    in_hand0 = np.linalg.inv(T_tcp) @ sim.part_pose["big_rotor"]
    slips = []  # per load level: the in-hand turn about the finger axis after each of its 100 steps
    for level in (0.95, 1.3, 0.0, 1.3, 0.0):
        contact.wrench[3:] = level * tau_slip * axis
        history = []
        for _ in range(100):
            sim.step(np.zeros(7))
            in_hand = np.linalg.inv(sim.T_world_tcp) @ sim.part_pose["big_rotor"]
            history.append(_turn_about(np.array([1.0, 0.0, 0.0]), in_hand0[:3, :3], in_hand[:3, :3]))  # TCP x
        slips.append(np.array(history))
    assert np.all(slips[0] == 0.0)                                       # friction holds below τ_slip
    assert slips[1][-1] > slips[1][0] + 1e-4                             # past it, the part turns in the hand
    assert slips[2][-1] == slips[2][1] >= slips[1][-1]                   # and stays turned when unloaded
    assert slips[3][-1] > slips[2][-1] + 1e-4 and slips[4][-1] == slips[4][1]  # a second slip adds to it
    assert sum(e.kind == "grasp_slipped" for e in sim.events) == 2
    T_rel = np.linalg.inv(sim.T_world_tcp) @ sim.part_pose["big_rotor"]
    for _ in range(200):  # the hand moves away, the part keeps its new pose in it
        sim.step(np.array([0.3, -0.2, 0.1, 0.2, 0.0, 0.1, 0.4]))
    assert np.allclose(np.linalg.inv(sim.T_world_tcp) @ sim.part_pose["big_rotor"], T_rel, atol=1e-12)
    assert not np.allclose(T_rel, in_hand0, atol=1e-6)


def test_a_rigid_hand_is_an_explicit_opt_out(robot, cell):
    sim, contact = _holding_big_rotor(robot, cell, grasp=None)
    in_hand0 = np.linalg.inv(sim.T_world_tcp) @ sim.part_pose["big_rotor"]
    contact.wrench[3:] = 10.0 * sim.T_world_tcp[:3, 0]  # four times τ_slip of the default gripper
    for _ in range(100):
        sim.step(np.zeros(7))
    assert np.allclose(np.linalg.inv(sim.T_world_tcp) @ sim.part_pose["big_rotor"], in_hand0, atol=1e-12)
    assert not any(e.kind == "grasp_slipped" for e in sim.events)
