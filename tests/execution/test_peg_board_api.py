"""The whole peg_board through the HTTP API (ASGI app): uploaded, planned with its own cell, executed: four pegs,
the tool change and the screw, each task succeeded and verified against CAD."""
from __future__ import annotations

import json
import time
from pathlib import Path

from fastapi.testclient import TestClient

from assembly_service.app import create_app
from assembly_service.cli.plan import cell_request, zip_package
from assembly_service.settings import Settings

PACKAGE = Path(__file__).resolve().parents[2] / "cad_samples" / "peg_board" / "package"
FINAL = ("succeeded", "failed", "aborted", "interrupted")


def test_the_peg_board_assembles_through_the_api_screw_included(tmp_path):
    with TestClient(create_app(Settings(data_dir=tmp_path)), base_url="http://127.0.0.1") as client:
        assembly = client.post("/v1/assemblies", content=zip_package(PACKAGE),
                               headers={"content-type": "application/zip"}).json()
        plan = client.post(assembly["links"]["plans"], json=cell_request(PACKAGE, None)).json()
        assert plan["plan"]["cell"]["name"] == "peg_board_cell"
        resp = client.post(f"/v1/plans/{plan['id']}/executions", json={"seed": 0})
        assert resp.status_code == 202
        url, deadline = resp.headers["location"], time.monotonic() + 900.0
        while (body := client.get(url).json())["status"] not in FINAL and time.monotonic() < deadline:
            time.sleep(0.5)
        with client.stream("GET", f"{url}/events") as events:
            records = [json.loads(line[6:]) for line in events.iter_lines() if line.startswith("data: ")]
    assert body["status"] == "succeeded"
    tasks = {t["task"]: t for t in body["tasks"]}
    assert sorted(tasks) == ["insert_peg_10", "insert_peg_16", "insert_peg_20", "insert_peg_6", "screw_m8_in"]
    for t in tasks.values():
        assert t["status"] == "succeeded" and t["state"] == "done" and len(t["attempts"]) == 1, t
        assert t["verified"] is True, t  # within 0.05 mm and 0.1 deg of CAD
        assert t["pose_error"]["position_m"] <= t["tolerance"]["position_m"], t
    screw = tasks["screw_m8_in"]
    assert screw["composed_skill"] == "grasp_and_screw"
    assert screw["tool_change"]["status"] == "succeeded" and screw["tool_change"]["composed_skill"] == "tool_change"
    turned = [(r["state"], r["event"]) for r in records if r["kind"] == "event" and r["task"] == "screw_m8_in"]
    assert ("turn_on", "torque_reached") in turned and ("turn_on", "engaged") not in turned  # tightened, not only deep
