"""The iiwa URDF matches FACTS.md's forward kinematics and limits."""

import xml.etree.ElementTree as ET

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


# FACTS.md's "KUKA LBR iiwa 14 R820" section, written out here: the model must not be its own reference
FACTS_POSITION_LIMITS_DEG = (170, 120, 170, 120, 170, 120, 175)
FACTS_VELOCITY_LIMITS_DEG = (85, 85, 100, 75, 130, 135, 135)
FACTS_TORQUE_LIMITS_NM = (320, 320, 176, 176, 110, 40, 40)
PI = np.pi
FACTS_JOINT_ORIGINS = (  # parent link -> joint: xyz (m), rpy (rad)
    ((0, 0, 0.1575), (0, 0, 0)),
    ((0, 0, 0.2025), (PI / 2, 0, PI)),
    ((0, 0.2045, 0), (PI / 2, 0, PI)),
    ((0, 0, 0.2155), (PI / 2, 0, 0)),
    ((0, 0.1845, 0), (-PI / 2, PI, 0)),
    ((0, 0, 0.2155), (PI / 2, 0, 0)),
    ((0, 0.081, 0), (-PI / 2, PI, 0)),
)
FACTS_FLANGE_FROM_LINK7 = (0, 0, 0.045)


def _urdf_joints() -> dict[str, ET.Element]:
    return {j.get("name"): j for j in ET.parse(URDF_PATH).getroot().iter("joint")}


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split()]


def test_limits_from_facts(robot):
    assert np.allclose(np.degrees(robot.q_max), FACTS_POSITION_LIMITS_DEG)
    assert np.allclose(np.degrees(-robot.q_min), FACTS_POSITION_LIMITS_DEG)
    assert np.allclose(np.degrees(robot.v_max), FACTS_VELOCITY_LIMITS_DEG)


def test_committed_urdf_joints_match_facts():
    """The committed URDF file itself: every arm joint's origin, axis and limits as FACTS.md lists them."""
    joints = _urdf_joints()
    for i, (xyz, rpy) in enumerate(FACTS_JOINT_ORIGINS):
        j = joints[f"iiwa_joint_{i + 1}"]
        origin, limit = j.find("origin"), j.find("limit")
        assert np.allclose(_floats(origin.get("xyz")), xyz, atol=1e-12), f"joint {i + 1} xyz"
        assert np.allclose(_floats(origin.get("rpy")), rpy, atol=1e-12), f"joint {i + 1} rpy"
        assert _floats(j.find("axis").get("xyz")) == [0, 0, 1], f"joint {i + 1} axis"
        assert np.isclose(float(limit.get("upper")), np.radians(FACTS_POSITION_LIMITS_DEG[i]))
        assert np.isclose(float(limit.get("lower")), -np.radians(FACTS_POSITION_LIMITS_DEG[i]))
        assert np.isclose(float(limit.get("velocity")), np.radians(FACTS_VELOCITY_LIMITS_DEG[i]))
        assert float(limit.get("effort")) == FACTS_TORQUE_LIMITS_NM[i], f"joint {i + 1} torque limit"
    flange = [j for j in joints.values() if j.find("child").get("link") == U.FLANGE_FRAME]
    assert len(flange) == 1 and flange[0].find("parent").get("link") == "iiwa_link_7"
    assert np.allclose(_floats(flange[0].find("origin").get("xyz")), FACTS_FLANGE_FROM_LINK7, atol=1e-12)
    assert np.allclose(_floats(flange[0].find("origin").get("rpy")), 0.0)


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
