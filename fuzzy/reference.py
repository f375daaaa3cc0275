"""scikit-fuzzy as the reference engine: the same rule base built in `skfuzzy.control`.

Conventions differ in two places, so a like-with-like comparison needs care:
- skfuzzy reads an input's membership by linear interpolation on the antecedent's universe grid;
  MATLAB (and this engine) evaluate the formula. A fine input grid makes the difference ~1e-9.
- skfuzzy's centroid is the exact centroid of the piecewise-linear aggregate, on the output universe
  plus the points where each term's line crosses its cut level; MATLAB's is the discrete
  sum(y * mu) / sum(mu) over the output samples. `skfuzzy_centroid` reproduces skfuzzy's rule from
  this engine's cut levels, so both engines can be compared on the same output discretization.
"""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from fuzzy.engine import RuleBase
from fuzzy.errors import RuleBaseError
from fuzzy.membership import evaluate
from fuzzy.spec import RuleBaseSpec

DEFAULT_INPUT_POINTS = 20_001


def build_skfuzzy(spec: RuleBaseSpec, input_points: int = DEFAULT_INPUT_POINTS):
    """A `skfuzzy.control.ControlSystem` with the same variables, sets, rules and weights.

    Output universes use the rule base's `resolution` samples, as the engine does."""
    from skfuzzy import control as ctrl  # noqa: PLC0415 (optional at import time of the package)

    ants, cons = {}, {}
    for v in spec.inputs:
        u = np.linspace(v.universe[0], v.universe[1], input_points)
        ants[v.name] = ctrl.Antecedent(u, v.name)
        for s in v.sets:
            ants[v.name][s.name] = evaluate(s.mf, s.params, u)
    for v in spec.outputs:
        u = np.linspace(v.universe[0], v.universe[1], spec.resolution)
        cons[v.name] = ctrl.Consequent(u, v.name, defuzzify_method="centroid")
        for s in v.sets:
            cons[v.name][s.name] = evaluate(s.mf, s.params, u)
    rules = []
    for i, r in enumerate(spec.rules):
        p = spec.parse(r)
        terms = [~ants[c.variable][c.set] if c.negated else ants[c.variable][c.set] for c in p.antecedents]
        expr = terms[0]
        for t in terms[1:]:
            expr = (expr & t) if p.connective == "and" else (expr | t)
        if any(c.negated for c in p.consequents):
            raise RuleBaseError(f"rules[{i}]: skfuzzy has no NOT on consequents")
        consequents = [cons[c.variable][c.set] % r.weight for c in p.consequents]
        rules.append(ctrl.Rule(expr, consequents, label=f"rule{i}"))
    return ctrl.ControlSystem(rules)


def skfuzzy_infer(system, inputs: Mapping[str, float]) -> dict[str, float]:
    """One inference through `ControlSystemSimulation`."""
    from skfuzzy import control as ctrl  # noqa: PLC0415

    sim = ctrl.ControlSystemSimulation(system, cache=False)
    for k, v in inputs.items():
        sim.input[k] = float(v)
    sim.compute()
    return dict(sim.output)


def skfuzzy_centroid(samples: np.ndarray, curves: np.ndarray, cuts: np.ndarray, used: np.ndarray) -> float:
    """skfuzzy's centroid of max_j min(cut_j, mf_j) for one row (see the module docstring).

    `used[j]` is False for a term no rule concludes (skfuzzy leaves it out)."""
    extra = []
    for cut, mf in zip(cuts[used], curves[used]):
        above = mf > cut if cut == 0.0 else mf >= cut
        i = np.flatnonzero(np.diff(above))
        extra.append(samples[i] + (cut - mf[i]) * (samples[i + 1] - samples[i]) / (mf[i + 1] - mf[i]))
    x = np.union1d(samples, np.concatenate(extra)) if extra else samples
    y = np.zeros_like(x)
    for cut, mf in zip(cuts[used], curves[used]):
        np.maximum(y, np.minimum(cut, np.interp(x, samples, mf)), out=y)
    x1, x2, y1, y2 = x[:-1], x[1:], y[:-1], y[1:]
    area = 0.5 * (x2 - x1) * (y1 + y2)
    moment = (x2 - x1) / 6.0 * (x1 * (2 * y1 + y2) + x2 * (y1 + 2 * y2))  # exact for a linear piece
    return float(moment.sum() / max(area.sum(), np.finfo(float).eps))


def infer_skfuzzy_convention(rb: RuleBase, inputs: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """This engine's cut levels, defuzzified with skfuzzy's centroid: comparable to skfuzzy 1:1."""
    cuts = rb.cuts_batch(inputs)
    out = {}
    for o in rb._outputs:  # noqa: SLF001 (same package)
        used = np.array([len(t) > 0 for t in o.term_rules])
        out[o.name] = np.array([skfuzzy_centroid(o.samples, o.curves, row, used) for row in cuts[o.name]])
    return out
