"""`arbench execute` and `arbench skills`: a plan file run on a local planner through the API."""
from __future__ import annotations

import json
from pathlib import Path

from assembly_service.cli import main
from assembly_service.cli.execute import all_assembled



def _plan_file(tmp_path, compressor_planned) -> Path:
    path = tmp_path / "plan.json"
    path.write_text(compressor_planned[1].model_dump_json())
    return path


def test_execute_a_plan_file_on_a_local_planner(tmp_path, capsys, compressor_planned):
    code = main(["execute", str(_plan_file(tmp_path, compressor_planned)), "--json"])
    body = json.loads(capsys.readouterr().out)
    assert body["status"] == "succeeded" and [t["status"] for t in body["tasks"]] == ["succeeded"] * 3
    for t in body["tasks"]:  # verified: the released part within the tolerance it names
        pe, tol = t["pose_error"], t["tolerance"]
        assert t["verified"] is (pe["position_m"] <= tol["position_m"] and pe["angle_rad"] <= tol["angle_rad"])
    assert [t["verified"] for t in body["tasks"][:2]] == [True, True]  # the rotors seat within 0.05 mm
    # the exit code is 0 only if every task also verified (place_lid rests 0.5 mm off its CAD pose today)
    assert code == (0 if all(t["verified"] for t in body["tasks"]) else 1)


def test_execute_exits_non_zero_for_a_task_that_succeeded_but_is_not_verified():
    task = {"task": "screw", "status": "succeeded", "verified": False}
    assert not all_assembled({"status": "succeeded", "tasks": [task]})
    assert all_assembled({"status": "succeeded", "tasks": [{**task, "verified": True}]})
    assert not all_assembled({"status": "succeeded", "tasks": [{**task, "verified": None}]})


def test_execute_refuses_a_plan_file_the_planner_would_bind_differently(tmp_path, capsys, compressor_planned):
    doc = json.loads(compressor_planned[1].model_dump_json())
    doc["entries"][0]["composed_skill"]["parameters"]["insertion_force"] = -99.0
    path = tmp_path / "edited.json"
    path.write_text(json.dumps(doc))
    assert main(["execute", str(path)]) == 2
    assert "binds different machines" in capsys.readouterr().err


def test_execute_a_plan_id_needs_a_url(capsys):
    try:
        main(["execute", "--plan-id", "x"])
    except SystemExit as exc:
        assert "--plan-id needs --url" in str(exc)
    else:
        raise AssertionError("no error")


def test_skills_draw_a_library_machine_and_a_plan_task(tmp_path, compressor_planned):
    out = tmp_path / "gi.svg"
    assert main(["skills", "draw", "grasp_and_insert", "-o", str(out)]) == 0
    svg = out.read_text()
    assert svg.startswith("<svg") and "insertion_stalled" in svg and "timeout" in svg
    out2 = tmp_path / "lid.svg"
    assert main(["skills", "draw", str(_plan_file(tmp_path, compressor_planned)), "--task", "place_lid",
                 "-o", str(out2)]) == 0
    assert "place_lid: grasp_and_place" in out2.read_text()
