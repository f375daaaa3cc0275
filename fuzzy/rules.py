"""Rules as text: `if diameter is small and length is long then dither_amplitude is medium`.

Names match case-insensitively, quotes are ignored and a space may stand for an underscore, so the
paper's rules can be written verbatim (`if clearance is "very small" then dither amplitude is ...`).
"""
from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

from fuzzy.errors import RuleSyntaxError

Connective = Literal["and", "or"]
_CLAUSE = re.compile(r"^(?P<var>.+?)\s+is\s+(?P<neg>not\s+)?(?P<set>.+)$", re.IGNORECASE)
_CONNECTIVE = re.compile(r"\s+(and|or)\s+", re.IGNORECASE)


@dataclass(frozen=True, slots=True)
class Clause:
    """`variable is [not] set`, with the variable's and set's canonical names."""

    variable: str
    set: str
    negated: bool = False


@dataclass(frozen=True, slots=True)
class ParsedRule:
    antecedents: tuple[Clause, ...]
    connective: Connective
    consequents: tuple[Clause, ...]


def _key(name: str) -> str:
    return re.sub(r"[\s_]+", "_", name.strip().strip("'\"").strip().lower())


def _clause(text: str, variables: Mapping[str, Sequence[str]], role: str, rule: str) -> Clause:
    m = _CLAUSE.match(text.strip())
    if not m:
        raise RuleSyntaxError(f"rule {rule!r}: cannot read {role} clause {text.strip()!r}; expected 'VARIABLE is [not] SET'")
    by_key = {_key(v): v for v in variables}
    var = by_key.get(_key(m["var"]))
    if var is None:
        raise RuleSyntaxError(
            f"rule {rule!r}: unknown {role} variable {m['var'].strip()!r}; known: {', '.join(variables)}")
    sets = {_key(s): s for s in variables[var]}
    fset = sets.get(_key(m["set"]))
    if fset is None:
        raise RuleSyntaxError(
            f"rule {rule!r}: variable {var!r} has no set {m['set'].strip()!r}; its sets: {', '.join(variables[var])}")
    return Clause(var, fset, bool(m["neg"]))


def parse_rule(text: str, inputs: Mapping[str, Sequence[str]], outputs: Mapping[str, Sequence[str]]) -> ParsedRule:
    """Parse one rule against the input and output variables (name -> set names)."""
    body = " ".join(text.split())
    m = re.match(r"^if\s+(?P<if>.+?)\s+then\s+(?P<then>.+)$", body, re.IGNORECASE)
    if not m:
        raise RuleSyntaxError(f"rule {text!r}: expected 'if ... then ...'")
    parts = _CONNECTIVE.split(m["if"])
    clauses, connectives = parts[0::2], {c.lower() for c in parts[1::2]}
    if len(connectives) > 1:
        raise RuleSyntaxError(f"rule {text!r}: mixes 'and' with 'or'; a rule uses one connective (as in MATLAB)")
    antecedents = tuple(_clause(c, inputs, "input", text) for c in clauses)
    then_parts = _CONNECTIVE.split(m["then"])
    if any(c.lower() == "or" for c in then_parts[1::2]):
        raise RuleSyntaxError(f"rule {text!r}: consequents are joined by 'and' only")
    consequents = tuple(_clause(c, outputs, "output", text) for c in then_parts[0::2])
    for role, group in (("input", antecedents), ("output", consequents)):
        seen = [c.variable for c in group]
        dup = {v for v in seen if seen.count(v) > 1}
        if dup:
            raise RuleSyntaxError(f"rule {text!r}: {role} {sorted(dup)[0]!r} appears twice; one clause per variable")
    return ParsedRule(antecedents, next(iter(connectives), "and"), consequents)  # type: ignore[arg-type]


def format_rule(rule: ParsedRule) -> str:
    """Canonical text of a parsed rule."""
    def clause(c: Clause) -> str:
        return f"{c.variable} is {'not ' if c.negated else ''}{c.set}"

    joiner = f" {rule.connective} "
    return f"if {joiner.join(map(clause, rule.antecedents))} then {' and '.join(map(clause, rule.consequents))}"
