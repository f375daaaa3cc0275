"""Pick one task order from the precedence graph by a documented cost.

Cost, compared lexicographically: (tool changes, reorientations). A tool change is a task whose tool
differs from the one mounted (the cell's initial tool at the start); a reorientation is a task whose
assembly direction differs from the previous task's. Ties go to the order that is earliest when
tasks are compared by their position in the package. Up to `exact_limit` tasks the optimum is
found by dynamic programming over (done tasks, tool and direction of the last task); above it, a
greedy pass takes, at each step, the cheapest available task (then the earliest in the package).
"""
from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence

from pydantic import BaseModel, ConfigDict, Field

EXACT_LIMIT = 12


class SequenceChoice(BaseModel):
    model_config = ConfigDict(extra="forbid")

    order: list[str]
    tool_changes: int
    reorientations: int
    optimal: bool = Field(description="exact optimum of the cost (else a greedy order)")
    rule: str


def choose_sequence(tasks: Sequence[str], edges: set[tuple[str, str]], tools: Mapping[str, str],
                    directions: Mapping[str, tuple[float, float, float]], initial_tool: str, *,
                    exact_limit: int = EXACT_LIMIT) -> SequenceChoice:
    n = len(tasks)
    index = {t: i for i, t in enumerate(tasks)}
    preds = [0] * n
    for a, b in edges:
        preds[index[b]] |= 1 << index[a]
    # A "class" is what the cost of the next step depends on: the last task's tool and direction.
    classes: dict[tuple[str, tuple[float, ...]], int] = {}
    cls = [classes.setdefault((tools[t], tuple(round(c, 9) for c in directions[t])), len(classes)) for t in tasks]
    keys = list(classes)

    def step(last: int, t: int) -> tuple[int, int]:
        tool_now, dir_now = (initial_tool, None) if last < 0 else keys[last]
        tool_t, dir_t = keys[cls[t]]
        return int(tool_t != tool_now), int(dir_now is not None and dir_t != dir_now)

    full = (1 << n) - 1

    def ready(done: int) -> list[int]:
        return [t for t in range(n) if not done >> t & 1 and preds[t] & ~done == 0]

    order: list[int] = []
    done, last = 0, -1
    optimal = n <= exact_limit
    if optimal:
        @functools.lru_cache(maxsize=None)
        def best(done: int, last: int) -> tuple[int, int]:
            if done == full:
                return (0, 0)
            out = None
            for t in ready(done):
                c, r = step(last, t)
                sub = best(done | 1 << t, cls[t])
                cand = (c + sub[0], r + sub[1])
                out = cand if out is None or cand < out else out
            if out is None:
                raise ValueError("precedence edges contain a cycle")
            return out

        while done != full:
            target = best(done, last)
            for t in ready(done):  # ascending index: the earliest task that keeps the optimum
                c, r = step(last, t)
                sub = best(done | 1 << t, cls[t])
                if (c + sub[0], r + sub[1]) == target:
                    break
            order.append(t)
            done, last = done | 1 << t, cls[t]
    else:
        while done != full:
            avail = ready(done)
            if not avail:
                raise ValueError("precedence edges contain a cycle")
            t = min(avail, key=lambda u: (step(last, u), u))
            order.append(t)
            done, last = done | 1 << t, cls[t]
    changes = reorient = 0
    prev = -1
    for t in order:
        c, r = step(prev, t)
        changes, reorient, prev = changes + c, reorient + r, cls[t]
    rule = ("minimise (tool changes, reorientations) lexicographically, ties to the earliest task in the package; "
            + (f"exact dynamic programming (<= {exact_limit} tasks)" if optimal else
               f"greedy cheapest-next (> {exact_limit} tasks)"))
    return SequenceChoice(order=[tasks[t] for t in order], tool_changes=changes, reorientations=reorient,
                          optimal=optimal, rule=rule)
