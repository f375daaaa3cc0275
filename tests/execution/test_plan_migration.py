"""Plans of schema 1.0 (atomic `steps`, no machines) still load: each entry's machine is bound from its own
application and process parameters."""
from __future__ import annotations

import json

import pytest
from pydantic import ValidationError

from assembly_service.planning.plan import Plan, load_plan


def test_a_1_0_plan_is_migrated_to_the_same_machines(compressor_planned):
    plan = compressor_planned[1]
    old = json.loads(plan.model_dump_json())
    old["schema_version"] = "1.0"
    for e in old["entries"]:
        del e["composed_skill"], e["tool_change_skill"]
        e["steps"] = [{"skill": "open_gripper", "kind": "atomic", "purpose": "open", "parameters": {}}]
    with pytest.raises(ValidationError):
        Plan.model_validate(old)  # as it is, a 1.0 document is not a 1.1 plan
    migrated = load_plan(old)
    assert migrated.schema_version == "1.2"
    assert [e.composed_skill for e in migrated.entries] == [e.composed_skill for e in plan.entries]


def test_a_1_1_plan_loads_as_1_2_and_keeps_the_machines_it_was_bound_with(compressor_planned):
    """1.1 had no clearance depths: its machines (without the clearance move) run as they were bound."""
    plan = compressor_planned[1]
    old = json.loads(plan.model_dump_json())
    old["schema_version"] = "1.1"
    for e in old["entries"]:
        del e["application_parameters"]["clearance_depth"]
    with pytest.raises(ValidationError):
        Plan.model_validate(old)
    migrated = load_plan(old)
    assert migrated.schema_version == "1.2"
    assert [e.application_parameters.clearance_depth for e in migrated.entries] == [None] * len(plan.entries)
    assert [e.composed_skill for e in migrated.entries] == [e.composed_skill for e in plan.entries]
