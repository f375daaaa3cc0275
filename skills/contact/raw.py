"""Raw geometric contacts, as the geometry models hand them to the force law."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(slots=True)
class RawContact:
    """A penetration found by a geometry model, before any force is computed.

    `normal` is the unit direction that would push the held part out (world axes); `scale`
    multiplies the pair's stiffness and damping (a face sampled at n points gets 1/n each);
    `key` identifies the contact from step to step, for its friction anchor.
    """

    point: np.ndarray
    normal: np.ndarray
    depth: float
    key: tuple
    source: str
    scale: float = 1.0
    mu_scale: float = 1.0
