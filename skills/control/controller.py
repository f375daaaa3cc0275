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
        self.limit_gain, self.margin = limit_gain, limit_margin
        self.v_max = robot.v_max * velocity_scale
        self.constraints = [t.constraint for t in tasks]
        self.qp = QPController(robot.nq, 0, self.constraints, c=c, backend=qp_backend) if solver == "qp" else None
        # the q̇ bounds are written straight into the QP's bound arrays
        self.lo = self.qp.bounds_lo if self.qp is not None else np.zeros(robot.nq)
        self.hi = self.qp.bounds_hi if self.qp is not None else np.zeros(robot.nq)
        self._kq = np.zeros(robot.nq)
        self._vlo = -self.v_max
        self._lo0 = limit_gain * (robot.q_min + limit_margin)
        self._hi0 = limit_gain * (robot.q_max - limit_margin)

    def bounds(self, q: np.ndarray) -> None:
        """lo, hi = clip(K_l(q_lim ∓ margin − q), ±v_max): lo ≤ hi always; outside a limit it steers back."""
        kq = self._kq
        np.multiply(q, self.limit_gain, out=kq)
        lo, hi = self.lo, self.hi
        np.subtract(self._lo0, kq, out=lo)  # ufuncs: np.clip's Python wrapper costs more than two calls
        np.maximum(lo, self._vlo, out=lo)
        np.minimum(lo, self.v_max, out=lo)
        np.subtract(self._hi0, kq, out=hi)
        np.maximum(hi, self._vlo, out=hi)
        np.minimum(hi, self.v_max, out=hi)

    def step(self, q: np.ndarray) -> np.ndarray:
        """q̇ for the current q; outputs must already see robot.update(q) and the frames updated."""
        for t in self.tasks:
            t.output.evaluate(t.constraint)
        self.bounds(q)
        if self.qp is not None:
            return self.qp.solve()[: self.robot.nq]
        return solve_nullspace(self.constraints, self.robot.nq, self.lo, self.hi)

    def update_kinematics(self, q: np.ndarray) -> None:
        self.robot.update(q)
        for f in self.frames:
            f.update()
