"""Output functions e(q) of robot-attached frames and their Jacobians ∂e/∂q, from Pinocchio.

A "moved frame" is a robot frame (fid) composed with a constant offset (e.g. the held part's task
frame relative to the TCP). All quantities are in the robot base frame. Each `evaluate` writes into
its constraint's preallocated e and J after `RobotModel.update(q)`.
"""
from __future__ import annotations

import hashlib

import numpy as np
import pinocchio as pin

from skills.control.constraints import Constraint
from skills.robot.model import LWA, RobotModel


def skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


class MovedFrame:
    """A robot frame plus a fixed offset; `update` caches its pose and Jacobian (6×nq, base axes).

    An offset frame is attached to the Pinocchio model, so both come from Pinocchio directly."""

    def __init__(self, robot: RobotModel, fid: int, offset: np.ndarray | None = None) -> None:
        self.robot = robot
        self.offset = np.eye(4) if offset is None else np.asarray(offset, float).copy()
        if np.allclose(self.offset, np.eye(4)):
            self.fid = fid
        else:
            key = hashlib.sha1(np.round(self.offset, 12).tobytes()).hexdigest()[:12]
            self.fid = robot.attach_frame(f"moved_{fid}_{key}", fid, self.offset)
        self.T = np.eye(4)
        self._J: np.ndarray | None = np.zeros((6, robot.nq))
        self.world_jacobian = False  # computed at each update once something has read .J
        self.p = [0.0, 0.0, 0.0]  # the origin as floats, for the monitors' plain-float arithmetic

    def update(self) -> None:
        # fresh arrays from Pinocchio each call: rebinding is cheaper than copying (readers use .T/.J)
        r = self.robot
        T = self.T = pin.updateFramePlacement(r.model, r.data, self.fid).homogeneous  # = r.pose, inlined
        self._J = pin.getFrameJacobian(r.model, r.data, self.fid, LWA) if self.world_jacobian else None
        self.p = T[:3, 3].tolist()

    @property
    def J(self) -> np.ndarray:
        """6×nq Jacobian [v; ω] in base axes at the last update (a task twist alone never needs it)."""
        if self._J is None:
            self.world_jacobian = True
            r = self.robot
            self._J = pin.getFrameJacobian(r.model, r.data, self.fid, LWA)
        return self._J


class FramePosition:
    """e = p − p_goal (base axes)."""

    def __init__(self, frame: MovedFrame, goal: np.ndarray) -> None:
        self.frame, self.goal = frame, goal  # goal: 4x4 in base, may be mutated by the runner

    def evaluate(self, k: Constraint) -> None:
        k.e[:] = self.frame.T[:3, 3] - self.goal[:3, 3]
        k.J[:, : self.frame.robot.nq] = self.frame.J[:3]


class FrameOrientation:
    """e = rotvec(R R_goalᵀ) (base axes); ė ≈ ω near the goal."""

    def __init__(self, frame: MovedFrame, goal: np.ndarray) -> None:
        self.frame, self.goal = frame, goal

    def evaluate(self, k: Constraint) -> None:
        k.e[:] = pin.log3(self.frame.T[:3, :3] @ self.goal[:3, :3].T)
        k.J[:, : self.frame.J.shape[1]] = self.frame.J[3:]


class FrameAxis:
    """e = a − a_goal for the frames' z axes: rotation about the axis stays free (symmetric parts)."""

    def __init__(self, frame: MovedFrame, goal: np.ndarray, flip: bool = False) -> None:
        self.frame, self.goal, self.sign = frame, goal, -1.0 if flip else 1.0

    def evaluate(self, k: Constraint) -> None:
        a = self.frame.T[:3, 2]
        k.e[:] = a - self.sign * self.goal[:3, 2]
        # ȧ = ω × a = −[a]× ω
        k.J[:, : self.frame.J.shape[1]] = -skew(a) @ self.frame.J[3:]


class FrameTwist:
    """Velocity-level output: the twist [v; ω] of the moved frame in its own axes (the task frame).

    Used by velocity (set) constraints, e.g. the admittance law v = K_f (f_meas − f_des), eq. (50).
    """

    def __init__(self, frame: MovedFrame, axes: slice | list[int] = slice(0, 6)) -> None:
        self.frame, self.axes = frame, axes
        self.all_axes = axes == slice(0, 6) if isinstance(axes, slice) else list(axes) == list(range(6))
        self.J = np.zeros((6, frame.robot.nq))  # the full LOCAL Jacobian of the last evaluate

    def evaluate(self, k: Constraint) -> None:
        frame = self.frame
        # Rᵀ·J in base axes is Pinocchio's LOCAL Jacobian: one call instead of two products
        J = self.J = frame.robot.jacobian_local(frame.fid)  # kept: contiguous, for the twist log
        if self.all_axes:
            k.J[:, : J.shape[1]] = J
        else:
            k.J[:, : J.shape[1]] = J[self.axes]


class WorldTwist:
    """Velocity-level output: [v; ω] of the moved frame in base axes (Cartesian speed limits)."""

    def __init__(self, frame: MovedFrame, axes: slice | list[int] = slice(0, 3)) -> None:
        self.frame, self.axes = frame, axes

    def evaluate(self, k: Constraint) -> None:
        k.J[:, : self.frame.J.shape[1]] = self.frame.J[self.axes]
