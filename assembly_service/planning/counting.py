"""How many linear extensions (feasible sequences) a precedence DAG has: exact or estimated."""
from __future__ import annotations

import math
import random
from collections.abc import Sequence

EXACT_LIMIT = 12


def count_linear_extensions(n: int, edges: Sequence[tuple[int, int]], *, exact_limit: int = EXACT_LIMIT,
                            samples: int = 400, seed: int = 0) -> tuple[float, bool, str]:
    """(count, exact, method) for the DAG on nodes 0..n-1 with edges (before, after).

    Up to `exact_limit` nodes: dynamic programming over the subsets of done tasks (exact). Above it:
    Knuth's estimator, the mean over random greedy sequences of the product of the number of
    tasks available at each step (unbiased), from a fixed seed so it is reproducible.
    """
    if n <= exact_limit:
        preds = [0] * n
        for a, b in edges:
            preds[b] |= 1 << a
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
        return ways[(1 << n) - 1], True, f"exact: dynamic programming over subsets (n <= {exact_limit})"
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
        while ready:
            log_product += math.log(len(ready))
            i = rng.randrange(len(ready))
            ready[i], ready[-1] = ready[-1], ready[i]
            t = ready.pop()
            for u in succs[t]:
                indeg[u] -= 1
                if indeg[u] == 0:
                    ready.append(u)
        logs.append(log_product)
    top = max(logs)
    estimate = math.exp(top) * sum(math.exp(v - top) for v in logs) / samples
    return estimate, False, f"estimated: Knuth's random-path estimator, {samples} samples, seed {seed}"
