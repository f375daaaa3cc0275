"""A quasi-static part-level admittance driver for the contact tests: no robot, just the held part.

Each step reads the contact wrench, expresses it in a task frame fixed on the held part, and
commands the task frame's twist per axis, v_i = K_i (w_i − w_des,i) + v_ff,i (K_i = 0 holds the
axis, v_ff a feed velocity). The twist is integrated exactly over dt and handed to the contact
model with the next pose. This is the damping (admittance) force controller of paper 7 eq.
(49)–(51), on the part instead of the robot; the control engineer re-runs the same cases through
the full robot controller.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from skills.contact import ContactModel, ContactResult, FTSensor


def exp_so3(w: np.ndarray) -> np.ndarray:
    th = float(np.linalg.norm(w))
    K = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
    if th < 1e-12:
        return np.eye(3) + K
    return np.eye(3) + math.sin(th) / th * K + (1 - math.cos(th)) / th**2 * K @ K


def log_so3(R: np.ndarray) -> np.ndarray:
    """The rotation vector of R (small angles are all these tests use)."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1) / 2))
    th = math.acos(c)
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return v / 2 if th < 1e-9 else v * th / (2 * math.sin(th))


def wrench_in_frame(wrench_world: np.ndarray, origin_world: np.ndarray, T_frame: np.ndarray) -> np.ndarray:
    """A wrench about `origin_world` in world axes, re-expressed about and in the axes of T_frame."""
    R, p = T_frame[:3, :3], T_frame[:3, 3]
    f, tau = wrench_world[:3], wrench_world[3:] - np.cross(p - origin_world, wrench_world[:3])
    return np.concatenate([R.T @ f, R.T @ tau])


@dataclass
class Trace:
    t: list[float] = field(default_factory=list)
    wrench_task: list[np.ndarray] = field(default_factory=list)   # true contact wrench, task frame
    measured: list[np.ndarray] = field(default_factory=list)      # sensor reading, task frame
    twist_task: list[np.ndarray] = field(default_factory=list)
    T_held: list[np.ndarray] = field(default_factory=list)
    results: list[ContactResult] = field(default_factory=list)

    def array(self, name: str) -> np.ndarray:
        return np.array(getattr(self, name))


class AdmittanceDriver:
    """Drives the held part of `model` from pose T0 with per-axis admittance in a task frame."""

    def __init__(self, model: ContactModel, T0: np.ndarray, T_held_task: np.ndarray, gains, setpoint,
                 feed=(0.0,) * 6, sensor: FTSensor | None = None, dt: float = 1e-3, keep_results: bool = False,
                 dither=None, holder_stiffness: float = 0.0) -> None:
        self.model, self.dt = model, dt
        self.T = np.array(T0, dtype=float)
        self.T_ht = np.array(T_held_task, dtype=float)
        self.K = np.asarray(gains, dtype=float)
        self.w_des = np.asarray(setpoint, dtype=float)
        self.feed = np.asarray(feed, dtype=float)
        self.sensor = sensor
        self.keep_results = keep_results
        self.dither = dither  # callable t -> (6,) added to the setpoint (e.g. quadrature torques)
        self.holder_stiffness = holder_stiffness  # N m/rad, a torsional spring to the initial orientation
        self.R_ref = self.task_pose()[:3, :3].copy()
        self.twist_task = np.zeros(6)
        self.time = 0.0
        self.trace = Trace()

    def task_pose(self) -> np.ndarray:
        return self.T @ self.T_ht

    def _world_twist(self, twist_task: np.ndarray) -> np.ndarray:
        """Twist of the held origin (v, ω) in world axes from the task-frame twist."""
        Tt = self.task_pose()
        R = Tt[:3, :3]
        v_t, w = R @ twist_task[:3], R @ twist_task[3:]
        return np.concatenate([v_t + np.cross(w, self.T[:3, 3] - Tt[:3, 3]), w])

    def step(self) -> np.ndarray:
        res = self.model.step(self.T, self._world_twist(self.twist_task), self.dt)
        Tt = self.task_pose()
        w_task = wrench_in_frame(res.wrench, self.T[:3, 3], Tt)
        meas = self.sensor.measure(w_task) if self.sensor is not None else w_task
        w_des = self.w_des + (self.dither(self.time) if self.dither is not None else 0.0)
        drive = meas - w_des
        if self.holder_stiffness:
            drive[3:] -= self.holder_stiffness * log_so3(self.R_ref.T @ Tt[:3, :3])
        self.twist_task = self.K * drive + self.feed
        tr = self.trace
        tr.t.append(self.time)
        tr.wrench_task.append(w_task)
        tr.measured.append(meas)
        tr.twist_task.append(self.twist_task.copy())
        tr.T_held.append(self.T.copy())
        if self.keep_results:
            tr.results.append(res)
        # Integrate the task frame's twist exactly for one step, then move the held part with it.
        R = Tt[:3, :3]
        Tn = np.eye(4)
        Tn[:3, :3] = exp_so3(R @ self.twist_task[3:] * self.dt) @ R
        Tn[:3, 3] = Tt[:3, 3] + R @ self.twist_task[:3] * self.dt
        self.T = Tn @ np.linalg.inv(self.T_ht)
        self.time += self.dt
        return w_task

    def run(self, seconds: float, stop=None) -> Trace:
        for _ in range(int(round(seconds / self.dt))):
            self.step()
            if stop is not None and stop(self):
                break
        return self.trace


def quadrature_dither(amplitude: float, frequency: float):
    """Sinusoidal torque setpoints about the task x and y axes, 90° apart (paper 4)."""
    def f(t: float) -> np.ndarray:
        a = 2 * math.pi * frequency * t
        return np.array([0.0, 0.0, 0.0, amplitude * math.sin(a), amplitude * math.cos(a), 0.0])
    return f
