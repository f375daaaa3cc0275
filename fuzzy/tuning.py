"""Tuning a rule base from trials: bounded least squares on set centres and widths (and rule weights).

Sets keep their order: a variable's centres are parametrized as its first centre plus positive gaps,
so the optimizer can move the sets but never swap them. Only gaussmf sets are tuned; others stay.
"""
from __future__ import annotations

import csv
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from fuzzy.engine import RuleBase
from fuzzy.errors import OutOfRangeError, RuleBaseError
from fuzzy.spec import RuleBaseSpec

_TRUE = {"1", "true", "yes", "y", "ok", "success", "t"}
_FALSE = {"0", "false", "no", "n", "fail", "failure", "f"}


@dataclass(frozen=True)
class FitReport:
    """Error of each output before and after fitting (RMS, in the output's unit)."""

    n_trials: int
    n_parameters: int
    rmse_before: dict[str, float]
    rmse_after: dict[str, float]
    max_abs_error_before: dict[str, float]
    max_abs_error_after: dict[str, float]
    evaluations: int
    converged: bool
    message: str

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def read_trials(path: str | os.PathLike, spec: RuleBaseSpec) -> dict[str, np.ndarray]:
    """Read a trials CSV: a column per input and per output, and optionally `success` (failed rows dropped)."""
    path = Path(path)
    needed = [v.name for v in spec.inputs + spec.outputs]
    with path.open(newline="") as fh:
        reader = csv.DictReader(fh)
        header = [h.strip() for h in reader.fieldnames or []]
        missing = [n for n in needed if n not in header]
        if missing:
            raise RuleBaseError(f"{path}: missing column(s) {', '.join(missing)} (have {', '.join(header)})")
        rows: list[list[float]] = []
        for lineno, raw in enumerate(reader, start=2):
            row = {k.strip(): (v or "").strip() for k, v in raw.items() if k is not None}
            if "success" in row:
                ok = row["success"].lower()
                if ok not in _TRUE | _FALSE:
                    raise RuleBaseError(f"{path}:{lineno}: success must be true/false, got {row['success']!r}")
                if ok in _FALSE:
                    continue
            try:
                rows.append([float(row[n]) for n in needed])
            except ValueError:
                bad = next(n for n in needed if not _is_float(row[n]))
                raise RuleBaseError(f"{path}:{lineno}: column {bad!r} is not a number: {row[bad]!r}") from None
    if not rows:
        raise RuleBaseError(f"{path}: no successful trials")
    data = np.array(rows)
    return {n: data[:, j] for j, n in enumerate(needed)}


def _is_float(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


@dataclass(frozen=True)
class _Block:
    """The tunable gaussian sets of one variable, in centre order."""

    var_index: int  # into inputs + outputs
    set_indices: tuple[int, ...]  # sorted by centre
    lo: float
    span: float


class _Parametrization:
    def __init__(self, spec: RuleBaseSpec, variables: Sequence[str], widths: bool, weights: bool):
        self.spec, self.widths, self.weights = spec, widths, weights
        allvars = spec.inputs + spec.outputs
        known = [v.name for v in allvars]
        unknown = [v for v in variables if v not in known]
        if unknown:
            raise RuleBaseError(f"cannot tune unknown variable(s) {', '.join(unknown)}; known: {', '.join(known)}")
        self.blocks: list[_Block] = []
        for i, v in enumerate(allvars):
            if v.name not in variables:
                continue
            idx = [j for j, s in enumerate(v.sets) if s.mf == "gaussmf"]
            idx.sort(key=lambda j: v.sets[j].params[1])
            if idx:
                self.blocks.append(_Block(i, tuple(idx), v.universe[0], v.universe[1] - v.universe[0]))

    def encode(self, spec: RuleBaseSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Parameters (in universe-span units), lower and upper bounds."""
        allvars = spec.inputs + spec.outputs
        rows: list[tuple[float, float, float]] = []  # (value, lower bound, upper bound)
        for b in self.blocks:
            sets = allvars[b.var_index].sets
            centres = [(sets[j].params[1] - b.lo) / b.span for j in b.set_indices]
            rows.append((centres[0], -1.0, 2.0))
            rows += [(max(g, 2e-3), 1e-3, 1.5) for g in np.diff(centres)]  # positive gaps keep the order
            if self.widths:
                rows += [(sets[j].params[0] / b.span, 5e-3, 1.0) for j in b.set_indices]
        if self.weights:
            rows += [(r.weight, 0.0, 1.0) for r in spec.rules]
        x_arr, lo_arr, hi_arr = (np.array(c, dtype=float) for c in zip(*rows)) if rows else (np.zeros(0),) * 3
        return np.clip(x_arr, lo_arr + 1e-9, hi_arr - 1e-9), lo_arr, hi_arr

    def decode(self, x: np.ndarray) -> RuleBaseSpec:
        data = self.spec.model_dump()
        allvars = data["inputs"] + data["outputs"]
        k = 0
        for b in self.blocks:
            sets = allvars[b.var_index]["sets"]
            n = len(b.set_indices)
            centres = np.cumsum(x[k:k + n])
            k += n
            for j, c in zip(b.set_indices, centres):
                sets[j]["params"][1] = float(b.lo + c * b.span)
            if self.widths:
                for j in b.set_indices:
                    sets[j]["params"][0] = float(x[k] * b.span)
                    k += 1
        if self.weights:
            for r in data["rules"]:
                r["weight"] = float(x[k])
                k += 1
        return RuleBaseSpec.model_validate(data)


def _round_spec(spec: RuleBaseSpec, digits: int) -> RuleBaseSpec:
    """Round tuned numbers to `digits` significant digits, so the file stays readable."""
    def r(v: float) -> float:
        return float(f"{v:.{digits}g}")

    data = spec.model_dump()
    for var in data["inputs"] + data["outputs"]:
        for s in var["sets"]:
            s["params"] = [r(p) for p in s["params"]]
    for rule in data["rules"]:
        rule["weight"] = min(1.0, max(0.0, r(rule["weight"])))
    return RuleBaseSpec.model_validate(data)


def _errors(spec: RuleBaseSpec, trials: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    rb = RuleBase(spec)
    pred = rb.infer_batch({n: trials[n] for n in rb.input_names})
    return {n: pred[n] - trials[n] for n in rb.output_names}


def fit(spec: RuleBaseSpec, trials: Mapping[str, np.ndarray], *, variables: Sequence[str] | None = None,
        widths: bool = True, weights: bool = False, regularization: float = 0.0,
        digits: int | None = 4, max_evaluations: int = 2000,
        tolerance: float = 1e-10) -> tuple[RuleBaseSpec, FitReport]:
    """Fit the sets of `variables` (default: all) to trials; return the tuned spec and a report.

    `regularization` pulls the parameters towards their start (useful with few trials); `digits`
    rounds the tuned numbers (None keeps full precision)."""
    rb0 = RuleBase(spec)
    n = len(np.asarray(trials[rb0.input_names[0]]))
    for name in rb0.input_names:
        lo, hi = rb0.ranges[name]
        col = np.asarray(trials[name], dtype=float)
        if ((col < lo) | (col > hi)).any():
            bad = float(col[(col < lo) | (col > hi)][0])
            raise OutOfRangeError(name, bad, (lo, hi))
    par = _Parametrization(spec, list(variables) if variables is not None else
                           [v.name for v in spec.inputs + spec.outputs], widths, weights)
    x0, lo, hi = par.encode(spec)
    if len(x0) == 0:
        raise RuleBaseError("nothing to tune: no gaussmf sets in the chosen variables")
    scales = np.array([v.universe[1] - v.universe[0] for v in spec.outputs])
    targets = [np.asarray(trials[v.name], dtype=float) for v in spec.outputs]
    reg = np.sqrt(regularization)

    def residuals(x: np.ndarray) -> np.ndarray:
        try:
            errs = _errors(par.decode(x), trials)
        except ValueError:  # a decoded set became invalid (cannot happen within bounds; be safe)
            return np.full(n * len(targets) + (len(x) if reg else 0), 1e3)
        r = np.concatenate([errs[v.name] / s for v, s in zip(spec.outputs, scales)])
        return np.concatenate([r, reg * (x - x0)]) if reg else r

    sol = least_squares(residuals, x0, bounds=(lo, hi), x_scale="jac", max_nfev=max_evaluations,
                        ftol=tolerance, xtol=tolerance, gtol=tolerance)
    tuned = par.decode(sol.x)
    if digits is not None:
        tuned = _round_spec(tuned, digits)
    before, after = _errors(spec, trials), _errors(tuned, trials)
    rms = lambda e: {k: float(np.sqrt(np.mean(v ** 2))) for k, v in e.items()}  # noqa: E731
    mx = lambda e: {k: float(np.max(np.abs(v))) for k, v in e.items()}  # noqa: E731
    report = FitReport(n, len(x0), rms(before), rms(after), mx(before), mx(after), int(sol.nfev),
                       bool(sol.success), str(sol.message))
    return tuned, report
