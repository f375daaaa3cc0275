"""Output functions e(q) of robot-attached frames and their Jacobians ∂e/∂q, from Pinocchio.

A "moved frame" is a robot frame (fid) composed with a constant offset (e.g. the held part's task
frame relative to the TCP). All quantities are in the robot base frame. Each `evaluate` writes into
its constraint's preallocated e and J after `RobotModel.update(q)`.
"""
from __future__ import annotations

import numpy as np
import pinocchio as pin

from skills.control.constraints import Constraint
from skills.robot.model import RobotModel


def skew(r: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def rotvec(R: np.ndarray) -> np.ndarray:
    """Axis-angle vector of a rotation matrix (robust near 0 and π)."""
    c = max(-1.0, min(1.0, (R[0, 0] + R[1, 1] + R[2, 2] - 1.0) * 0.5))
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    angle = np.arccos(c)
    if angle < 1e-9:
        return 0.5 * w
    if np.pi - angle < 1e-6:
        axis = np.sqrt(np.maximum((np.diag(R) + 1.0) * 0.5, 0.0))
        i = int(np.argmax(axis))
        axis = R[:, i] + np.eye(3)[i]
        return angle * axis / np.linalg.norm(axis)
    return angle / (2.0 * np.sin(angle)) * w


class MovedFrame:
    """A robot frame plus a fixed offset; `update` caches its pose and point Jacobian (6×nq)."""

    def __init__(self, robot: RobotModel, fid: int, offset: np.ndarray | None = None) -> None:
        self.robot, self.fid = robot, fid
        self.offset = np.eye(4) if offset is None else np.asarray(offset, float).copy()
        self.identity = bool(np.allclose(self.offset, np.eye(4)))
        self.T = np.eye(4)
        self.J = np.zeros((6, robot.nq))
        self._S = np.zeros((3, 3))

    def set_offset(self, offset: np.ndarray) -> None:
        self.offset[:] = offset
        self.identity = bool(np.allclose(self.offset, np.eye(4)))

    def update(self) -> None:
        Tf = self.robot.pose(self.fid)
        Jf = self.robot.jacobian(self.fid)
        if self.identity:
            self.T[:] = Tf
            self.J[:] = Jf
            return
        np.matmul(Tf, self.offset, out=self.T)
        r = self.T[:3, 3] - Tf[:3, 3]
        S = self._S  # −[r]×, so that v_point = v_frame + ω × r = J_v − [r]× J_ω
        S[0, 1], S[0, 2], S[1, 2] = r[2], -r[1], r[0]
        S[1, 0], S[2, 0], S[2, 1] = -r[2], r[1], -r[0]
        self.J[3:] = Jf[3:]
        np.matmul(S, Jf[3:], out=self.J[:3])
        self.J[:3] += Jf[:3]


class FramePosition:
    """e = p − p_goal (base axes)."""

    def __init__(self, frame: MovedFrame, goal: np.ndarray) -> None:
        self.frame, self.goal = frame, goal  # goal: 4x4 in base, may be mutated by the runner

    def evaluate(self, k: Constraint) -> None:
        k.e[:] = self.frame.T[:3, 3] - self.goal[:3, 3]
        k.J[:, : self.frame.J.shape[1]] = self.frame.J[:3]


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

    def evaluate(self, k: Constraint) -> None:
        R = self.frame.T[:3, :3]
        n = self.frame.J.shape[1]
        full = np.empty((6, n))
        np.matmul(R.T, self.frame.J[:3], out=full[:3])
        np.matmul(R.T, self.frame.J[3:], out=full[3:])
        k.J[:, :n] = full[self.axes]


class WorldTwist:
    """Velocity-level output: [v; ω] of the moved frame in base axes (Cartesian speed limits)."""

    def __init__(self, frame: MovedFrame, axes: slice | list[int] = slice(0, 3)) -> None:
        self.frame, self.axes = frame, axes

    def evaluate(self, k: Constraint) -> None:
        k.J[:, : self.frame.J.shape[1]] = self.frame.J[self.axes]
