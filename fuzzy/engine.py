"""The Mamdani engine: a rule base compiled to index arrays, for one input or a vectorized batch.

With min implication and max aggregation, max_r min(s_r, mf_j(y)) = min(max_r s_r, mf_j(y)): the rules
that share a consequent set collapse to one cut level per set, and each set's membership over the
output universe is sampled once, at compile time.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from operator import itemgetter
from typing import Any

import numpy as np

from fuzzy.errors import OutOfRangeError, RuleBaseError
from fuzzy.membership import evaluate
from fuzzy.rules import ParsedRule
from fuzzy.spec import RuleBaseSpec

BATCH_CHUNK = 2048  # rows per block in the batch path: keeps the (rows, sets, samples) block ~8 MB


@dataclass(slots=True)
class RuleFiring:
    """One rule's activation: `strength` is its antecedent's degree (0..1), `activation` = weight * strength."""

    index: int  # 0-based position in the rule base's `rules`
    text: str
    strength: float
    weight: float
    activation: float


@dataclass(slots=True)
class InferenceResult:
    """Crisp outputs, every rule's firing strength, the clamped inputs and, on request, the aggregated sets.

    Plain fields only, so `dataclasses.asdict` and pydantic serialize it as it is; `firing` is derived
    on access (building 21 objects per inference would cost more than the inference itself)."""

    inputs: dict[str, float]
    outputs: dict[str, float]
    strengths: list[float]  # antecedent degree of each rule, in rule order
    clamped: list[str] = field(default_factory=list)
    # output name -> {"universe": [...], "membership": [...]}, only with infer(..., explain=True)
    aggregated: dict[str, dict[str, list[float]]] | None = None
    rules: tuple[str, ...] = ()  # the rules as written
    weights: tuple[float, ...] = ()

    @property
    def firing(self) -> list[RuleFiring]:
        return [RuleFiring(i, t, s, w, s * w) for i, (t, w, s) in enumerate(zip(self.rules, self.weights, self.strengths))]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: inputs, outputs, clamped, rules (index, rule, strength, weight, activation), aggregated."""
        return {"inputs": dict(self.inputs), "outputs": dict(self.outputs), "clamped": list(self.clamped),
                "rules": [{"index": f.index, "rule": f.text, "strength": f.strength, "weight": f.weight,
                           "activation": f.activation} for f in self.firing],
                "aggregated": self.aggregated}


@dataclass(frozen=True, slots=True)
class _Output:
    name: str
    samples: np.ndarray  # (N,) evenly spaced over the universe
    curves: np.ndarray  # (T, N) membership of each consequent term (sets, then used complements)
    term_rules: tuple[np.ndarray, ...]  # per term: indices of the rules that conclude it
    midpoint: float  # MATLAB's answer when no rule fires


def _is_number(v: Any) -> bool:
    try:
        float(v)
    except (TypeError, ValueError):
        return False
    return True


class RuleBase:
    """A compiled rule base. Build it with `RuleBase(spec)`, `load_rulebase(path)` or `insertion_rulebase()`."""

    def __init__(self, spec: RuleBaseSpec):
        self.spec = spec
        self.name = spec.name
        self.input_names = [v.name for v in spec.inputs]
        self.output_names = [v.name for v in spec.outputs]
        self.ranges = {v.name: (float(v.universe[0]), float(v.universe[1])) for v in spec.inputs}
        self.parsed: list[ParsedRule] = [spec.parse(r) for r in spec.rules]
        self.rule_texts = [r.rule for r in spec.rules]
        self.weights = np.array([r.weight for r in spec.rules], dtype=float)
        self._weights_list = self.weights.tolist()
        self._compile_inputs()
        self._compile_rules()
        self._outputs = [self._compile_output(k) for k in range(len(spec.outputs))]
        self._compile_single()

    # ---- compilation ----------------------------------------------------------------------------
    def _compile_inputs(self) -> None:
        self._set_offset: dict[tuple[str, str], int] = {}
        gauss_col, gauss_c, gauss_s, self._other_sets = [], [], [], []
        n = 0
        for col, var in enumerate(self.spec.inputs):
            for s in var.sets:
                self._set_offset[(var.name, s.name)] = n
                if s.mf == "gaussmf":
                    gauss_col.append(col)
                    gauss_s.append(s.params[0])
                    gauss_c.append(s.params[1])
                else:
                    self._other_sets.append((n, col, s.mf, tuple(s.params)))
                n += 1
        self._n_sets = n
        others = {o[0] for o in self._other_sets}
        self._gauss_idx = np.array([i for i in range(n) if i not in others], dtype=np.intp)
        self._gauss_col = np.array(gauss_col, dtype=np.intp)
        self._gauss_c = np.array(gauss_c, dtype=float)
        self._gauss_k = -0.5 / np.array(gauss_s, dtype=float) ** 2 if gauss_s else np.zeros(0)
        self._all_gauss = not self._other_sets

    def _compile_rules(self) -> None:
        # Extended membership row: [mu (S), 1 - mu (S), 1, 0]; AND rules pad with 1, OR rules with 0.
        n, width = self._n_sets, len(self.input_names)
        one, zero = 2 * n, 2 * n + 1
        idx = np.empty((len(self.parsed), width), dtype=np.intp)
        is_and = np.empty(len(self.parsed), dtype=bool)
        for r, rule in enumerate(self.parsed):
            is_and[r] = rule.connective == "and"
            row = [one if is_and[r] else zero] * width
            for j, c in enumerate(rule.antecedents):
                row[j] = self._set_offset[(c.variable, c.set)] + (n if c.negated else 0)
            idx[r] = row
        self._rule_idx, self._is_and = idx, is_and
        self._any_or = bool((~is_and).any())

    def _compile_output(self, k: int) -> _Output:
        var = self.spec.outputs[k]
        samples = np.linspace(var.universe[0], var.universe[1], self.spec.resolution)
        terms: dict[tuple[str, bool], list[int]] = {(s.name, False): [] for s in var.sets}
        for r, rule in enumerate(self.parsed):
            for c in rule.consequents:
                if c.variable == var.name:
                    terms.setdefault((c.set, c.negated), []).append(r)
        sets = {s.name: s for s in var.sets}
        curves = []
        for set_name, negated in terms:
            mu = evaluate(sets[set_name].mf, sets[set_name].params, samples)
            curves.append(1.0 - mu if negated else mu)
        term_rules = tuple(np.array(v, dtype=np.intp) for v in terms.values())
        if not any(len(t) for t in term_rules):
            raise RuleBaseError(f"output {var.name!r}: no rule concludes it")
        return _Output(var.name, samples, np.array(curves), term_rules, 0.5 * (samples[0] + samples[-1]))

    # ---- inputs ---------------------------------------------------------------------------------
    def _check_names(self, given: Mapping[str, Any]) -> None:
        missing = [n for n in self.input_names if n not in given]
        extra = [n for n in given if n not in self.ranges]
        if missing or extra:
            parts = []
            if missing:
                parts.append(f"missing input(s) {', '.join(missing)}")
            if extra:
                parts.append(f"unknown input(s) {', '.join(map(str, extra))}")
            raise ValueError(f"rule base {self.name!r}: {'; '.join(parts)} (inputs are {', '.join(self.input_names)})")

    def _checked(self, name: str, value: float, clamp: bool, clamped: list[str]) -> float:
        lo, hi = self.ranges[name]
        if lo <= value <= hi:
            return value
        if math.isnan(value):
            raise ValueError(f"input {name!r} is NaN")
        if not clamp:
            raise OutOfRangeError(name, value, (lo, hi))
        clamped.append(name)
        return lo if value < lo else hi

    # ---- single inference -----------------------------------------------------------------------
    def _memberships(self, x: np.ndarray) -> np.ndarray:
        """(..., n_inputs) -> (..., S) membership of every input set."""
        if self._all_gauss:
            d = x[..., self._gauss_col] - self._gauss_c
            return np.exp(d * d * self._gauss_k)
        mu = np.empty(x.shape[:-1] + (self._n_sets,))
        d = x[..., self._gauss_col] - self._gauss_c
        mu[..., self._gauss_idx] = np.exp(d * d * self._gauss_k)
        for i, col, mf, params in self._other_sets:
            mu[..., i] = evaluate(mf, params, x[..., col])
        return mu

    def _strengths(self, mu: np.ndarray) -> np.ndarray:
        """(..., S) memberships -> (..., R) antecedent degrees."""
        ext = np.concatenate([mu, 1.0 - mu, np.ones(mu.shape[:-1] + (1,)), np.zeros(mu.shape[:-1] + (1,))], axis=-1)
        picked = ext[..., self._rule_idx]
        s = picked.min(axis=-1)
        if self._any_or:
            s = np.where(self._is_and, s, picked.max(axis=-1))
        return s

    def _compile_single(self) -> None:
        """Plain-Python tables for one inference: at this size, list arithmetic beats numpy calls."""
        self._py_gauss = [(int(c), float(cc), float(k)) for c, cc, k in zip(self._gauss_col, self._gauss_c, self._gauss_k)]
        one, zero = 2 * self._n_sets, 2 * self._n_sets + 1
        self._py_rules = []
        for row, is_and in zip(self._rule_idx.tolist(), self._is_and.tolist()):
            used = [i for i in row if i not in (one, zero)]
            self._py_rules.append((itemgetter(*used) if len(used) > 1 else None, used[0], is_and))
        # Every output's term curves in one (O, T, N) block (zero curves pad the shorter outputs: they
        # never win the max), and (O, N, 2) [samples, ones] so one matmul gives moments and areas.
        t_max = max(len(o.term_rules) for o in self._outputs)
        self._term_getters = []
        for o in self._outputs:
            for t in o.term_rules:
                self._term_getters.append(itemgetter(*t) if len(t) > 1 else
                                          (lambda a, i=int(t[0]): (a[i],)) if len(t) else None)
            self._term_getters += [None] * (t_max - len(o.term_rules))
        n_out, n = len(self._outputs), self.spec.resolution
        self._stack_shape = (n_out, t_max, 1)
        self._stack_curves = np.zeros((n_out, t_max, n))
        self._stack_weights = np.ones((n_out, n, 2))
        for k, o in enumerate(self._outputs):
            self._stack_curves[k, :len(o.term_rules)] = o.curves
            self._stack_weights[k, :, 0] = o.samples
        self._texts = tuple(self.rule_texts)
        self._weights_tuple = tuple(self._weights_list)

    def infer(self, inputs: Mapping[str, float], *, clamp: bool = False, explain: bool = False) -> InferenceResult:
        """Infer every output for one input; raises OutOfRangeError outside a universe unless `clamp`."""
        if len(inputs) != len(self.input_names) or any(n not in inputs for n in self.input_names):
            self._check_names(inputs)
        clamped: list[str] = []
        try:
            values = [self._checked(n, float(inputs[n]), clamp, clamped) for n in self.input_names]
        except (TypeError, ValueError) as exc:
            if isinstance(exc, OutOfRangeError) or "NaN" in str(exc):
                raise
            bad = next(n for n in self.input_names if not _is_number(inputs[n]))
            raise ValueError(f"input {bad!r} must be a number, got {inputs[bad]!r}") from None
        if self._all_gauss:
            mu = [math.exp(k * (values[c] - cc) ** 2) for c, cc, k in self._py_gauss]
        else:
            mu = self._memberships(np.array(values)).tolist()
        ext = mu + [1.0 - m for m in mu]
        strengths = []
        for getter, first, is_and in self._py_rules:
            if getter is None:
                strengths.append(ext[first])
            else:
                strengths.append(min(getter(ext)) if is_and else max(getter(ext)))
        act = [s * w for s, w in zip(strengths, self._weights_list)]
        cuts = [max(g(act)) if g is not None else 0.0 for g in self._term_getters]
        agg = np.minimum(np.array(cuts).reshape(self._stack_shape), self._stack_curves).max(axis=1)  # (O, N)
        sums = (agg[:, None, :] @ self._stack_weights).tolist()  # (O, 1, 2): moment, area
        outputs = {o.name: (m / a if a > 0 else o.midpoint) for o, ((m, a),) in zip(self._outputs, sums)}
        aggregated = None
        if explain:
            aggregated = {o.name: {"universe": o.samples.tolist(), "membership": agg[k].tolist()}
                          for k, o in enumerate(self._outputs)}
        return InferenceResult(dict(zip(self.input_names, values)), outputs, strengths, clamped, aggregated,
                               self._texts, self._weights_tuple)

    # ---- batch inference ------------------------------------------------------------------------
    def _input_matrix(self, inputs: Mapping[str, Any], clamp: bool) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        self._check_names(inputs)
        cols = [np.asarray(inputs[n], dtype=float).reshape(-1) for n in self.input_names]
        lengths = {len(c) for c in cols}
        if len(lengths) != 1:
            raise ValueError(f"rule base {self.name!r}: input arrays differ in length: "
                             + ", ".join(f"{n}={len(c)}" for n, c in zip(self.input_names, cols)))
        x = np.column_stack(cols)
        flags: dict[str, np.ndarray] = {}
        for j, name in enumerate(self.input_names):
            lo, hi = self.ranges[name]
            col = x[:, j]
            if np.isnan(col).any():
                raise ValueError(f"input {name!r} has NaN at row {int(np.flatnonzero(np.isnan(col))[0])}")
            bad = (col < lo) | (col > hi)
            if bad.any():
                if not clamp:
                    row = int(np.flatnonzero(bad)[0])
                    raise OutOfRangeError(name, float(col[row]), (lo, hi))
                x[:, j] = np.clip(col, lo, hi)
            flags[name] = bad
        return x, flags

    def strengths_batch(self, inputs: Mapping[str, Any], *, clamp: bool = False) -> np.ndarray:
        """(n, R) antecedent degree of every rule for every row."""
        x, _ = self._input_matrix(inputs, clamp)
        return self._strengths(self._memberships(x))

    def cuts_batch(self, inputs: Mapping[str, Any], *, clamp: bool = False) -> dict[str, np.ndarray]:
        """Per output, the (n, T) cut level of each consequent term (its sets in order, then used NOT-sets)."""
        act = self.strengths_batch(inputs, clamp=clamp) * self.weights
        return {o.name: self._cuts(act, o) for o in self._outputs}

    @staticmethod
    def _cuts(act: np.ndarray, out: _Output) -> np.ndarray:
        cuts = np.zeros((act.shape[0], len(out.term_rules)))
        for t, rules in enumerate(out.term_rules):
            if len(rules):
                cuts[:, t] = act[:, rules].max(axis=1)
        return cuts

    def infer_batch(self, inputs: Mapping[str, Any], *, clamp: bool = False,
                    with_clamped: bool = False) -> dict[str, np.ndarray]:
        """Vectorized inference: input name -> array (n,) in, output name -> array (n,) out.

        With `with_clamped=True` (and clamp=True) the dict also holds `clamped_<input>` boolean arrays."""
        x, flags = self._input_matrix(inputs, clamp)
        n = x.shape[0]
        result = {o.name: np.empty(n) for o in self._outputs}
        for start in range(0, n, BATCH_CHUNK):
            block = x[start:start + BATCH_CHUNK]
            act = self._strengths(self._memberships(block)) * self.weights
            for out in self._outputs:
                cuts = self._cuts(act, out)
                agg = np.minimum(cuts[:, :, None], out.curves[None]).max(axis=1)
                total = agg.sum(axis=1)
                moment = agg @ out.samples
                with np.errstate(invalid="ignore", divide="ignore"):
                    result[out.name][start:start + len(block)] = np.where(total > 0, moment / total, out.midpoint)
        if with_clamped:
            result.update({f"clamped_{k}": v for k, v in flags.items()})
        return result

    def __repr__(self) -> str:
        return (f"RuleBase({self.name!r}, inputs={self.input_names}, outputs={self.output_names}, "
                f"rules={len(self.parsed)})")
