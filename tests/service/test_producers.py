"""Packages from producers other than the workbench: optional provenance, chord error, names, units, winding."""
from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from assembly_service.package.scale import estimate_chord_error, likely_unit
from tests.service.packages import stack_package, stl, upload


def _problem(resp, status: int, slug: str) -> dict:
    assert resp.status_code == status, resp.text
    body = resp.json()
    assert body["type"].endswith("/" + slug), body
    return body


def test_provenance_is_optional_and_the_chord_error_is_estimated(client):
    pkg = stack_package(name="from_a_script")
    pkg.doc["source"] = {"exporter": "a STEP converter 2.1"}
    del pkg.doc["tessellation"]
    resp = upload(client, pkg)
    assert resp.status_code == 201, resp.text
    body = resp.json()
    tess = body["package"]["tessellation"]
    assert tess["derived"] is True
    # The only curved part is the peg: a 32-sided cylinder of radius 5 mm, chord error r (1 - cos(pi/32)).
    assert tess["linear_deflection"] == pytest.approx(0.005 * (1 - math.cos(math.pi / 32)), rel=0.05)
    assert any("estimated from the meshes" in w for w in body["warnings"])
    assert client.get(body["links"]["precedence_graph"]).status_code == 200
    given = upload(client, stack_package(name="from_the_workbench")).json()
    assert given["warnings"] == [] and given["package"]["tessellation"]["derived"] is False


@pytest.mark.parametrize("sections, radius", [(16, 0.01), (64, 0.03), (24, 0.002)])
def test_chord_error_estimate_matches_the_sagitta(sections, radius):
    for mesh in (trimesh.creation.cylinder(radius=radius, height=0.05, sections=sections),
                 trimesh.creation.annulus(r_min=radius / 2, r_max=radius, height=0.02, sections=sections)):
        assert estimate_chord_error(mesh) == pytest.approx(radius * (1 - math.cos(math.pi / sections)), rel=0.05)
    assert estimate_chord_error(trimesh.creation.box((0.1, 0.1, 0.1))) is None


def test_a_name_breaking_the_rule_is_shown_as_given(client):
    pkg = stack_package()
    pkg.part("cap")["name"] = "cap "
    body = _problem(upload(client, pkg), 422, "schema-validation")
    assert body["errors"][0]["pointer"] == "/parts/2/name" and "'cap '" in body["errors"][0]["detail"]


@pytest.mark.parametrize("unit, factor", [("mm", 1000.0), ("cm", 100.0), ("inch", 1 / 0.0254)])
def test_a_mesh_in_another_unit_names_the_unit(client, unit, factor):
    pkg = stack_package()
    pkg.meshes["meshes/plate.stl"] = stl(trimesh.creation.box((0.10 * factor, 0.10 * factor, 0.01 * factor)))
    body = _problem(upload(client, pkg), 422, "invalid-mesh")
    assert body["errors"][0]["part"] == "plate" and f"in {unit}," in body["errors"][0]["detail"]


def test_a_package_declaring_millimetres_names_the_unit(client):
    pkg = stack_package()
    peg = pkg.part("peg")
    peg["bounding_box"] = {k: [c * 1000 for c in v] for k, v in peg["bounding_box"].items()}
    body = _problem(upload(client, pkg), 422, "invalid-mesh")
    assert "declared values in mm" in body["errors"][0]["detail"]


def test_a_diameter_the_mesh_cannot_hold_names_the_unit(client):
    pkg = stack_package()
    params = next(t for t in pkg.doc["tasks"] if t["name"] == "insert_peg")["parameters"]
    params.update(peg_diameter=9.9, hole_diameter=10.0, clearance=0.1)  # millimetres, in a metre package
    body = _problem(upload(client, pkg), 422, "invalid-mesh")
    item = next(e for e in body["errors"] if e["pointer"] == "/tasks/2/parameters/peg_diameter")
    assert item["part"] == "peg" and "declared values in mm" in item["detail"]


def test_likely_unit():
    assert likely_unit(1000.0) == "mm" and likely_unit(98.0) == "cm" and likely_unit(39.4) == "inch"
    assert likely_unit(1e9, power=3) == "mm" and likely_unit(3.0) is None and likely_unit(0.001).endswith("in mm")


def test_inconsistent_winding_is_refused_naming_the_part(client):
    pkg = stack_package()
    cap = trimesh.creation.box((0.05, 0.05, 0.01))
    faces = np.array(cap.faces)
    faces[0] = faces[0][::-1]  # one triangle wound the other way
    pkg.meshes["meshes/cap.stl"] = stl(trimesh.Trimesh(cap.vertices, faces, process=False))
    body = _problem(upload(client, pkg), 422, "invalid-mesh")
    assert body["errors"][0]["part"] == "cap" and "wound inconsistently" in body["errors"][0]["detail"]
