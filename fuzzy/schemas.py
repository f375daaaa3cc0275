"""The formats this layer defines, for `arbench schemas` (schemas/<name>)."""
from fuzzy.spec import RuleBaseSpec

SCHEMAS = {"rulebase.schema.json": RuleBaseSpec}
