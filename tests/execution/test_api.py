"""Executions through the HTTP API: the compressor end to end, control with 409s, SSE from the start, traces,
the force plot, the diagram, and `interrupted` after a killed service."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import httpx
import pytest
from fastapi.testclient import TestClient

from assembly_service.app import create_app
from assembly_service.app.local_server import free_port, wait_healthy
from assembly_service.cli.plan import zip_package
from assembly_service.settings import Settings

REPO = Path(__file__).resolve().parents[2]
FINAL = ("succeeded", "failed", "aborted", "interrupted")


def _wait(client, url: str, timeout: float = 600.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        body = client.get(url).json()
        if body["status"] in FINAL:
            return body
        time.sleep(0.5)
    raise TimeoutError(url)


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    settings = Settings(data_dir=tmp_path_factory.mktemp("data"))
    app = create_app(settings)
    with TestClient(app, base_url="http://127.0.0.1") as client:
        zipped = zip_package(REPO / "cad_samples" / "compressor" / "package")
        assembly = client.post("/v1/assemblies", content=zipped, headers={"content-type": "application/zip"}).json()
        plan = client.post(assembly["links"]["plans"]).json()
        yield client, plan


@pytest.fixture(scope="module")
def compressor_run(served):
    client, plan = served
    resp = client.post(f"/v1/plans/{plan['id']}/executions", json={"seed": 0})
    assert resp.status_code == 202 and resp.headers["location"] == f"/v1/executions/{resp.json()['id']}"
    assert client.get("/healthz").status_code == 200  # the run is in a worker, not in the request
    return resp.headers["location"], _wait(client, resp.headers["location"])


def test_the_compressor_succeeds_on_all_three_tasks(compressor_run):
    """Issue 11's acceptance: uploaded, planned and executed through the API, every task succeeds and is assembled
    (verified: its part within 0.05 mm and 0.1 deg of CAD, relative to the housing), place_lid included."""
    _, body = compressor_run
    assert body["status"] == "succeeded"
    assert [t["task"] for t in body["tasks"]] == ["insert_littlerotor", "insert_bigrotor", "place_lid"]
    for t in body["tasks"]:
        assert t["status"] == "succeeded" and t["state"] == "done" and len(t["attempts"]) == 1, t
        assert t["verified"] is True, t
        assert t["pose_error"]["position_m"] <= 5e-5 and t["pose_error"]["angle_rad"] <= math.radians(0.1), t
        assert t["duration_s"] > 0
    rotors = body["tasks"][:2]
    for t in rotors:  # seated: the axial force reaches the fuzzy setpoint (paper 4, Fig. 7)
        assert t["setpoint_n"] < -25 and abs(t["final_axial_force_n"] - t["setpoint_n"]) <= 0.1 * abs(t["setpoint_n"])


def test_events_replay_from_the_start_for_a_late_client(served, compressor_run):
    client, _ = served
    url, _ = compressor_run
    with client.stream("GET", f"{url}/events") as resp:
        assert resp.headers["content-type"].startswith("text/event-stream")
        recs = [json.loads(line[6:]) for line in resp.iter_lines() if line.startswith("data: ")]
    assert recs[0]["seq"] == 0 and [r["seq"] for r in recs] == list(range(len(recs)))
    assert [r["status"] for r in recs if r["kind"] == "status"] == ["queued", "running", "succeeded"]
    events = [r["event"] for r in recs if r["kind"] == "event"]
    assert events.count("task_succeeded") == 3 and "inserted" in events
    assert sum(r["kind"] == "sample" for r in recs) > 100


def test_traces_and_force_plot(served, compressor_run):
    client, _ = served
    url, _ = compressor_run
    csv_text = client.get(f"{url}/traces?format=csv").text
    header, first = csv_text.splitlines()[:2]
    assert header.startswith("t,task,state,held,gripper_width,q1") and first.count(",") == header.count(",")
    table = client.get(f"{url}/traces", params={"format": "json"}).json()
    inserting = [r for r in table["rows"] if r["state"] == "insert"]
    assert inserting and all(r["fz_setpoint"] < -25 for r in inserting)
    png = client.get(f"{url}/force-plot.png")
    assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"


def test_diagram_svg(served):
    client, plan = served
    svg = client.get(f"/v1/plans/{plan['id']}/tasks/insert_bigrotor/diagram.svg")
    assert svg.status_code == 200 and svg.headers["content-type"].startswith("image/svg+xml")
    for word in ("pregrasp", "cylinder_insert", "insertion_stalled", "on failure", "timeout"):
        assert word in svg.text
    assert client.get(f"/v1/plans/{plan['id']}/tasks/nope/diagram.svg").status_code == 404


def test_pause_resume_abort_repeatedly_with_409_on_conflicts(served):
    client, plan = served
    url = client.post(f"/v1/plans/{plan['id']}/executions", json={"seed": 1, "speed": 5}).headers["location"]
    deadline = time.monotonic() + 120
    while client.get(url).json()["tasks"][0]["state"] != "insert" and time.monotonic() < deadline:
        time.sleep(0.2)
    for _ in range(3):
        assert client.post(f"{url}/pause").status_code == 200
        conflict = client.post(f"{url}/pause")
        assert conflict.status_code == 409 and conflict.headers["content-type"] == "application/problem+json"
        assert client.get(url).json()["status"] in ("running", "paused")
        assert client.post(f"{url}/step").status_code == 200
        assert client.post(f"{url}/resume").status_code == 200
    assert client.post(f"{url}/step").status_code == 409  # not paused
    assert client.post(f"{url}/abort").status_code == 200
    body = _wait(client, url, 60)
    assert body["status"] == "aborted" and body["tasks"][0]["status"] == "aborted"
    assert client.post(f"{url}/resume").status_code == 409
    assert client.get("/v1/executions/unknown").status_code == 404


def test_a_killed_service_leaves_its_execution_interrupted(tmp_path):
    port = free_port()
    env = {**os.environ, "PYTHONPATH": str(REPO), "ARBENCH_DATA_DIR": str(tmp_path)}
    cmd = [sys.executable, "-c", "from assembly_service.cli import main; main()", "serve", "--port", str(port),
           "--data-dir", str(tmp_path)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        url = f"http://127.0.0.1:{port}"
        wait_healthy(url, 60)
        zipped = zip_package(REPO / "cad_samples" / "compressor" / "package")
        with httpx.Client(base_url=url, timeout=60) as http:
            assembly = http.post("/v1/assemblies", content=zipped, headers={"content-type": "application/zip"}).json()
            plan = http.post(assembly["links"]["plans"]).json()
            loc = http.post(f"/v1/plans/{plan['id']}/executions", json={"speed": 1}).headers["location"]
            deadline = time.monotonic() + 30
            while http.get(loc).json()["status"] != "running" and time.monotonic() < deadline:
                time.sleep(0.1)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    app = create_app(Settings(data_dir=tmp_path))
    with TestClient(app, base_url="http://127.0.0.1") as client:
        body = client.get(loc).json()
        assert body["status"] == "interrupted"
        assert body["tasks"][0]["status"] == "interrupted"
        recs = [json.loads(line[6:]) for line in client.get(f"{loc}/events").text.splitlines()
                if line.startswith("data: ")]
        assert recs[-1] == {"kind": "status", "seq": len(recs) - 1, "status": "interrupted"}
