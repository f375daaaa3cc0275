"""A modelled camera: it estimates a part's world pose with its own noise (the simulator lends it the truth).

Noise model: gaussian, independent per axis, `position_noise` m on x, y, z and a rotation of gaussian
`angle_noise` rad about each axis, drawn from its own seeded generator (one draw of six per observation).
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
from pydantic import BaseModel, ConfigDict, Field


class CameraConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    position_noise: float = Field(2e-4, ge=0, description="standard deviation per axis, m")
    angle_noise: float = Field(2e-3, ge=0, description="standard deviation per axis, rad")
    seed: int = 0


class Camera:
    """Observes parts: the true pose, perturbed by its noise model. Skills read it through the runner's `locate`."""

    def __init__(self, true_pose: Callable[[str], np.ndarray], config: CameraConfig | None = None) -> None:
        self._true_pose = true_pose
        self.config = config or CameraConfig()
        self._rng = np.random.default_rng(self.config.seed)

    def observe(self, part: str) -> np.ndarray:
        """An estimate of `part`'s world pose (4x4), with this camera's noise."""
        c = self.config
        e = self._rng.standard_normal(6)
        T = np.array(self._true_pose(part), dtype=float)
        T[:3, 3] += c.position_noise * e[:3]
        T[:3, :3] = pin.exp3(c.angle_noise * e[3:]) @ T[:3, :3]
        return T
