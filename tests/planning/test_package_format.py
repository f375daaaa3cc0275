"""Package format 1.1: which part carries the hole, the travel, and the migration of 1.0 documents."""
from __future__ import annotations

import json

import pytest
from pydantic import ValidationError

from assembly_service.package import SCHEMA_VERSION
from assembly_service.package.loader import validate_document
from assembly_service.package.migration import migrate
from assembly_service.package.models import AssemblyPackage


def _as_1_0(doc: dict) -> dict:
    """The document as a 1.0 exporter wrote it: no hole_on, no travel."""
    old = json.loads(json.dumps(doc))
    old["schema_version"] = "1.0"
    for t in old["tasks"]:
        t.pop("hole_on", None)
        t["parameters"].pop("travel", None)
    return old


def test_a_1_0_package_loads_as_1_1_with_its_holes_on_the_fixed_parts(compressor_dir):
    current = json.loads((compressor_dir / "assembly.json").read_text())
    old = _as_1_0(current)
    snapshot = json.dumps(old, sort_keys=True)
    pkg = validate_document(old)
    assert SCHEMA_VERSION == "1.1" and pkg.schema_version == "1.1"
    assert [t.hole_on for t in pkg.tasks] == ["fixed", "fixed", "fixed"]
    assert json.dumps(old, sort_keys=True) == snapshot  # the caller's document is not modified
    assert migrate(old)["tasks"][0]["hole_on"] == "fixed"
    # the migrated 1.0 document and the 1.1 export describe the same assembly, apart from the travel
    again = AssemblyPackage.model_validate(current)
    for a, b in zip(pkg.tasks, again.tasks):
        assert a.model_dump(exclude={"parameters"}) == b.model_dump(exclude={"parameters"})


def test_an_unknown_version_is_not_migrated_and_names_the_field(compressor_dir):
    doc = json.loads((compressor_dir / "assembly.json").read_text())
    doc["schema_version"] = "0.9"
    assert migrate(doc) == doc
    with pytest.raises(ValidationError, match="schema_version"):
        AssemblyPackage.model_validate(doc)


def test_a_place_task_cannot_carry_a_hole_on_its_moving_part(compressor_dir):
    doc = json.loads((compressor_dir / "assembly.json").read_text())
    place = next(t for t in doc["tasks"] if t["type"] == "place")
    place["hole_on"] = "moving"
    with pytest.raises(ValidationError, match="a place task has no hole; hole_on must be 'fixed'"):
        AssemblyPackage.model_validate(doc)
    place["hole_on"] = "inside"
    with pytest.raises(ValidationError, match="hole_on"):
        AssemblyPackage.model_validate(doc)


def test_hole_on_must_agree_with_the_frames_primitives(compressor_dir):
    from assembly_service.package.errors import PackageError

    doc = json.loads((compressor_dir / "assembly.json").read_text())
    doc["tasks"][0]["hole_on"] = "moving"  # the small rotor's body is a peg, the housing's bore a hole
    with pytest.raises(PackageError) as info:
        validate_document(doc)
    got = {(e.pointer, e.detail) for e in info.value.errors}
    assert got == {
        ("/tasks/0/moving_frame", "task 'insert_littlerotor': moving_frame 'small_rotor_body' is a peg, but hole_on is "
                                  "'moving'"),
        ("/tasks/0/fixed_frame", "task 'insert_littlerotor': fixed_frame 'housing_small_bore' is a hole, but hole_on is "
                                 "'moving'")}
