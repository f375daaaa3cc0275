"""The iiwa URDF matches FACTS.md's forward kinematics and limits."""

import numpy as np
import pytest

from skills.robot import URDF_PATH, load_robot
from skills.robot import urdf as U

FK_CASES = [
    ((0, 0, 0, 0, 0, 0, 0), (0, 0, 1.306), np.eye(3)),
    ((0, 0.785398, 0, -1.5708, 0, 0, 0), (0.668922, 0, 0.285045),
     [[-0.707109, 0, 0.707104], [0, 1, 0], [-0.707104, 0, -0.707109]]),
    ((0.3, -0.5, 0.7, 1.2, -0.4, 0.9, -1.1), (-0.467257, -0.453727, 0.815524),
     [[0.944299, 0.073406, -0.320797], [-0.251004, 0.791083, -0.557840], [0.212828, 0.607289, 0.765444]]),
]


@pytest.fixture(scope="module")
def robot():
    return load_robot()


@pytest.mark.parametrize("q,p,R", FK_CASES)
def test_flange_fk_matches_facts(robot, q, p, R):
    T = robot.fk(np.array(q, float), robot.flange)
    # FACTS gives 6 decimals, so 1e-6 is the tolerance of the reference itself
    assert np.allclose(T[:3, 3], p, atol=1e-6)
    # elementwise: for a small rotation error each entry differs by about the angle in rad
    assert np.abs(T[:3, :3] - np.asarray(R)).max() < 1e-6


def test_limits_from_facts(robot):
    assert np.allclose(np.degrees(robot.q_max), U.POSITION_LIMITS_DEG)
    assert np.allclose(np.degrees(-robot.q_min), U.POSITION_LIMITS_DEG)
    assert np.allclose(np.degrees(robot.v_max), U.VELOCITY_LIMITS_DEG)


def test_tool_frames_on_flange_axis(robot):
    q = np.zeros(7)
    flange = robot.fk(q, robot.flange)
    assert np.allclose(robot.fk(q, robot.tcp)[:3, 3] - flange[:3, 3], [0, 0, U.TCP_OFFSET])
    assert np.allclose(robot.fk(q, robot.ft_sensor)[:3, 3] - flange[:3, 3], [0, 0, U.FT_SENSOR_OFFSET])


def test_committed_urdf_is_generated():
    assert URDF_PATH.read_text() == U.urdf_text(), "run skills/robot/urdf.py's urdf_text() into the URDF file"


def test_jacobian_matches_finite_difference(robot):
    q = np.array([0.3, -0.5, 0.7, 1.2, -0.4, 0.9, -1.1])
    robot.update(q)
    J = robot.jacobian(robot.tcp).copy()
    h = 1e-7
    p0 = robot.fk(q)[:3, 3]
    for i in range(7):
        dq = np.zeros(7)
        dq[i] = h
        assert np.allclose((robot.fk(q + dq)[:3, 3] - p0) / h, J[:3, i], atol=1e-5)
