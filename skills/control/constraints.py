"""Constraints on output functions e(t, q, x, y), after CASCLIK / eTaSL (paper 7, eqs. (9)-(14)).

Each step an output function fills `e`, `J` (∂e/∂[q, x]) and `de_dt`; the constraint turns them into
one band lo ≤ J·[q̇; ẋ] ≤ hi. The set bands follow paper 7's Fig. 1 (ė pushed back into [e_l, e_u]):
K(e_l − e) ≤ ė ≤ K(e_u − e); the paper prints the bounds as K(e − e_l) ≤ ė ≤ K(e − e_u), which is the
same band with K negative definite.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum

import numpy as np


class Kind(str, Enum):
    EQUALITY = "equality"                  # ė = −K e
    SET = "set"                            # K(e_l − e) ≤ ė ≤ K(e_u − e)
    VELOCITY_EQUALITY = "velocity_equality"  # ė = ė_d
    VELOCITY_SET = "velocity_set"          # ė_l ≤ ė ≤ ė_u


@dataclass
class Constraint:
    """One task. Arrays are preallocated; output functions write into them in place."""

    name: str
    kind: Kind
    dim: int
    nvar: int
    gain: float | np.ndarray = 1.0
    hard: bool = False
    weight: float | np.ndarray = 1.0
    e: np.ndarray = field(init=False)
    J: np.ndarray = field(init=False)
    de_dt: np.ndarray = field(init=False)
    lower: np.ndarray = field(init=False)   # e_l (set) or ė_l (velocity set)
    upper: np.ndarray = field(init=False)   # e_u (set) or ė_u (velocity set)
    target: np.ndarray = field(init=False)  # ė_d (velocity equality)
    lo: np.ndarray = field(init=False)
    hi: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        z = lambda: np.zeros(self.dim)  # noqa: E731
        self.e, self.de_dt, self.lower, self.upper, self.target, self.lo, self.hi = z(), z(), z(), z(), z(), z(), z()
        self.lower[:] = -np.inf
        self.upper[:] = np.inf
        self.J = np.zeros((self.dim, self.nvar))
        self.w = np.broadcast_to(np.asarray(self.weight, dtype=float), (self.dim,)).copy()

    @property
    def is_equality(self) -> bool:
        return self.kind in (Kind.EQUALITY, Kind.VELOCITY_EQUALITY)

    def band(self) -> None:
        """Fill lo/hi for J·[q̇; ẋ] from e, de_dt and the bounds (eqs. (26)-(30))."""
        k = self.gain
        if self.kind is Kind.EQUALITY:
            np.multiply(-k, self.e, out=self.lo)
            self.lo -= self.de_dt
            if self.hi is not self.lo:
                self.hi[:] = self.lo
        elif self.kind is Kind.VELOCITY_EQUALITY:
            np.subtract(self.target, self.de_dt, out=self.lo)
            if self.hi is not self.lo:
                self.hi[:] = self.lo
        elif self.kind is Kind.SET:
            np.multiply(k, self.lower - self.e, out=self.lo)
            np.multiply(k, self.upper - self.e, out=self.hi)
            self.lo -= self.de_dt
            self.hi -= self.de_dt
        else:
            np.subtract(self.lower, self.de_dt, out=self.lo)
            np.subtract(self.upper, self.de_dt, out=self.hi)

    def ė(self, z: np.ndarray) -> np.ndarray:
        return self.J @ z + self.de_dt


def in_tangent_cone(e: np.ndarray, e_l: np.ndarray, e_u: np.ndarray, e_dot: np.ndarray) -> bool:
    """Paper 7, Algorithm 1: is ė in the extended tangent cone of the set [e_l, e_u] at e?"""
    if bool(np.all(e_l <= e)) and bool(np.all(e <= e_u)):
        return True
    s_l, s_u = np.sign(e - e_l), np.sign(e - e_u)
    d = s_l + s_u
    in_corner = bool(np.all(s_l == s_u))
    if in_corner:
        # the corner is approximated by a 45° cone about the inward diagonal −d (the printed
        # algorithm's |−d·ė| reads as this one-sided test: an inward ė is in the cone)
        return bool(float(-d @ e_dot) > np.linalg.norm(d) * np.linalg.norm(e_dot) * np.cos(np.pi / 4))
    return bool(float(d @ e_dot) < 0.0)
