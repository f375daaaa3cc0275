"""Mamdani fuzzy inference for process parameters. Imports nothing of the project."""
from fuzzy.engine import InferenceResult, RuleBase, RuleFiring
from fuzzy.errors import FuzzyError, OutOfRangeError, RuleBaseError, RuleSyntaxError
from fuzzy.io import dump_yaml, insertion_rulebase, load_rulebase, load_spec, save_spec
from fuzzy.spec import RuleBaseSpec

__all__ = [
    "FuzzyError", "InferenceResult", "OutOfRangeError", "RuleBase", "RuleBaseError", "RuleBaseSpec",
    "RuleFiring", "RuleSyntaxError", "dump_yaml", "insertion_rulebase", "load_rulebase", "load_spec",
    "save_spec",
]
