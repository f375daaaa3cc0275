"""How many linear extensions (feasible sequences) a precedence DAG has: exact, or estimated."""
from __future__ import annotations

import math
import random
from collections import defaultdict
from collections.abc import Sequence
from decimal import Decimal
from typing import NamedTuple

EXACT_LIMIT = 12
IDEAL_BUDGET = 20_000  # most order ideals (sets of done tasks) the exact count above EXACT_LIMIT may visit
SAMPLES = 400


class SequenceCount(NamedTuple):
    count: int | float
    exact: bool
    method: str
    rel_stderr: float | None  # of an estimate; None when exact


def count_linear_extensions(n: int, edges: Sequence[tuple[int, int]], *, exact_limit: int = EXACT_LIMIT,
                            ideal_budget: int = IDEAL_BUDGET, samples: int = SAMPLES, seed: int = 0) -> SequenceCount:
    """The number of orders of nodes 0..n-1 that respect every edge (before, after).

    - n <= exact_limit: dynamic programming over all subsets of done tasks (exact).
    - above: the same recursion over the reachable sets of done tasks only (the order ideals), layer
      by layer, which stays small for narrow graphs (a stack, a chain of sub-assemblies); exact if
      at most `ideal_budget` ideals are met in all (which bounds the work to ideal_budget * n steps).
    - otherwise: Knuth's estimator, the mean over random greedy orders of the product of the number
      of tasks available at each step (unbiased), from a fixed seed, with its relative standard error.
    """
    preds = [0] * n
    for a, b in edges:
        preds[b] |= 1 << a
    if n <= exact_limit:
        ways = [0] * (1 << n)
        ways[0] = 1
        for done in range(1 << n):
            w = ways[done]
            if not w:
                continue
            for t in range(n):
                bit = 1 << t
                if not done & bit and preds[t] & ~done == 0:
                    ways[done | bit] += w
        return SequenceCount(ways[(1 << n) - 1], True, f"exact: dynamic programming over subsets (n <= {exact_limit})",
                             None)
    exact = _count_over_ideals(n, preds, ideal_budget)
    if exact is not None:
        return SequenceCount(exact, True, "exact: dynamic programming over the order ideals", None)
    return _knuth_estimate(n, edges, samples, seed)


def _count_over_ideals(n: int, preds: list[int], budget: int) -> int | None:
    layer: dict[int, int] = {0: 1}
    seen = 1
    for _ in range(n):
        nxt: defaultdict[int, int] = defaultdict(int)
        for done, ways in layer.items():
            for t in range(n):
                if not done >> t & 1 and preds[t] & ~done == 0:
                    nxt[done | 1 << t] += ways
            if seen + len(nxt) > budget:
                return None
        seen += len(nxt)
        layer = nxt
    return sum(layer.values()) if layer else 0


def _knuth_estimate(n: int, edges: Sequence[tuple[int, int]], samples: int, seed: int) -> SequenceCount:
    succs: list[list[int]] = [[] for _ in range(n)]
    indeg0 = [0] * n
    for a, b in set(edges):
        succs[a].append(b)
        indeg0[b] += 1
    rng = random.Random(seed)
    logs = []
    for _ in range(samples):
        indeg = indeg0[:]
        ready = [t for t in range(n) if indeg[t] == 0]
        log_product = 0.0
        placed = 0
        while ready:
            log_product += math.log(len(ready))
            i = int(rng.random() * len(ready))
            ready[i], ready[-1] = ready[-1], ready[i]
            t = ready.pop()
            placed += 1
            for u in succs[t]:
                indeg[u] -= 1
                if indeg[u] == 0:
                    ready.append(u)
        if placed < n:  # a cycle: no order at all
            return SequenceCount(0, True, "exact: the graph has a cycle", None)
        logs.append(log_product)
    top = max(logs)
    scaled = [math.exp(v - top) for v in logs]
    mean = sum(scaled) / samples
    var = sum((s - mean) ** 2 for s in scaled) / max(samples - 1, 1)
    rel = math.sqrt(var / samples) / mean
    # e^top overflows a float past ~170 free tasks (170! > 1e306): then the estimate is an int via Decimal.
    estimate = math.exp(top) * mean if top < 700 else int(Decimal(top).exp() * Decimal(mean))
    return SequenceCount(estimate, False,
                         f"estimated: Knuth's random-path estimator, {samples} samples, seed {seed}", rel)
