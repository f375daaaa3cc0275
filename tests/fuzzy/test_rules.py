"""Rules written as text."""
import pytest

from fuzzy.errors import RuleSyntaxError
from fuzzy.rules import Clause, format_rule, parse_rule

INPUTS = {"length": ["very_short", "short", "medium", "long", "very_long"],
          "diameter": ["very_small", "small", "medium", "large", "very_large"],
          "clearance": ["very_small", "small", "medium", "large", "very_large"]}
OUTPUTS = {"insertion_force": ["very_small", "small", "medium", "large", "very_large"],
           "dither_amplitude": ["very_small", "small", "medium", "large", "very_large"]}


def test_the_papers_rules_parse_verbatim_with_spaces_and_quotes():
    r = parse_rule('if clearance is "very small" then dither amplitude is "very large"', INPUTS, OUTPUTS)
    assert r.antecedents == (Clause("clearance", "very_small"),)
    assert r.consequents == (Clause("dither_amplitude", "very_large"),)
    r = parse_rule("if diameter is small and length is long then dither_amplitude is medium", INPUTS, OUTPUTS)
    assert r.connective == "and" and [c.variable for c in r.antecedents] == ["diameter", "length"]
    assert format_rule(r) == "if diameter is small and length is long then dither_amplitude is medium"


def test_not_or_and_several_consequents():
    r = parse_rule("IF length is NOT very_short or clearance is large THEN insertion_force is small "
                   "and dither_amplitude is not medium", INPUTS, OUTPUTS)
    assert r.connective == "or"
    assert r.antecedents[0] == Clause("length", "very_short", True)
    assert r.consequents[1] == Clause("dither_amplitude", "medium", True)
    assert parse_rule(format_rule(r), INPUTS, OUTPUTS) == r


@pytest.mark.parametrize("text,match", [
    ("if width is small then insertion_force is large", "unknown input variable 'width'"),
    ("if diameter is tiny then insertion_force is large", "has no set 'tiny'"),
    ("if diameter is small and length is long or clearance is small then insertion_force is large", "mixes"),
    ("if diameter is small and diameter is large then insertion_force is large", "appears twice"),
    ("diameter is small so insertion_force is large", "expected 'if ... then ...'"),
    ("if diameter small then insertion_force is large", "cannot read input clause"),
    ("if diameter is small then force is large", "unknown output variable 'force'"),
    ("if diameter is small then insertion_force is large or dither_amplitude is small", "joined by 'and'"),
])
def test_errors_name_what_is_wrong(text, match):
    with pytest.raises(RuleSyntaxError, match=match):
        parse_rule(text, INPUTS, OUTPUTS)
