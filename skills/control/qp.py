"""The QP controller of paper 7, eqs. (25)-(30), assembled densely and solved with DAQP.

    min_z  c·q̇ᵀW q̇ + c·ẋᵀW_x ẋ + (1+c)·εᵀW_ε ε
    s.t.   lo_i ≤ J_i z + ε_i ≤ hi_i    (soft: slack ε_i; hard: ε_i = 0)
           b_l ≤ q̇ ≤ b_u                (velocity limits ∩ joint-limit set constraint)

Structure exploited: a soft *equality* row's slack is exactly ε = b − J z, so it is eliminated into the
Hessian (no extra variable); soft *set* rows keep one slack each; hard rows are solver rows. The
constraints' J, lo and hi are re-bound as views into the solver's arrays, so the output functions
write the QP data in place. If the hard rows are infeasible the step is re-solved with them softened
(weight `hard_fallback_weight`): the controller always returns a command.
"""
from __future__ import annotations

import daqp
import numpy as np
from scipy.linalg.lapack import dposv

from skills.control.constraints import Constraint

DAQP_OPTIMAL = (1, 2)  # optimal; optimal with soft constraints
EQUALITY_SENSE = 5


class QPController:
    def __init__(self, nq: int, nx: int, constraints: list[Constraint], c: float = 1e-3,
                 w_qdot: np.ndarray | float = 1.0, w_xdot: np.ndarray | float = 1.0,
                 hard_fallback_weight: float = 1e4, backend: str = "daqp") -> None:
        """backend: "daqp" (default), or "casadi:<conic plugin>" (the benchmark's baseline)."""
        self.nq, self.nx, self.nz = nq, nx, nq + nx
        self.constraints = constraints
        self._bands = [k.band for k in constraints]
        self.c = c
        self.hard_fallback_weight = hard_fallback_weight
        soft_eq = [k for k in constraints if not k.hard and k.is_equality]
        soft_set = [k for k in constraints if not k.hard and not k.is_equality]
        hard = [k for k in constraints if k.hard]
        self.hard = hard
        nz = self.nz
        m_e = sum(k.dim for k in soft_eq)
        self.n_slack = sum(k.dim for k in soft_set)
        self.n_hard = sum(k.dim for k in hard)
        n = nz + self.n_slack
        m = self.n_slack + self.n_hard
        self.n, self.m = n, m
        # soft-equality block, condensed into the Hessian
        # [J_E | b_E] in one buffer, so that one product gives both the Hessian's and the gradient's part:
        # X = −[J_E | b_E]ᵀ W_E [J_E | b_E] holds −J_EᵀW_E J_E (top left) and −b_EᵀW_E J_E (last row)
        self._JEb_aug = np.zeros((m_e + nz, nz + 1))  # below J_E|b_E: √H0 rows (used when box-only)
        self.JEb = self._JEb_aug[:m_e]
        self.JE, self.bE = self.JEb[:, :nz], self.JEb[:, nz]
        self.wE = np.zeros(m_e)
        self.JEw = np.zeros((m_e, nz + 1))
        self.X = np.zeros((nz + 1, nz + 1))
        # solver arrays
        self.H0 = np.zeros((n, n))
        w = np.concatenate([np.broadcast_to(np.asarray(w_qdot, float), (nq,)),
                            np.broadcast_to(np.asarray(w_xdot, float), (nx,))])
        self.H0[:nz, :nz] = np.diag(2.0 * c * w)
        self.H = np.zeros((n, n))
        self.f = np.zeros(n)
        self.A = np.zeros((m, n))
        # first n entries are simple bounds on z and the slacks; one buffer so both q̇ bounds are one view
        self.bounds = np.zeros((2, n + m))
        self.bl, self.bu = self.bounds[0], self.bounds[1]
        self.bu[nz:n] = np.inf
        self.bl[nz:n] = -np.inf
        self.sense = np.zeros(n + m, dtype=np.int32)
        row = 0
        for k in soft_eq:
            b = self.bE[row: row + k.dim]
            self._bind(k, self.JE[row: row + k.dim], b, b)  # one view: band() writes ė_d once
            self.wE[row: row + k.dim] = 2.0 * (1.0 + c) * k.w
            row += k.dim
        row = 0
        for k in soft_set + hard:
            r = slice(row, row + k.dim)
            b = slice(n + row, n + row + k.dim)
            self._bind(k, self.A[r, :nz], self.bl[b], self.bu[b])
            if not k.hard:  # its slack column
                idx = np.arange(nz + row, nz + row + k.dim)
                self.A[r, nz + row: nz + row + k.dim] = np.eye(k.dim)
                self.H0[idx, idx] = 2.0 * (1.0 + c) * k.w
            elif k.is_equality:
                self.sense[b] = EQUALITY_SENSE
            row += k.dim
        self.bounds_lo = self.bl[:nz]  # views: the caller writes the q̇ bounds here
        self.bounds_hi = self.bu[:nz]
        self.bounds_q = self.bounds[:, :nz]  # [lo; hi] of q̇ as one (2, nz) view
        self._neg_wE = np.repeat(-self.wE[:, None], nz + 1, axis=1)  # full shape: no broadcasting per step
        self._X_H, self._X_f = self.X[:nz, :nz], self.X[nz, :nz]
        self._H_z = self.H[:nz, :nz]
        self._one_block = self.n == nz
        # only simple bounds on q̇ (no rows): when the unconstrained minimum is inside them it is the
        # QP's unique solution, and one Cholesky solve is cheaper than DAQP's active-set machinery
        self._box_only = m == 0 and self._one_block
        self.box_lists: tuple[list[float], list[float]] | None = None  # the q̇ bounds as floats, when constant
        if self._box_only:
            # H0 = diag(h) enters the same product as rows √h·e_i with weight 1, so that
            # X = [J_E b_E; √H0 0]ᵀ diag(W_E, 1) [J_E b_E; √H0 0] holds H itself (top left) and −f (last
            # row): the Cholesky solve takes them as they are; H and f are assembled only for DAQP
            self._JEb_aug[m_e:, :nz] = np.diag(np.sqrt(np.diag(self.H0)))
            self._w_aug = np.repeat(np.concatenate([self.wE, np.ones(nz)])[:, None], nz + 1, axis=1)
            self._JEw_aug = np.zeros_like(self._JEb_aug)
        elif self._one_block:
            self.f = self._X_f  # no slacks: the gradient is X's last row itself (a contiguous view)
        self.z = np.zeros(n)
        self.fell_back = False  # the last solve needed the softened fallback
        self.backend = backend
        self._conic = None
        if backend.startswith("casadi:"):
            import casadi

            plugin = backend.split(":", 1)[1]
            opts = {"printLevel": "none"} if plugin == "qpoases" else {}
            self._conic = casadi.conic("clik", plugin, {"h": casadi.Sparsity.dense(n, n),
                                                        "a": casadi.Sparsity.dense(m, n)}, opts)
        elif backend != "daqp":
            raise ValueError(f"unknown QP backend '{backend}' (daqp or casadi:<plugin>)")

    @staticmethod
    def _bind(k: Constraint, J: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        J[:] = k.J
        k.J, k.lo, k.hi = J, lo, hi

    def solve(self) -> np.ndarray:
        """z = [q̇; ẋ; ε] from the constraints' current e, J and bounds (a fresh array each solve)."""
        for band in self._bands:
            band()
        H, f = self.H, self.f
        if self._box_only and self._conic is None:
            np.multiply(self._JEb_aug, self._w_aug, out=self._JEw_aug)
            np.dot(self._JEw_aug.T, self._JEb_aug, out=self.X)
            _, x, info = dposv(self._X_H, self._X_f)  # H z = −f
            if info == 0:
                lo, hi = self.box_lists or (self.bounds_lo.tolist(), self.bounds_hi.tolist())
                for v, a, b in zip(x.tolist(), lo, hi):
                    if v < a or v > b:
                        break
                else:
                    self.fell_back = False
                    self.z = x
                    return x
            H[:] = self._X_H  # a bound binds: DAQP on the assembled problem
            np.negative(self._X_f, out=f)
        else:
            self._assemble()
            if self._conic is not None:
                self.z = self._solve_casadi()
                return self.z
        x, _, flag, _ = daqp.solve(H, f, self.A, self.bu, self.bl, self.sense)
        self.fell_back = flag not in DAQP_OPTIMAL
        if self.fell_back:
            x = self._soft_fallback()
        self.z = x  # rebound: DAQP returns a fresh array
        return x

    def _assemble(self) -> None:
        """H and f from the constraints' J and bounds (the general path)."""
        nz, H, f, JEw = self.nz, self.H, self.f, self.JEw
        np.multiply(self.JEb, self._neg_wE, out=JEw)
        np.dot(JEw.T, self.JEb, out=self.X)
        if self._one_block:
            np.subtract(self.H0, self._X_H, out=H)
            if self._box_only:  # f is X's last row only on the non-box path; here it is its own buffer
                f[:] = self._X_f
        else:
            H[:] = self.H0
            self._H_z -= self._X_H
            f[:nz] = self._X_f  # the slacks' entries stay 0

    def dense(self) -> tuple[np.ndarray, np.ndarray]:
        """Copies of the current QP's H and f (the box-only path assembles them only for DAQP)."""
        if self._box_only and self._conic is None:
            return self._X_H.copy(), -self._X_f
        return self.H.copy(), self.f.copy()

    def _solve_casadi(self) -> np.ndarray:
        n = self.n
        sol = self._conic(h=self.H, g=self.f, a=self.A, lbx=self.bl[:n], ubx=self.bu[:n],
                          lba=self.bl[n:], uba=self.bu[n:])
        self.fell_back = False
        return np.array(sol["x"], dtype=float).reshape(-1)

    def _soft_fallback(self) -> np.ndarray:
        """Hard rows infeasible: penalise them instead; the q̇ bounds stay hard (always feasible)."""
        nz, n = self.nz, self.n
        H, f = self.H.copy(), self.f.copy()
        for k in self.hard:
            mid = np.where(np.isfinite(k.lo) & np.isfinite(k.hi), 0.5 * (k.lo + k.hi),
                           np.where(np.isfinite(k.lo), k.lo, np.where(np.isfinite(k.hi), k.hi, 0.0)))
            JW = k.J.T * (2.0 * (1.0 + self.c) * self.hard_fallback_weight)
            H[:nz, :nz] += JW @ k.J
            f[:nz] -= JW @ mid
        ms = self.n_slack
        bu = np.concatenate([self.bu[:n], self.bu[n: n + ms]])
        bl = np.concatenate([self.bl[:n], self.bl[n: n + ms]])
        x, _, flag, _ = daqp.solve(H, f, self.A[:ms].copy(), bu, bl, np.zeros(n + ms, dtype=np.int32))
        return x if flag in DAQP_OPTIMAL else np.zeros(n)
