"""The rule-base format (YAML on disk): variables with units, universes and sets, and rules as text."""
from __future__ import annotations

import re
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from fuzzy.membership import MF_ARITY, peak
from fuzzy.rules import ParsedRule, parse_rule

NAME = r"^[A-Za-z][A-Za-z0-9_]*$"
_RESERVED = {"if", "then", "is", "not", "and", "or"}


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class FuzzySet(_Strict):
    """One linguistic term; `params` in MATLAB's order (gaussmf: [sigma, c])."""

    name: str = Field(pattern=NAME)
    mf: Literal["gaussmf", "gauss2mf", "trimf", "trapmf"] = "gaussmf"
    params: list[float]

    @model_validator(mode="after")
    def _check_params(self) -> "FuzzySet":
        n = MF_ARITY[self.mf]
        p = self.params
        if len(p) != n:
            raise ValueError(f"set {self.name!r}: {self.mf} takes {n} params, got {len(p)}")
        if self.mf == "gaussmf" and p[0] <= 0:
            raise ValueError(f"set {self.name!r}: gaussmf sigma must be > 0, got {p[0]}")
        if self.mf == "gauss2mf" and (p[0] <= 0 or p[2] <= 0):
            raise ValueError(f"set {self.name!r}: gauss2mf sigmas must be > 0, got {p[0]}, {p[2]}")
        if self.mf in ("trimf", "trapmf") and any(a > b for a, b in zip(p, p[1:])):
            raise ValueError(f"set {self.name!r}: {self.mf} params must be non-decreasing, got {p}")
        return self

    @property
    def position(self) -> float:
        return peak(self.mf, self.params)


class Variable(_Strict):
    """An input or output: its unit, its universe [lo, hi] and its sets (in order)."""

    name: str = Field(pattern=NAME)
    unit: str = ""
    universe: tuple[float, float]
    sets: list[FuzzySet] = Field(min_length=1)
    description: str | None = None

    @model_validator(mode="after")
    def _check(self) -> "Variable":
        lo, hi = self.universe
        if not lo < hi:
            raise ValueError(f"variable {self.name!r}: universe [{lo}, {hi}] must have lo < hi")
        names = [s.name for s in self.sets]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"variable {self.name!r}: set {sorted(dup)[0]!r} is defined twice")
        for s in self.sets:
            if s.name.lower() in _RESERVED:
                raise ValueError(f"variable {self.name!r}: set name {s.name!r} is a rule keyword")
        return self

    @property
    def set_names(self) -> list[str]:
        return [s.name for s in self.sets]


class Rule(_Strict):
    """A rule as written, its weight, and why it is there (`reason`) or where it comes from (`source`)."""

    rule: str = Field(min_length=1)
    weight: float = Field(1.0, ge=0.0, le=1.0)
    reason: str | None = None
    source: str | None = None


class RuleBaseSpec(_Strict):
    """A Mamdani rule base with MATLAB's defaults: AND=min, OR=max, min implication, max aggregation,
    centroid over `resolution` evenly spaced points of each output universe."""

    schema_version: Literal[1] = 1
    name: str = Field(pattern=NAME)
    description: str = ""
    and_method: Literal["min"] = "min"
    or_method: Literal["max"] = "max"
    implication: Literal["min"] = "min"
    aggregation: Literal["max"] = "max"
    defuzzification: Literal["centroid"] = "centroid"
    resolution: int = Field(101, ge=2, le=100_001)
    inputs: list[Variable] = Field(min_length=1)
    outputs: list[Variable] = Field(min_length=1)
    rules: list[Rule] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> "RuleBaseSpec":
        names = [v.name for v in self.inputs + self.outputs]
        dup = {n for n in names if names.count(n) > 1}
        if dup:
            raise ValueError(f"variable {sorted(dup)[0]!r} is defined twice")
        for v in self.inputs + self.outputs:
            if v.name.lower() in _RESERVED:
                raise ValueError(f"variable name {v.name!r} is a rule keyword")
        for i, r in enumerate(self.rules):
            try:
                self.parse(r)
            except ValueError as exc:
                raise ValueError(f"rules[{i}]: {exc}") from None
        return self

    def parse(self, rule: Rule) -> ParsedRule:
        return parse_rule(rule.rule, {v.name: v.set_names for v in self.inputs},
                          {v.name: v.set_names for v in self.outputs})

    def variable(self, name: str) -> Variable:
        for v in self.inputs + self.outputs:
            if v.name == name:
                return v
        raise KeyError(name)


def slug(text: str) -> str:
    """A valid rule-base/variable name from free text (for .fis import)."""
    s = re.sub(r"[^A-Za-z0-9_]+", "_", text.strip()).strip("_")
    return s if re.match(NAME, s or "") else f"v_{s}" if s else "unnamed"
