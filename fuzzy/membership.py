"""Membership functions with MATLAB's formulas and parameter order, vectorized over x."""
from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

ArrayF = np.ndarray


def gaussmf(x: ArrayF, sigma: float, c: float) -> ArrayF:
    """MATLAB gaussmf(x, [sigma c]) = exp(-(x - c)^2 / (2 sigma^2))."""
    return np.exp(-0.5 * ((np.asarray(x, dtype=float) - c) / sigma) ** 2)


def gauss2mf(x: ArrayF, sigma1: float, c1: float, sigma2: float, c2: float) -> ArrayF:
    """MATLAB gauss2mf: a left gaussian up to c1, a right gaussian from c2, 1 in between."""
    x = np.asarray(x, dtype=float)
    left = np.where(x <= c1, np.exp(-0.5 * ((x - c1) / sigma1) ** 2), 1.0)
    right = np.where(x >= c2, np.exp(-0.5 * ((x - c2) / sigma2) ** 2), 1.0)
    return left * right


def _rising(x: ArrayF, a: float, b: float) -> ArrayF:
    """0 up to a, linear to 1 at b, 1 beyond; a vertical step when a == b."""
    if a == b:
        return np.where(x >= b, 1.0, 0.0)
    return np.clip((x - a) / (b - a), 0.0, 1.0)


def _falling(x: ArrayF, c: float, d: float) -> ArrayF:
    if c == d:
        return np.where(x <= c, 1.0, 0.0)
    return np.clip((d - x) / (d - c), 0.0, 1.0)


def trimf(x: ArrayF, a: float, b: float, c: float) -> ArrayF:
    """MATLAB trimf(x, [a b c]): feet at a and c, peak at b."""
    x = np.asarray(x, dtype=float)
    return np.minimum(_rising(x, a, b), _falling(x, b, c))


def trapmf(x: ArrayF, a: float, b: float, c: float, d: float) -> ArrayF:
    """MATLAB trapmf(x, [a b c d]): feet at a and d, shoulders at b and c."""
    x = np.asarray(x, dtype=float)
    return np.minimum(_rising(x, a, b), _falling(x, c, d))


MF_FUNCTIONS: dict[str, Callable[..., ArrayF]] = {
    "gaussmf": gaussmf,
    "gauss2mf": gauss2mf,
    "trimf": trimf,
    "trapmf": trapmf,
}
MF_ARITY = {"gaussmf": 2, "gauss2mf": 4, "trimf": 3, "trapmf": 4}


def evaluate(mf: str, params: Sequence[float], x: ArrayF) -> ArrayF:
    return MF_FUNCTIONS[mf](x, *params)


def peak(mf: str, params: Sequence[float]) -> float:
    """Where the set is (the position used to keep sets in order)."""
    if mf == "gaussmf":
        return float(params[1])
    if mf == "gauss2mf":
        return 0.5 * (params[1] + params[3])
    if mf == "trimf":
        return float(params[1])
    return 0.5 * (params[1] + params[2])
