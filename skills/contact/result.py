"""What one contact step returns: the wrench on the held part and the contacts behind it."""
from __future__ import annotations

from dataclasses import dataclass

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


class CompiledRecords:
    """One PegInHole pair's contact records of one step, as the compiled kernel wrote them.

    `rows` is at first a view of the kernel's record buffer (see _peg_hole_kernel.c for the layout);
    ContactModel calls `detach()` on a result still referenced elsewhere before the kernel reuses that buffer.
    """

    __slots__ = ("rows", "n", "sources")

    def __init__(self, rows: np.ndarray, n: int, sources: tuple[str, ...]) -> None:
        self.rows, self.n, self.sources = rows, n, sources

    def detach(self) -> None:
        """Own a copy of the rows (the kernel will overwrite its buffer)."""
        self.rows = self.rows[:self.n].copy()

    def contacts(self) -> list[Contact]:
        src = self.sources
        return [Contact((r[0], r[1], r[2]), (r[3], r[4], r[5]), r[6], r[11], (r[12], r[13], r[14]), r[15] != 0.0,
                        src[int(r[8])])
                for r in self.rows[:self.n].tolist()]


class ContactResult:
    """The contact wrench ON the held part, about its origin, in world axes: (fx, fy, fz, tx, ty, tz).

    `contacts` is built on first read: the simulator's hot path only reads the wrench, so a step
    keeps flat records and makes the Contact objects only when someone asks for them.
    """

    __slots__ = ("wrench", "_contacts", "_records", "__weakref__")  # weakref: see ContactModel.step

    def __init__(self, wrench: np.ndarray, contacts: list[Contact] | None = None, *,
                 records: list | None = None) -> None:
        self.wrench = wrench
        # records, in contact order: (hit, normal_force, fx, fy, fz, sliding) per contact of the Python path
        # (see ContactModel.step), or a CompiledRecords for the contacts of one pair stepped by the kernel
        self._records = records if contacts is None and records else None
        self._contacts = contacts if contacts is not None else None if self._records else []

    @property
    def contacts(self) -> list[Contact]:
        if self._contacts is None:
            out: list[Contact] = []
            for r in self._records:
                if type(r) is CompiledRecords:
                    out.extend(r.contacts())
                else:
                    h, fn, gx, gy, gz, sl = r
                    out.append(Contact((h[0], h[1], h[2]), (h[3], h[4], h[5]), h[6], fn, (gx, gy, gz), sl, h[8]))
            self._contacts = out
            self._records = None
        return self._contacts

    def _detach(self) -> None:
        """Copy out the records still in a kernel's buffer, which its next step but one overwrites."""
        if self._records is not None:
            for r in self._records:
                if type(r) is CompiledRecords:
                    r.detach()

    @contacts.setter
    def contacts(self, value: list[Contact]) -> None:
        self._contacts, self._records = value, None

    def __repr__(self) -> str:
        return f"ContactResult(wrench={self.wrench!r}, contacts={self.contacts!r})"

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
