"""Errors raised by the fuzzy package."""
from __future__ import annotations


class FuzzyError(Exception):
    """Base class of every error this package raises on purpose."""


class RuleBaseError(FuzzyError, ValueError):
    """A rule base (YAML, .fis or model) is malformed; the message names the element at fault."""


class RuleSyntaxError(RuleBaseError):
    """A rule's text cannot be parsed against the rule base's variables and sets."""


class OutOfRangeError(FuzzyError, ValueError):
    """An input lies outside its variable's universe: the method does not extrapolate."""

    def __init__(self, variable: str, value: float, range: tuple[float, float]):  # noqa: A002 (the API's name)
        self.variable = variable
        self.value = value
        self.range = (float(range[0]), float(range[1]))
        super().__init__(
            f"input {variable!r} = {value!r} is outside its universe "
            f"[{self.range[0]:g}, {self.range[1]:g}] (clamp=True, or --clamp on the CLI, clamps it)"
        )
