"""Display geometry for the iiwa and its gripper, generated from the one robot model.

The URDF carries no visual meshes, so each link is drawn as a capsule from its joint to the next joint
(the joint offsets come from the Pinocchio model itself), with a short drum across each joint axis; the
F/T sensor, the gripper body and the two fingers sit on the tool frames of the same model.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from skills.robot import urdf as U
from skills.robot.model import RobotModel

ORANGE = (255, 115, 0)
GREY = (205, 205, 205)
DARK = (60, 60, 60)
LINK_RADIUS = 0.062
WRIST_RADIUS = 0.045
FINGER_SIZE = (0.012, 0.03, U.FINGER_LENGTH)   # thickness (across the opening), width, length
GRIPPER_BODY = (0.14, 0.05, 0.04)
FINGER_ROOT = 0.04                               # finger root below the gripper body's mounting face


@dataclass(frozen=True)
class Shape:
    """One rigid piece of the robot's drawing: a mesh in the axes of the frame it rides on."""

    name: str
    mesh: trimesh.Trimesh
    color: tuple[int, int, int]


def _segment_capsule(start: np.ndarray, end: np.ndarray, radius: float) -> trimesh.Trimesh:
    """A capsule whose axis runs from `start` to `end` (both in the same frame)."""
    axis = np.asarray(end, float) - np.asarray(start, float)
    length = float(np.linalg.norm(axis))
    capsule = trimesh.creation.capsule(height=max(length, 1e-3), radius=radius, count=[16, 16])
    capsule.apply_translation([0.0, 0.0, length / 2])  # trimesh centres it on its origin
    if length > 1e-9:
        capsule.apply_transform(trimesh.geometry.align_vectors([0.0, 0.0, 1.0], axis / length))
    capsule.apply_translation(start)
    return capsule


def _drum(radius: float, height: float) -> trimesh.Trimesh:
    """A joint housing: a short cylinder about the local z (every joint axis)."""
    return trimesh.creation.cylinder(radius=radius, height=height, sections=24)


def _box(size: tuple[float, float, float], centre: tuple[float, float, float]) -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=size)
    box.apply_translation(centre)
    return box


class RobotGeometry:
    """Shapes for every link and tool piece, and their base-frame poses at a joint vector and opening."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        model = robot.model
        self._joint_ids = list(range(1, model.njoints))
        self.shapes: list[Shape] = [Shape("link_0", _segment_capsule(np.zeros(3), model.jointPlacements[1].translation,
                                                                     0.09), DARK)]
        for j in self._joint_ids:
            nxt = (model.jointPlacements[j + 1].translation if j + 1 < model.njoints
                   else robot.model.frames[robot.flange].placement.translation)
            radius = LINK_RADIUS if j < 6 else WRIST_RADIUS
            mesh = trimesh.util.concatenate([_segment_capsule(np.zeros(3), nxt, radius), _drum(radius * 1.08, radius * 1.6)])
            self.shapes.append(Shape(f"link_{j}", mesh, ORANGE if j % 2 == 0 else GREY))
        self.shapes += [
            Shape("ft_sensor", trimesh.creation.cylinder(radius=0.04, height=2 * U.FT_SENSOR_OFFSET, sections=24), DARK),
            Shape("gripper_body", _box(GRIPPER_BODY, (0.0, 0.0, GRIPPER_BODY[2] / 2)), DARK),
            Shape("finger_left", _box(FINGER_SIZE, (FINGER_SIZE[0] / 2, 0.0, FINGER_ROOT + FINGER_SIZE[2] / 2)), GREY),
            Shape("finger_right", _box(FINGER_SIZE, (-FINGER_SIZE[0] / 2, 0.0, FINGER_ROOT + FINGER_SIZE[2] / 2)), GREY),
        ]
        self._gripper_base = robot.frame_id("gripper_base")

    def poses(self, q: np.ndarray | list[float], gripper_width: float) -> dict[str, np.ndarray]:
        """Base-frame 4x4 pose of every shape; each finger stands `gripper_width / 2` off the centre."""
        r = self.robot
        r.update(np.asarray(q, dtype=float))
        out = {"link_0": np.eye(4)}
        for j in self._joint_ids:
            out[f"link_{j}"] = r.data.oMi[j].homogeneous.copy()
        out["ft_sensor"] = r.pose(r.ft_sensor)
        base = r.pose(self._gripper_base)
        half = float(np.clip(gripper_width, 0.0, 2 * U.FINGER_STROKE)) / 2
        for name, sign in (("finger_left", 1.0), ("finger_right", -1.0)):
            shift = np.eye(4)
            shift[0, 3] = sign * half
            out[name] = base @ shift
        out["gripper_body"] = base
        return out
