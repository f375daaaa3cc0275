"""Set-based singularity-robust task priority (Moe et al.), CASCLIK's pseudo-inverse option.

Constraints are taken in list order as priorities. Equality and velocity-equality tasks give
q̇_d by eqs. (11)/(12); set tasks give 0 and, when active, project lower tasks into their null space
(eqs. (21)-(24)). The modes (activation combinations of the set tasks) are tried with fewer active
sets first; the first whose command keeps every inactive set in its tangent cone (Algorithm 1) wins.
Velocity-set tasks are not defined in this framework (paper 7) and are ignored.
"""
from __future__ import annotations

import itertools

import numpy as np

from skills.control.constraints import Constraint, Kind, in_tangent_cone


def _pinv(J: np.ndarray) -> np.ndarray:
    return np.linalg.pinv(J, rcond=1e-6)


def _activation(k: Constraint, e_dot: np.ndarray | None) -> np.ndarray:
    """Eq. (22): rows outside the set; an active set that is still inside uses the rows heading out."""
    s = (k.e < k.lower) | (k.e > k.upper)
    if not s.any() and e_dot is not None:
        span = np.maximum(k.upper - k.lower, 1e-12)
        s = ((k.e - k.lower) / span < 0.5) & (e_dot < 0) | ((k.upper - k.e) / span < 0.5) & (e_dot > 0)
    return s


def _command(constraints: list[Constraint], active: set[int], nz: int, previous: np.ndarray | None) -> np.ndarray:
    qd = np.zeros(nz)
    stack: list[np.ndarray] = []
    for i, k in enumerate(constraints):
        N = np.eye(nz)
        if stack:
            Ja = np.vstack(stack)
            N -= _pinv(Ja) @ Ja
        if k.kind in (Kind.EQUALITY, Kind.VELOCITY_EQUALITY):
            # eq. (34) in its recursive form: the lower task corrects only what the higher ones left
            qd += _pinv(k.J @ N) @ (k.lo - k.J @ qd) if stack else _pinv(k.J) @ k.lo
            stack.append(k.J)
        elif k.kind is Kind.SET and i in active:
            s = _activation(k, None if previous is None else k.J @ previous + k.de_dt)
            if s.any():
                stack.append(k.J[s])
    return qd


def solve_nullspace(constraints: list[Constraint], nz: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The task-priority command, scaled uniformly into the velocity bounds lo ≤ q̇ ≤ hi."""
    for k in constraints:
        k.band()
    set_ids = [i for i, k in enumerate(constraints) if k.kind is Kind.SET]
    qd = np.zeros(nz)
    first = _command(constraints, set(), nz, None)
    for n_active in range(len(set_ids) + 1):
        done = False
        for active in itertools.combinations(set_ids, n_active):
            qd = first if n_active == 0 else _command(constraints, set(active), nz, first)
            ok = all(in_tangent_cone(constraints[i].e, constraints[i].lower, constraints[i].upper,
                                     constraints[i].J @ qd + constraints[i].de_dt)
                     for i in set_ids if i not in active)
            if ok:
                done = True
                break
        if done:
            break
    return _scale_into(qd, lo, hi)


def _scale_into(qd: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Scale q̇ uniformly (keeping its direction) into lo ≤ q̇ ≤ hi, then clip what scaling can't fix."""
    s = 1.0
    for v, a, b in zip(qd, lo, hi):
        if v > b and b > 0:
            s = min(s, b / v)
        elif v < a and a < 0:
            s = min(s, a / v)
    return np.clip(s * qd, lo, hi)
