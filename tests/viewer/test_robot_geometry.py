"""The robot's display geometry sits on the robot model's own kinematics."""
from __future__ import annotations

import numpy as np

from skills.robot import load_robot
from skills.robot import urdf as U
from skills.viewer.robot_geometry import RobotGeometry

Q = np.array([0.3, -0.5, 0.7, 1.2, -0.4, 0.9, -1.1])


def test_each_link_capsule_reaches_the_next_joint():
    robot = load_robot()
    geo = RobotGeometry(robot)
    poses = geo.poses(Q, 0.05)
    shapes = {s.name: s for s in geo.shapes}
    robot.update(Q)
    for j in range(1, 7):
        T = poses[f"link_{j}"]
        verts = shapes[f"link_{j}"].mesh.vertices @ T[:3, :3].T + T[:3, 3]
        next_joint = robot.data.oMi[j + 1].translation
        # the capsule's far cap is centred on the next joint's origin, a radius away from its nearest vertex
        nearest = np.min(np.linalg.norm(verts - next_joint, axis=1))
        assert nearest < 0.07, (j, nearest)
    # link 7 ends at the flange, which the model puts at FACTS.md's FK for this q
    flange = robot.pose(robot.flange)
    assert np.allclose(flange[:3, 3], [-0.467257, -0.453727, 0.815524], atol=1e-5)


def test_the_fingers_stand_the_gripper_opening_apart_around_the_tcp():
    robot = load_robot()
    geo = RobotGeometry(robot)
    for width in (0.0, 0.03, 2 * U.FINGER_STROKE):
        poses = geo.poses(Q, width)
        left, right = poses["finger_left"][:3, 3], poses["finger_right"][:3, 3]
        assert np.isclose(np.linalg.norm(left - right), width, atol=1e-9)
        tcp = robot.pose(robot.tcp)[:3, 3]
        # the fingers' pads straddle the TCP: it lies on the line between them, shifted along the tool z
        offset = tcp - (left + right) / 2
        assert np.isclose(abs(offset @ robot.pose(robot.tcp)[:3, 2]), np.linalg.norm(offset), atol=1e-9)
