"""What one contact step returns: the wrench on the held part and the contacts behind it."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Vec = tuple[float, float, float]


@dataclass(slots=True)
class Contact:
    """One contact in world coordinates (3-tuples, so the hot path allocates no arrays).

    `normal` is the unit direction in which the normal force pushes the held part; `friction`
    is the tangential force on the held part (N); `sliding` tells slip from stick.
    """

    point: Vec
    normal: Vec
    depth: float
    normal_force: float
    friction: Vec
    sliding: bool
    source: str  # model and feature, e.g. "peg_in_hole:big_rotor_in_housing/wall"

    @property
    def force(self) -> np.ndarray:
        """The total contact force on the held part (normal + friction), N."""
        n, f = self.normal, self.friction
        return np.array([self.normal_force * n[i] + f[i] for i in range(3)])


@dataclass(slots=True)
class ContactResult:
    """The contact wrench ON the held part, about its origin, in world axes: (fx, fy, fz, tx, ty, tz)."""

    wrench: np.ndarray
    contacts: list[Contact] = field(default_factory=list)

    @property
    def force(self) -> np.ndarray:
        return self.wrench[:3]

    @property
    def torque(self) -> np.ndarray:
        return self.wrench[3:]

    @property
    def total_normal_force(self) -> float:
        return float(sum(c.normal_force for c in self.contacts))

    def normal_force(self, feature: str) -> float:
        """Sum of the normal forces of the contacts whose source ends with `/feature` (e.g. "wall")."""
        return float(sum(c.normal_force for c in self.contacts if c.source.endswith("/" + feature)))

    def friction_force(self, feature: str) -> np.ndarray:
        out = np.zeros(3)
        for c in self.contacts:
            if c.source.endswith("/" + feature):
                out += c.friction
        return out
