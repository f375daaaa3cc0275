"""A six-axis force/torque sensor: the true wrench plus a constant bias and gaussian noise."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class FTSensor:
    """Measures a wrench (fx, fy, fz, tx, ty, tz) in the sensor frame; deterministic per seed."""

    def __init__(self, bias: Sequence[float] = (0.0,) * 6, noise_std: tuple[float, float] = (0.0, 0.0),
                 seed: int = 0) -> None:
        self.bias = np.asarray(bias, dtype=float).reshape(6)
        if len(noise_std) != 2 or min(noise_std) < 0:
            raise ValueError("noise_std must be (force N, torque N m), both >= 0")
        self._std = np.array([noise_std[0]] * 3 + [noise_std[1]] * 3, dtype=float)
        self._seed = seed
        self._rng = np.random.default_rng(seed)

    def reset(self) -> None:
        """Restart the noise sequence from the seed."""
        self._rng = np.random.default_rng(self._seed)

    def measure(self, wrench_in_sensor_frame: np.ndarray) -> np.ndarray:
        w = np.asarray(wrench_in_sensor_frame, dtype=float).reshape(6)
        return w + self.bias + self._std * self._rng.standard_normal(6)
