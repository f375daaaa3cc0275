"""Graphs and plans through the API, on the compressor sample and the small stack."""
from __future__ import annotations

import io
import json
from pathlib import Path

import networkx as nx
import pytest

from assembly_service.app import planning_runs
from assembly_service.cli.plan import zip_package
from tests.service.packages import blocked_package, stack_package, upload

COMPRESSOR_TASKS = {"insert_littlerotor", "insert_bigrotor", "place_lid"}


@pytest.fixture
def compressor_zip(repo_root) -> bytes:
    return zip_package(Path(repo_root) / "cad_samples" / "compressor" / "package")


@pytest.fixture
def compressor(client, compressor_zip) -> dict:
    resp = client.post("/v1/assemblies", content=compressor_zip, headers={"content-type": "application/zip"})
    assert resp.status_code in (200, 201), resp.text
    return resp.json()


def test_compressor_precedence_lid_after_both_rotors(client, compressor):
    graph = client.get(compressor["links"]["precedence_graph"]).json()
    pairs = {(e["before"], e["after"]) for e in graph["edges"]}
    assert pairs == {("insert_littlerotor", "place_lid"), ("insert_bigrotor", "place_lid")}  # rotors in either order
    assert all(e["reason"] in ("blocking", "user") for e in graph["edges"])
    assert graph["feasible_sequences"] == 2 and graph["feasible_sequences_exact"] is True


def test_compressor_liaison_graph_in_three_formats(client, compressor):
    url = compressor["links"]["liaison_graph"]
    as_json = client.get(url).json()
    assert {n["part"] for n in as_json["nodes"]} == {"fixture", "housing", "small_rotor", "big_rotor", "lid"}
    tasks = {e["task"]: (e["a"], e["b"]) for e in as_json["edges"] if e["kind"] == "task"}
    assert tasks == {"insert_littlerotor": ("small_rotor", "housing"), "insert_bigrotor": ("big_rotor", "housing"),
                     "place_lid": ("lid", "housing")}
    assert all(e["uncovered"] for e in as_json["edges"] if e["kind"] == "contact")
    graphml = client.get(url, headers={"accept": "application/graphml+xml"})
    assert graphml.headers["content-type"].startswith("application/graphml+xml")
    g = nx.read_graphml(io.BytesIO(graphml.content))
    assert set(g.nodes) == {n["part"] for n in as_json["nodes"]} and g.number_of_edges() == len(as_json["edges"])
    dot = client.get(url, params={"format": "dot"}, headers={"accept": "application/graphml+xml"})
    assert dot.headers["content-type"].startswith("text/vnd.graphviz")  # ?format= wins over Accept
    assert dot.text.startswith("graph ") and '"small_rotor" -- "housing"' in dot.text


def test_graph_formats_not_acceptable(client, compressor):
    resp = client.get(compressor["links"]["precedence_graph"], headers={"accept": "image/png"})
    assert resp.status_code == 406 and resp.headers["content-type"].startswith("application/problem+json")
    assert "graphml" in resp.json()["detail"]
    bad = client.get(compressor["links"]["precedence_graph"], params={"format": "svg"})
    assert bad.status_code == 422 and bad.json()["errors"][0]["pointer"] == "/query/format"


def test_compressor_plan(client, compressor):
    resp = client.post(compressor["links"]["plans"])
    assert resp.status_code == 201, resp.text
    plan = resp.json()
    assert resp.headers["location"] == f"/v1/plans/{plan['id']}" and plan["assembly_id"] == compressor["id"]
    doc = plan["plan"]
    assert doc["sequence"][-1] == "place_lid" and set(doc["sequence"]) == COMPRESSOR_TASKS
    entries = {e["task"]: e for e in doc["entries"]}
    assert entries["insert_littlerotor"]["skill"] == "grasp_and_insert"
    assert entries["place_lid"]["skill"] == "grasp_and_place"
    force = entries["insert_littlerotor"]["process_parameters"]["insertion_force"]
    assert -40 < force < -20  # fuzzy/: the paper's -31.1 N, give or take the rule base's tuning
    assert entries["insert_littlerotor"]["process_parameters"]["firing"]
    assert client.get(resp.headers["location"]).json() == plan
    listing = client.get(compressor["links"]["plans"]).json()
    assert [p["id"] for p in listing["items"]] == [plan["id"]] and listing["items"][0]["sequence"] == doc["sequence"]


def test_skill_spec_download(client, compressor):
    plan = client.post(compressor["links"]["plans"]).json()
    url = plan["links"]["skill:insert_bigrotor"]
    resp = client.get(url)
    assert resp.status_code == 200 and resp.headers["content-type"].startswith("application/json")
    assert resp.headers["content-disposition"] == 'attachment; filename="insert_bigrotor.skill.json"'
    spec = resp.json()
    assert spec["task"] == "insert_bigrotor" and spec["skill"] == "grasp_and_insert"
    assert spec["composed_skill"]["name"] == "grasp_and_insert" and spec["composed_skill"]["states"]
    missing = client.get(f"/v1/plans/{plan['id']}/skills/no_such_task")
    assert missing.status_code == 404 and "no_such_task" in missing.json()["detail"]
    assert set(missing.json()["tasks"]) == COMPRESSOR_TASKS
    assert client.get("/v1/plans/unknown").status_code == 404


def test_plan_with_custom_rules(client, stack):
    assembly = upload(client, stack).json()
    loose = client.post(assembly["links"]["plans"], json={"rules": {"tight_clearance": 0, "tight_clearance_ratio": 0}})
    assert loose.status_code == 201, loose.text
    entries = {e["task"]: e for e in loose.json()["plan"]["entries"]}
    assert entries["insert_peg"]["skill"] == "grasp_and_insert_position"
    tight = client.post(assembly["links"]["plans"]).json()
    assert {e["task"]: e["skill"] for e in tight["plan"]["entries"]}["insert_peg"] == "grasp_and_insert"


def test_bad_plan_request_is_a_problem_with_a_pointer(client, stack):
    assembly = upload(client, stack).json()
    resp = client.post(assembly["links"]["plans"], json={"rules": {"tight_clearance": -1}})
    assert resp.status_code == 422 and resp.headers["content-type"].startswith("application/problem+json")
    assert resp.json()["errors"][0]["pointer"] == "/body/rules/tight_clearance"
    assert client.post("/v1/assemblies/nope/plans").status_code == 404


def test_stack_precedence_and_plan_order(client, stack):
    assembly = upload(client, stack).json()
    graph = client.get(assembly["links"]["precedence_graph"]).json()
    assert {(e["before"], e["after"], e["reason"], e["blocking_part"] or e["supporting_part"]) for e in graph["edges"]} == {
        ("place_plate", "place_cap", "blocking", "cap"), ("place_plate", "place_cap", "support", "plate")}
    plan = client.post(assembly["links"]["plans"]).json()["plan"]
    assert plan["sequence"].index("place_plate") < plan["sequence"].index("place_cap")


def test_precedence_is_computed_once_and_reused(client, stack, monkeypatch):
    calls = []
    real = planning_runs.precedence_graph
    monkeypatch.setattr(planning_runs, "precedence_graph", lambda *a, **k: calls.append(1) or real(*a, **k))
    assembly = upload(client, stack).json()
    first = client.get(assembly["links"]["precedence_graph"]).json()
    assert client.get(assembly["links"]["precedence_graph"]).json() == first
    assert client.post(assembly["links"]["plans"]).status_code == 201
    assert client.post(assembly["links"]["plans"]).status_code == 201
    assert len(calls) == 1


def test_precedence_cycle_is_a_422_naming_tasks_and_parts(client, stack):
    stack.doc["precedence"] = [{"before": "insert_peg", "after": "place_plate"},
                               {"before": "place_plate", "after": "insert_peg"}]
    assembly = upload(client, stack).json()
    for resp in (client.get(assembly["links"]["precedence_graph"]), client.get(assembly["links"]["precedence_graph"]),
                 client.post(assembly["links"]["plans"])):
        assert resp.status_code == 422 and resp.headers["content-type"].startswith("application/problem+json")
        body = resp.json()
        assert body["type"].endswith("/precedence-cycle")
        assert set(body["tasks"]) == {"insert_peg", "place_plate"} and set(body["parts"]) >= {"peg", "plate"}
        assert "insert_peg" in body["detail"]
    assert client.get(assembly["links"]["plans"]).json()["total"] == 0


def test_user_precedence_conflict_is_reported(client, stack):
    stack.doc["precedence"] = [{"before": "place_cap", "after": "place_plate"}]
    assembly = upload(client, stack).json()
    graph = client.get(assembly["links"]["precedence_graph"]).json()
    assert [(c["before"], c["after"]) for c in graph["conflicts"]] == [("place_cap", "place_plate")]
    assert ("place_cap", "place_plate") not in {(e["before"], e["after"]) for e in graph["edges"]}


def test_blocked_task_is_a_422(client):
    pkg = blocked_package()
    assembly = upload(client, pkg).json()
    resp = client.get(assembly["links"]["precedence_graph"])
    assert resp.status_code == 422, resp.text
    body = resp.json()
    assert body["type"].endswith("/task-blocked") and body["tasks"] == ["insert_peg"] and "roof" in body["parts"]
    assert "peg" in body["parts"] and body["direction"] == [0, 0, 1]


def test_deleting_an_assembly_deletes_its_plans(client, stack):
    assembly = upload(client, stack).json()
    plan = client.post(assembly["links"]["plans"]).json()
    assert client.delete(assembly["links"]["self"]).status_code == 204
    assert client.get(plan["links"]["self"]).status_code == 404


def _events(text: str) -> list[tuple[str, dict]]:
    out = []
    for block in text.strip().split("\n\n"):
        fields = dict(line.split(": ", 1) for line in block.splitlines())
        out.append((fields["event"], json.loads(fields["data"])))
    return out


def test_precedence_progress_as_server_sent_events(client, stack):
    assembly = upload(client, stack).json()
    url = assembly["links"]["precedence_graph"] + "/events"
    resp = client.get(url)
    assert resp.status_code == 200 and resp.headers["content-type"].startswith("text/event-stream")
    events = _events(resp.text)
    progress = [d["fraction"] for e, d in events if e == "progress"]
    assert len(progress) >= 3 and progress == sorted(progress) and progress[-1] == 1.0
    assert events[-1] == ("done", {"href": assembly["links"]["precedence_graph"], "edges": 2, "feasible_sequences": 3})  # blocking + support
    assert _events(client.get(url).text) == [events[-1]]  # stored: answered at once
    assert client.get("/v1/assemblies/nope/precedence-graph/events").status_code == 404


def test_precedence_events_report_a_cycle(client, stack):
    stack.doc["precedence"] = [{"before": "insert_peg", "after": "place_plate"},
                               {"before": "place_plate", "after": "insert_peg"}]
    assembly = upload(client, stack).json()
    event, problem = _events(client.get(assembly["links"]["precedence_graph"] + "/events").text)[-1]
    assert event == "problem" and problem["status"] == 422 and problem["type"].endswith("/precedence-cycle")
    assert set(problem["tasks"]) == {"insert_peg", "place_plate"}


def test_the_plan_list_summarises_each_plan_from_its_sequence(client, stack):
    """The list reads only each plan's id, time and sequence (on SQLite and PostgreSQL), and links every task's
    skill as the plan itself does."""
    aid = client.post("/v1/assemblies", content=stack.zip(), headers={"content-type": "application/zip"}).json()["id"]
    made = [client.post(f"/v1/assemblies/{aid}/plans").json() for _ in range(2)]
    listed = client.get(f"/v1/assemblies/{aid}/plans")
    assert listed.status_code == 200
    body = listed.json()
    assert body["total"] == 2 and [p["id"] for p in body["items"]] == [p["id"] for p in made]
    for item, plan in zip(body["items"], made):
        assert item["sequence"] == plan["plan"]["sequence"] and len(item["sequence"]) > 0
        assert item["links"] == plan["links"]
