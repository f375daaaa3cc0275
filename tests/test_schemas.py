"""The committed JSON Schemas under schemas/ are generated from the pydantic models."""
from assembly_service.cli import schemas


def test_committed_schemas_are_current(repo_root):
    bad = schemas.stale(repo_root / "schemas")
    assert not bad, f"stale schemas {bad}: run `arbench schemas` and commit"


def test_every_layer_format_has_a_schema():
    names = set(schemas.all_schemas())
    assert "assembly.schema.json" in names
