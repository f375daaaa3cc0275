"""Success rates with their 95 % Wilson score interval (Wilson 1927; Newcombe 1998, method 3)."""
from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable

Z95 = 1.959963984540054  # the standard normal's 97.5 % quantile


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion, without continuity correction."""
    if n <= 0:
        return (0.0, 1.0)
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be within 0..{n}, got {successes}")
    p, z2 = successes / n, z * z
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = z / (1 + z2 / n) * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))
    return (max(0.0, centre - half), min(1.0, centre + half))


def rate(outcomes: Iterable[bool]) -> dict[str, float | int]:
    """{n, successes, success_rate, wilson95_low, wilson95_high} of a list of outcomes."""
    values = list(outcomes)
    n, k = len(values), sum(bool(v) for v in values)
    low, high = wilson_interval(k, n)
    return {"n": n, "successes": k, "success_rate": k / n if n else 0.0, "wilson95_low": low, "wilson95_high": high}


def count_events(events: Iterable[str | None]) -> dict[str, int]:
    """Failure event -> count, most frequent first (None, a success, is not counted)."""
    return dict(Counter(e for e in events if e is not None).most_common())
