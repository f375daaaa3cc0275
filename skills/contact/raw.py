"""Raw geometric contacts, as the geometry models hand them to the force law."""
from __future__ import annotations

from dataclasses import dataclass

Vec = tuple[float, float, float]


@dataclass(slots=True)
class RawContact:
    """A penetration found by a geometry model, before any force is computed.

    `point` and `normal` are world 3-tuples; `normal` is the unit direction that pushes the held
    part out (a pair model gives it for its peg; the contact model flips it when the hole is
    held). `scale` multiplies the pair's stiffness and damping (a face sampled at n points gets
    1/n each), `mu_scale` its friction coefficient; `key` identifies the contact from step to
    step, for its friction anchor.
    """

    point: Vec
    normal: Vec
    depth: float
    key: tuple
    source: str
    scale: float = 1.0
    mu_scale: float = 1.0
