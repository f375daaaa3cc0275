"""What one contact step returns: the wrench on the held part and the contacts behind it."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(slots=True)
class Contact:
    """One contact, in world coordinates. `normal` is the direction the normal force pushes the held part."""

    point: np.ndarray
    normal: np.ndarray
    depth: float
    normal_force: float
    friction_force: np.ndarray
    sliding: bool
    source: str  # which model and feature produced it, e.g. "peg_in_hole:small_rotor/wall"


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
