"""Support precedence through the service: the subassembly problem, and stored graphs of an older version."""
from __future__ import annotations

import pytest
from fastapi.testclient import TestClient

from assembly_service.app import create_app
from assembly_service.db.models import AssemblyRow
from assembly_service.settings import Settings
from tests.planning.builders import box_part, package, place_task, tag_under_bridge
from tests.service.packages import Package, stl, upload


def _as_upload(pkg, meshes) -> Package:
    return Package(pkg.model_dump(mode="json"), {f"meshes/{name}.stl": stl(m) for name, m in meshes.items()})


@pytest.fixture
def client(tmp_path):
    app = create_app(Settings(data_dir=tmp_path / "data", database_url=f"sqlite:///{tmp_path / 'arbench.db'}"))
    with TestClient(app, base_url="http://127.0.0.1") as c:
        yield c
    app.state.services.close()


def test_a_task_needing_a_subassembly_is_a_422_naming_both_parts(client):
    pkg, meshes = tag_under_bridge()
    assembly = upload(client, _as_upload(pkg, meshes)).json()
    for resp in (client.get(assembly["links"]["precedence_graph"]), client.post(assembly["links"]["plans"])):
        assert resp.status_code == 422 and resp.headers["content-type"].startswith("application/problem+json")
        body = resp.json()
        assert body["type"].endswith("/subassembly-needed") and body["parts"] == ["tag", "plate"]
        assert body["tasks"][0] == "place_tag" and "subassembly" in body["detail"]


def test_a_stored_graph_of_the_older_version_is_computed_again(client):
    base, base_mesh = box_part("base", (-0.1, -0.1, -0.01), (0.1, 0.1, 0.0), fixed=True)
    plate, plate_mesh = box_part("plate", (-0.05, -0.05, 0.0), (0.0, 0.05, 0.01))
    block, block_mesh = box_part("block", (0.0, -0.01, 0.0), (0.02, 0.01, 0.01))
    t_plate, f_plate = place_task("place_plate", "plate", "base", (0.0, 0.0, -1.0))
    t_block, f_block = place_task("place_block", "block", "plate", (-1.0, 0.0, 0.0))
    pkg = package("side", [base, plate, block], [t_plate, t_block], f_plate + f_block)
    assembly = upload(client, _as_upload(pkg, {"base": base_mesh, "plate": plate_mesh, "block": block_mesh})).json()
    url = assembly["links"]["precedence_graph"]
    fresh = client.get(url).json()
    assert fresh["schema_version"] == "1.1" and [e["reason"] for e in fresh["edges"]] == ["support"]
    services = client.app.state.services
    with services.db.transaction() as s:  # as a 1.0 planner stored it: no support edges
        row = s.get(AssemblyRow, assembly["id"])
        row.precedence = {**row.precedence, "schema_version": "1.0", "edges": [], "feasible_sequences": 2}
    again = client.get(url).json()
    assert again["schema_version"] == "1.1" and again["edges"] == fresh["edges"] and again["feasible_sequences"] == 1
