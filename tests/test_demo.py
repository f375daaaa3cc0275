"""`arbench demo`, the main job, end to end: FreeCAD export, planner over HTTP, the plan's machines executed."""
from __future__ import annotations

import csv
import json
import re

from assembly_service.cli import main


def test_demo_exports_plans_and_executes_every_task(freecadcmd, tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--headless", "--exit", "--json"]) == 0
    result = json.loads(capsys.readouterr().out)

    assert (out / "package" / "assembly.json").is_file()
    assert result["package"] == str((out / "package").resolve())
    seq = result["sequence"]
    assert sorted(seq) == ["insert_bigrotor", "insert_littlerotor", "place_lid"]
    assert seq[-1] == "place_lid", "the lid goes on after both rotors"
    assert {(e["before"], e["after"]) for e in result["precedence"]} == {
        ("insert_littlerotor", "place_lid"), ("insert_bigrotor", "place_lid")}

    assert result["status"] == "succeeded"
    assert re.fullmatch(r"http://127\.0\.0\.1:\d+/viewer/executions/[0-9a-f-]{36}", result["viewer_url"])
    runs = {r["task"]: r for r in result["execution"]}
    assert set(runs) == set(seq)
    for task, run in runs.items():  # every task runs its plan machine to its final state, place_lid included
        assert run["status"] == "succeeded" and run["state"] == "done", run
        assert run["verified"] is True and run["pose_error"]["position_m"] <= 5e-5, run
    for task, force in (("insert_littlerotor", -31.1), ("insert_bigrotor", -33.5)):
        assert runs[task]["composed_skill"] == "grasp_and_insert"
        assert abs(runs[task]["setpoint_n"] - force) <= 0.03 * abs(force)  # fuzzy, Table II within 3 %
    assert runs["place_lid"]["composed_skill"] == "grasp_and_place"
    with open(result["traces_csv"]) as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) > 1000 and {r["task"] for r in rows} == set(seq)
    assert (out / "force_plot.png").stat().st_size > 10_000
    events = [json.loads(line) for line in (out / "events.jsonl").read_text().splitlines()]
    assert sum(e.get("event") == "task_succeeded" for e in events) == 3
    assert json.loads((out / "demo.json").read_text())["sequence"] == seq


def test_the_demo_exits_non_zero_unless_every_task_is_assembled():
    """As `arbench execute`: a machine that ran to its end with its part off CAD (verified False) fails the demo."""
    from assembly_service.cli.demo import exit_code

    def result(*tasks: tuple[str, bool | None]) -> dict:
        return {"status": "succeeded" if all(s == "succeeded" for s, _ in tasks) else "failed",
                "execution": [{"task": f"t{i}", "status": s, "verified": v} for i, (s, v) in enumerate(tasks)]}

    assert exit_code(result(("succeeded", True), ("succeeded", True))) == 0
    assert exit_code(result(("succeeded", True), ("succeeded", False))) == 1  # place_lid off its seat
    assert exit_code(result(("succeeded", True), ("succeeded", None))) == 1  # not scored is not assembled
    assert exit_code(result(("succeeded", True), ("failed", None))) == 1
