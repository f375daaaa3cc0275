"""Every float of the package format refuses NaN, +-Inf and 1e400, found by walking the generated JSON Schema."""
from __future__ import annotations

import copy
import io
import json
import zipfile
from pathlib import Path
from typing import Any, Iterator

import pytest

from assembly_service.package.errors import PackageError
from assembly_service.package.loader import parse_document, validate_document
from tests.service.packages import stack_package, upload

SCHEMA = Path(__file__).resolve().parents[2] / "schemas" / "assembly.schema.json"
BAD_NUMBERS = ["NaN", "Infinity", "-Infinity", "1e400"]  # as JSON text: Python's json reads all four


def _resolve(schema: dict[str, Any], node: dict[str, Any]) -> tuple[str | None, dict[str, Any]]:
    ref = node.get("$ref")
    if ref is None:
        return None, node
    name = ref.rsplit("/", 1)[-1]
    return name, schema["$defs"][name]


def _has_number(schema: dict[str, Any], node: dict[str, Any]) -> bool:
    """The node is a number, or an array (of arrays...) of numbers, or one of those or null."""
    if node.get("type") == "number":
        return True
    if "items" in node and "$ref" not in node["items"]:
        return _has_number(schema, node["items"])
    return any(_has_number(schema, b) for b in node.get("anyOf", []) if "$ref" not in b)


def float_fields(schema: dict[str, Any]) -> set[tuple[str, str]]:
    """(model, property) for every property of every model in the schema that holds floats."""
    models = {**schema["$defs"], schema["title"]: schema}
    return {(name, prop) for name, model in models.items() for prop, node in model.get("properties", {}).items()
            if _has_number(schema, node)}


def float_locations(schema: dict[str, Any], node: dict[str, Any], doc: Any, pointer: str = "",
                    model: str | None = None, prop: str | None = None) -> Iterator[tuple[str, tuple[str, str]]]:
    """(JSON pointer into `doc`, (model, property)) for every float `doc` holds, following the schema."""
    name, node = _resolve(schema, node)
    if name is not None:
        model, prop = name, None
    if node.get("type") == "number" and isinstance(doc, (int, float)) and not isinstance(doc, bool):
        yield pointer, (model, prop)
        return
    for branch in node.get("anyOf", []) + node.get("oneOf", []):
        _, resolved = _resolve(schema, branch)
        if isinstance(doc, dict) and resolved.get("type") == "object":
            tag = resolved.get("properties", {}).get("type", {}).get("const")
            if tag is not None and doc.get("type") != tag:
                continue
        elif resolved.get("type") == "object" or doc is None:
            continue
        yield from float_locations(schema, branch, doc, pointer, model, prop)
        return
    if isinstance(doc, dict) and "properties" in node:
        for key, child in node["properties"].items():
            if key in doc:
                yield from float_locations(schema, child, doc[key], f"{pointer}/{key}", model, key)
    elif isinstance(doc, list) and "items" in node:
        for i, item in enumerate(doc):
            yield from float_locations(schema, node["items"], item, f"{pointer}/{i}", model, prop)


def full_document() -> dict[str, Any]:
    """The stack package with every optional float filled in (a screw task too), so each float field occurs."""
    doc = stack_package().doc
    doc["tessellation"]["smallest_clearance"] = 1e-4
    peg = next(p for p in doc["parts"] if p["name"] == "peg")
    peg.update(material={"name": "steel", "density": 7800.0}, mass=0.018,
               inertia=[[1e-6, 0.0, 0.0], [0.0, 1e-6, 0.0], [0.0, 0.0, 1e-7]])
    hole = next(f for f in doc["frames"] if f["name"] == "base_hole")
    hole["primitive"] = {"type": "cylinder", "center": [0.0, 0.0, 0.0], "axis": [0.0, 0.0, 1.0],
                         "normal": [0.0, 0.0, 1.0], "radius": 0.005, "radii": [0.005, 0.005], "half_angle": 0.1,
                         "area": 1e-4, "length": 0.01, "extent": 0.01, "hole": True}
    next(t for t in doc["tasks"] if t["name"] == "insert_peg")["parameters"].update(hole_chamfer=0.0005, travel=0.001)
    place_cap = next(t for t in doc["tasks"] if t["name"] == "place_cap")
    place_cap["parameters"]["lateral_clearance"] = 1e-4
    doc["tasks"].append({**copy.deepcopy(next(t for t in doc["tasks"] if t["name"] == "insert_peg")),
                         "name": "screw_peg", "type": "screw",
                         "parameters": {"type": "screw", "nominal_diameter": 0.01, "pitch": 0.0015,
                                        "engagement_length": 0.001, "travel": 0.001}})
    return doc


def _with_text(doc: dict[str, Any], pointer: str, text: str) -> bytes:
    marker = "__bad_number__"
    target = json.loads(json.dumps(doc))  # not deepcopy: that keeps lists the builder shares between fields
    *path, last = [int(p) if p.isdigit() else p for p in pointer.strip("/").split("/")]
    node = target
    for p in path:
        node = node[p]
    node[last] = marker
    return json.dumps(target).replace(f'"{marker}"', text).encode()


def test_the_walk_covers_every_float_field_of_the_schema():
    schema = json.loads(SCHEMA.read_text())
    fields = float_fields(schema)
    assert ("FramedPose", "xyz") in fields and ("Task", "assembly_direction") in fields and ("Part", "inertia") in fields
    doc = full_document()
    validate_document(doc)  # the full document itself is valid
    covered = {field for _, field in float_locations(schema, schema, doc)}
    assert covered == fields, f"floats of the schema the full document does not hold: {sorted(fields - covered)}"


def test_every_float_refuses_nan_inf_and_1e400():
    schema = json.loads(SCHEMA.read_text())
    doc = full_document()
    locations = sorted(set(p for p, _ in float_locations(schema, schema, doc)))
    assert len(locations) > 100
    accepted = []
    for pointer in locations:
        for text in BAD_NUMBERS:
            try:
                validate_document(parse_document(_with_text(doc, pointer, text)))
            except PackageError as exc:
                assert exc.status == 422 and exc.slug == "schema-validation", (pointer, text, exc.detail)
                assert pointer in {e.pointer for e in exc.errors}, (pointer, text, [e.pointer for e in exc.errors])
            else:
                accepted.append((pointer, text))
    assert not accepted, f"non-finite numbers accepted: {accepted[:10]}"


@pytest.mark.parametrize("pointer", ["/parts/0/center_of_mass/1", "/tasks/2/assembly_direction/0",
                                     "/parts/1/bounding_box/max/2"])
def test_non_finite_upload_is_a_422_and_nothing_is_stored(client, pointer):
    pkg = stack_package()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("assembly.json", _with_text(pkg.doc, pointer, "NaN"))
        for path, data in pkg.meshes.items():
            zf.writestr(path, data)
    resp = client.post("/v1/assemblies", content=buf.getvalue(), headers={"content-type": "application/zip"})
    assert resp.status_code == 422, resp.text
    assert resp.json()["errors"][0]["pointer"] == pointer
    assert client.get("/v1/assemblies").json()["total"] == 0
    assert upload(client, pkg).status_code == 201
