"""The CLIK controller: output functions fill constraints, a solver turns them into q̇."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

import numpy as np

from skills.control.constraints import Constraint
from skills.control.nullspace import solve_nullspace
from skills.control.qp import QPController
from skills.robot.model import RobotModel


class Output(Protocol):
    def evaluate(self, k: Constraint) -> None: ...


@dataclass
class Task:
    constraint: Constraint
    output: Output


class Clik:
    """Joint position limits are a hard set constraint K_l(q_min − q) ≤ q̇ ≤ K_l(q_max − q), intersected
    with the velocity limits as bounds on q̇ (shrunk by `margin` so the simulator never clips)."""

    def __init__(self, robot: RobotModel, tasks: list[Task], frames: list, solver: Literal["qp", "nullspace"] = "qp",
                 limit_gain: float = 10.0, limit_margin: float = 0.02, velocity_scale: float = 0.95,
                 c: float = 1e-3, qp_backend: str = "daqp") -> None:
        self.robot, self.tasks, self.frames, self.solver = robot, tasks, frames, solver
        self._frame_updates = [f.update for f in frames]
        self.limit_gain, self.margin = limit_gain, limit_margin
        self.v_max = robot.v_max * velocity_scale
        self.constraints = [t.constraint for t in tasks]
        self._evaluate = [(t.output.evaluate, t.constraint) for t in tasks]
        self.qp = QPController(robot.nq, 0, self.constraints, c=c, backend=qp_backend) if solver == "qp" else None
        # the q̇ bounds [lo; hi] are written straight into the QP's bound arrays, as one (2, nq) view
        self._b = self.qp.bounds_q if self.qp is not None else np.zeros((2, robot.nq))
        self.lo, self.hi = self._b[0], self._b[1]
        self._kq = np.zeros(robot.nq)
        # full-shape bounds: same-shape ufuncs cost half of broadcasting ones at this size
        self._vlo2 = np.stack([-self.v_max, -self.v_max])
        self._vhi2 = np.stack([self.v_max, self.v_max])
        self._b0 = np.stack([limit_gain * (robot.q_min + limit_margin), limit_gain * (robot.q_max - limit_margin)])
        # where no joint is within v_max/K_l of its limit band the bounds are the constant ±v_max
        # (clip saturates); a 1e-9 rad guard keeps the shortcut on the saturated side of every rounding
        inner_lo = ((self._b0[0] + self.v_max) / limit_gain + 1e-9).tolist()
        inner_hi = ((self._b0[1] - self.v_max) / limit_gain - 1e-9).tolist()
        self._inner = list(zip(inner_lo, inner_hi))
        self._v_lists = ((-self.v_max).tolist(), self.v_max.tolist())
        self._saturated = False
        self._nq = robot.nq

    def bounds(self, q: np.ndarray) -> None:
        """lo, hi = clip(K_l(q_lim ∓ margin − q), ±v_max): lo ≤ hi always; outside a limit it steers back."""
        for x, (a, c) in zip(q.tolist(), self._inner):
            if x < a or x > c:
                break
        else:
            if not self._saturated:
                self._b[0] = self._vlo2[0]
                self._b[1] = self._vhi2[0]
                self._saturated = True
                if self.qp is not None:
                    self.qp.box_lists = self._v_lists
            return
        if self._saturated:
            self._saturated = False
            if self.qp is not None:
                self.qp.box_lists = None
        kq, b = self._kq, self._b
        np.multiply(q, self.limit_gain, out=kq)
        np.subtract(self._b0, kq, out=b)  # ufuncs on both rows at once: np.clip's wrapper costs more
        np.maximum(b, self._vlo2, out=b)
        np.minimum(b, self._vhi2, out=b)

    def step(self, q: np.ndarray) -> np.ndarray:
        """q̇ for the current q; outputs must already see robot.update(q) and the frames updated."""
        for evaluate, k in self._evaluate:
            evaluate(k)
        self.bounds(q)
        if self.qp is not None:
            return self.qp.solve()[: self._nq]
        return solve_nullspace(self.constraints, self._nq, self.lo, self.hi)

    def set_frames(self, frames: list) -> None:
        """The frames `update_kinematics` refreshes (every frame a task or a monitor reads)."""
        self.frames = frames
        self._frame_updates = [f.update for f in frames]

    def update_kinematics(self, q: np.ndarray) -> None:
        self.robot.update(q)
        for update in self._frame_updates:
            update()
