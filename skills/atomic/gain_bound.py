"""The admittance loop's gain bound with the low-level controller's transport delay and lag.

Against a contact of stiffness k the force loop is x[n+1] = x[n] + w[n], where w is the motion of one step:
the command u[n] = −a·x[n] (a = K·k·dt), applied d cycles late and through a first-order lag
w[n] = w[n−1] + λ(u[n−d] − w[n−1]) (λ = dt/(τ+dt); 1 without a lag). Its characteristic polynomial is
z^d (z − 1)(z − 1 + λ) + aλz; the loop is stable while every root lies inside the unit circle. Without delay
and lag that holds for a < 2; with a delay alone, for a < 2 sin(π/(4d + 2)). The runner keeps a gain margin
of 2 on that limit, which is the documented K·k·dt < 1 without delay and lag.
"""
from __future__ import annotations

import functools
import math

import numpy as np

GAIN_MARGIN = 2.0


def spectral_radius(a: float, delay: int, lag: float = 1.0) -> float:
    """The largest |root| of the loop's characteristic polynomial at K·k·dt = a (stable below 1)."""
    z_d = np.zeros(delay + 1)
    z_d[0] = 1.0                                    # z^d
    p = np.polymul(z_d, np.polymul([1.0, -1.0], [1.0, lag - 1.0]))
    p = np.polyadd(p, [a * lag, 0.0])               # + aλz
    return float(np.max(np.abs(np.roots(p))))


@functools.lru_cache(maxsize=64)
def stability_limit(delay_cycles: int = 0, lag: float = 1.0) -> float:
    """The largest K·k·dt the loop is stable at: 2 sin(π/(4d + 2)) without a lag (2 without delay either),
    else by bisection on the roots' radius."""
    if not 0.0 < lag <= 1.0 or delay_cycles < 0:
        raise ValueError(f"lag factor {lag} must be in (0, 1] and delay_cycles {delay_cycles} >= 0")
    if lag == 1.0:
        return 2.0 * math.sin(math.pi / (4 * delay_cycles + 2))
    lo, hi = 0.0, 4.0 / lag  # without delay a lag alone allows up to 2(2 − λ)/λ
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if spectral_radius(mid, delay_cycles, lag) < 1.0 else (lo, mid)
    return lo


def gain_bound(delay_cycles: int = 0, lag: float = 1.0) -> float:
    """The K·k·dt the runner allows: the stability limit over GAIN_MARGIN (1 without delay and lag)."""
    return stability_limit(delay_cycles, lag) / GAIN_MARGIN
