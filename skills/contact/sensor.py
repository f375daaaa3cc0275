"""A six-axis force/torque sensor: the true wrench plus a constant bias and gaussian noise."""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

_BLOCK = 4096  # noise rows drawn at once: one generator call per ~4 s at 1 kHz instead of one per step


class FTSensor:
    """Measures a wrench (fx, fy, fz, tx, ty, tz) in the sensor frame; deterministic per seed.

    The noise is drawn in blocks of rows from the seeded generator; numpy's generator fills an
    array in order, so the sequence is the same as one draw of six per reading.
    """

    def __init__(self, bias: Sequence[float] = (0.0,) * 6, noise_std: tuple[float, float] = (0.0, 0.0),
                 seed: int = 0) -> None:
        self.bias = np.asarray(bias, dtype=float).reshape(6)
        if len(noise_std) != 2 or min(noise_std) < 0:
            raise ValueError("noise_std must be (force N, torque N m), both >= 0")
        self._std = np.array([noise_std[0]] * 3 + [noise_std[1]] * 3, dtype=float)
        self._noisy = bool(np.any(self._std > 0.0))
        self._seed = seed
        self.reset()

    def reset(self) -> None:
        """Restart the noise sequence from the seed."""
        self._rng = np.random.default_rng(self._seed)
        self._noise = np.empty((0, 6))
        self._next = 0

    def measure(self, wrench_in_sensor_frame: np.ndarray) -> np.ndarray:
        w = np.asarray(wrench_in_sensor_frame, dtype=float).reshape(6)
        if not self._noisy:  # std 0: the noise term is exactly zero, skip the draw
            return w + self.bias
        i = self._next
        if i == len(self._noise):
            self._noise = self._std * self._rng.standard_normal((_BLOCK, 6))
            i = 0
        self._next = i + 1
        return w + self.bias + self._noise[i]
