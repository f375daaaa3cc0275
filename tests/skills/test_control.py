"""The CLIK controller: constraint bands, QP with slacks, set-based null-space, tangent cone."""
import numpy as np
import pytest

from skills.control import (Clik, Constraint, FrameOrientation, FramePosition, FrameTwist, Kind, MovedFrame, Task,
                            WorldTwist, in_tangent_cone)
from skills.robot import load_robot

Q0 = np.array([0.0, 0.5, 0.0, -1.2, 0.0, 1.0, 0.0])


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _pose_tasks(robot, goal, speed=None, hard_speed=True):
    tcp = MovedFrame(robot, robot.tcp)
    tasks = [Task(Constraint("pos", Kind.EQUALITY, 3, 7, gain=3.0), FramePosition(tcp, goal)),
             Task(Constraint("rot", Kind.EQUALITY, 3, 7, gain=3.0), FrameOrientation(tcp, goal))]
    if speed is not None:
        k = Constraint("speed", Kind.VELOCITY_SET, 3, 7, hard=hard_speed)
        k.lower[:], k.upper[:] = -speed, speed
        tasks.append(Task(k, WorldTwist(tcp)))
    return tcp, tasks


def _run(clik, q, steps, dt=1e-3):
    q = q.copy()
    qds = []
    for _ in range(steps):
        clik.update_kinematics(q)
        qd = clik.step(q).copy()
        qds.append(qd)
        q += qd * dt
    clik.update_kinematics(q)
    return q, np.array(qds)


def _goal(robot, dp, drot):
    import pinocchio as pin
    robot.update(Q0)
    T = robot.pose(robot.tcp).copy()
    T[:3, 3] += dp
    T[:3, :3] = T[:3, :3] @ pin.exp3(np.asarray(drot, float))
    return T


@pytest.mark.parametrize("solver", ["qp", "nullspace"])
def test_equality_constraints_converge_exponentially(robot, solver):
    goal = _goal(robot, [0.05, -0.03, -0.04], [0.1, 0.0, 0.2])
    tcp, tasks = _pose_tasks(robot, goal)
    clik = Clik(robot, tasks, [tcp], solver=solver)
    clik.update_kinematics(Q0)
    clik.step(Q0)  # evaluates the output functions
    e0 = np.linalg.norm(tasks[0].constraint.e)
    q, _ = _run(clik, Q0, 500)  # 0.5 s at gain 3: e should fall to about exp(-1.5) of its start
    e1 = np.linalg.norm(tasks[0].constraint.e)
    assert 0.15 * e0 < e1 < 0.3 * e0
    q, _ = _run(clik, q, 3000)
    assert np.linalg.norm(tasks[0].constraint.e) < 1e-5
    assert np.linalg.norm(tasks[1].constraint.e) < 1e-5


def test_hard_velocity_set_bounds_the_cartesian_speed(robot):
    goal = _goal(robot, [0.2, 0.1, -0.1], [0, 0, 0])
    tcp, tasks = _pose_tasks(robot, goal, speed=0.05)
    clik = Clik(robot, tasks, [tcp])
    q, qds = _run(clik, Q0, 300)
    robot.update(q)
    v = robot.jacobian(robot.tcp)[:3] @ qds[-1]
    assert np.all(np.abs(v) <= 0.05 * (1 + 1e-3))  # within the solver's primal tolerance
    assert np.max(np.abs(v)) > 0.049  # saturated, not stopped


def test_joint_limits_are_a_set_constraint_and_velocity_limits_bounds(robot):
    q = Q0.copy()
    q[6] = robot.q_max[6] - 0.05
    tcp = MovedFrame(robot, robot.tcp)
    spin = Constraint("spin", Kind.VELOCITY_EQUALITY, 1, 7)
    spin.target[:] = 5.0  # far beyond joint 7's velocity limit, and towards its position limit
    clik = Clik(robot, [Task(spin, FrameTwist(tcp, [5]))], [tcp])
    q, qds = _run(clik, q, 2000)
    assert np.all(np.abs(qds) <= robot.v_max + 1e-9)
    assert q[6] < robot.q_max[6]
    assert q[6] > robot.q_max[6] - 0.03  # it went as far as the set constraint lets it


def test_infeasible_hard_constraints_degrade_instead_of_failing(robot):
    tcp = MovedFrame(robot, robot.tcp)
    a = Constraint("up", Kind.VELOCITY_EQUALITY, 1, 7, hard=True)
    b = Constraint("down", Kind.VELOCITY_EQUALITY, 1, 7, hard=True)
    a.target[:], b.target[:] = 0.05, -0.05   # the same output asked to go both ways
    clik = Clik(robot, [Task(a, WorldTwist(tcp, [2])), Task(b, WorldTwist(tcp, [2]))], [tcp])
    clik.update_kinematics(Q0)
    qd = clik.step(Q0)
    assert clik.qp.fell_back
    assert np.all(np.isfinite(qd)) and np.all(np.abs(qd) <= robot.v_max)
    vz = robot.jacobian(robot.tcp)[2] @ qd
    assert abs(vz) < 1e-3  # the compromise between the two


def test_soft_slack_weights_trade_off_conflicting_tasks(robot):
    tcp = MovedFrame(robot, robot.tcp)
    heavy = Constraint("heavy", Kind.VELOCITY_EQUALITY, 1, 7, weight=100.0)
    light = Constraint("light", Kind.VELOCITY_EQUALITY, 1, 7, weight=1.0)
    heavy.target[:], light.target[:] = 0.02, -0.02
    clik = Clik(robot, [Task(heavy, WorldTwist(tcp, [0])), Task(light, WorldTwist(tcp, [0]))], [tcp])
    clik.update_kinematics(Q0)
    qd = clik.step(Q0)
    vx = robot.jacobian(robot.tcp)[0] @ qd
    assert vx == pytest.approx(0.02 * 99 / 101, rel=1e-2)  # weighted least squares of the two slacks


def test_set_constraint_band_pushes_back_into_the_set():
    k = Constraint("box", Kind.SET, 2, 7, gain=2.0)
    k.lower[:], k.upper[:] = [-1.0, -1.0], [1.0, 1.0]
    k.e[:] = [0.5, 1.5]
    k.band()
    assert k.lo[0] == pytest.approx(-3.0) and k.hi[0] == pytest.approx(1.0)   # inside: may move either way
    assert k.hi[1] == pytest.approx(-1.0)                                        # above: must come down


def test_nullspace_set_constraint_holds_a_box(robot):
    """A position box above a tracking task: the controller stops at the box wall (set task active)."""
    goal = _goal(robot, [0.1, 0.0, 0.0], [0, 0, 0])
    tcp, tasks = _pose_tasks(robot, goal)
    robot.update(Q0)
    x0 = robot.pose(robot.tcp)[0, 3]
    box = Constraint("box", Kind.SET, 3, 7, gain=5.0)
    box.lower[:], box.upper[:] = -np.inf, np.inf
    box.lower[0], box.upper[0] = x0 - 1.0, x0 + 0.04
    ref = np.eye(4)
    clik = Clik(robot, [Task(box, FramePosition(tcp, ref)), *tasks], [tcp], solver="nullspace")
    q, _ = _run(clik, Q0, 3000)
    x = robot.pose(robot.tcp)[0, 3]
    assert x0 + 0.03 < x <= x0 + 0.04 + 1e-3


@pytest.mark.parametrize("e,edot,expected", [
    ([0.5, 0.5], [1.0, 1.0], True),      # inside
    ([1.5, 0.0], [-1.0, 0.3], True),     # outside one face, heading in
    ([1.5, 0.0], [1.0, 0.0], False),     # outside one face, heading out
    ([1.5, 1.5], [-1.0, -1.0], True),    # in a corner, heading in along the diagonal
    ([1.5, 1.5], [-1.0, 0.2], False),    # in a corner, outside the 45° cone
])
def test_multidimensional_in_tangent_cone(e, edot, expected):
    lo, hi = np.array([-1.0, -1.0]), np.array([1.0, 1.0])
    assert in_tangent_cone(np.array(e), lo, hi, np.array(edot)) is expected


def test_velocity_bounds_shortcut_equals_the_clip_formula(robot):
    """Clear of every limit band the bounds are the constant ±v_max: exactly what the clip gives, also
    on the way into and out of the band."""
    clik = Clik(robot, [], [], solver="nullspace")
    rng = np.random.default_rng(3)
    saturated = 0
    for i in range(4000):
        span = (robot.q_min - 0.1, robot.q_max + 0.1) if i % 2 else (0.5 * robot.q_min, 0.5 * robot.q_max)
        q = rng.uniform(*span)
        clik.bounds(q)
        saturated += clik._saturated
        kq = clik.limit_gain * q
        lo = np.clip(clik.limit_gain * (robot.q_min + clik.margin) - kq, -clik.v_max, clik.v_max)
        hi = np.clip(clik.limit_gain * (robot.q_max - clik.margin) - kq, -clik.v_max, clik.v_max)
        assert np.array_equal(clik.lo, lo) and np.array_equal(clik.hi, hi)
    assert 0 < saturated < 4000  # both branches ran


def test_box_only_qp_matches_daqp_inside_and_at_the_bounds(robot):
    """The Cholesky shortcut (unconstrained minimum inside the q̇ box) and DAQP give the same z."""
    import daqp

    tcp = MovedFrame(robot, robot.tcp)
    k = Constraint("twist", Kind.VELOCITY_EQUALITY, 6, 7)
    clik = Clik(robot, [Task(k, FrameTwist(tcp))], [tcp])
    qp = clik.qp
    rng = np.random.default_rng(4)
    for scale, binds in ((0.01, False), (10.0, True)):
        clik.update_kinematics(Q0)
        k.target[:] = scale * rng.standard_normal(6)
        qd = clik.step(Q0).copy()
        H, f = qp.dense()
        ref, _, flag, _ = daqp.solve(H, f, qp.A, qp.bu, qp.bl, qp.sense)
        assert flag == 1
        assert np.allclose(qd, ref[:7], atol=1e-9)
        at_bound = np.isclose(qd, clik.lo) | np.isclose(qd, clik.hi)
        assert at_bound.any() == binds


def test_box_only_shortcut_respects_a_joint_limit_band_it_moves_into(robot):
    """A gentle spin (well inside v_max) into joint 7's limit band: there the band's bound, not ±v_max, is what
    the Cholesky shortcut must check its q̇ against; DAQP then stops the joint at the band's bound."""
    import daqp

    q = Q0.copy()
    q[6] = robot.q_max[6] - 0.3
    tcp = MovedFrame(robot, robot.tcp)
    spin = Constraint("spin", Kind.VELOCITY_EQUALITY, 1, 7)
    spin.target[:] = 0.5  # rad/s: a fifth of joint 7's v_max, so only the band can bind
    clik = Clik(robot, [Task(spin, FrameTwist(tcp, [5]))], [tcp])
    assert clik.qp._box_only
    in_band = 0
    for _ in range(1500):
        clik.update_kinematics(q)
        qd = clik.step(q).copy()
        hi = clik.hi[6]
        assert qd[6] <= hi + 1e-9, f"q̇7 = {qd[6]} beyond the bound {hi} at q7 = {q[6]}"
        if hi < 0.45:  # the band decides: the shortcut's minimum (~0.5 rad/s) lies outside it
            in_band += 1
            H, f = clik.qp.dense()
            ref, _, flag, _ = daqp.solve(H, f, clik.qp.A, clik.qp.bu, clik.qp.bl, clik.qp.sense)
            assert flag == 1 and np.allclose(qd, ref[:7], atol=1e-9)
        q += qd * 1e-3
    assert in_band > 100
    assert robot.q_max[6] - 0.03 < q[6] < robot.q_max[6]
