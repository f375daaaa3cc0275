"""`arbench demo`, the main job, end to end: FreeCAD export, planner over HTTP, execution in the simulator."""
from __future__ import annotations

import csv
import json

from assembly_service.cli import main


def test_demo_exports_plans_and_inserts_both_rotors(freecadcmd, tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)

    assert (out / "package" / "assembly.json").is_file()
    assert result["package"] == str((out / "package").resolve())
    seq = result["sequence"]
    assert sorted(seq) == ["insert_bigrotor", "insert_littlerotor", "place_lid"]
    assert seq[-1] == "place_lid", "the lid goes on after both rotors"
    assert {(e["before"], e["after"]) for e in result["precedence"]} == {
        ("insert_littlerotor", "place_lid"), ("insert_bigrotor", "place_lid")}

    runs = {r["task"]: r for r in result["execution"]}
    for task, force in (("insert_littlerotor", -31.1), ("insert_bigrotor", -33.5)):
        run = runs[task]
        assert run["ok"], run
        assert [s["skill"] for s in run["skills"]][-3:] == ["cylinder_insert", "open_gripper", "retract"]
        assert abs(run["insertion_force_setpoint"] - force) <= 0.03 * abs(force)  # fuzzy, Table II within 3 %
        assert run["depth"] > 0.18
        with open(run["trace_csv"]) as fh:
            rows = list(csv.DictReader(fh))
        assert len(rows) > 100
        assert abs(float(rows[-1]["depth"]) - run["depth"]) < 1e-5
        assert (out / f"{task}_force.png").stat().st_size > 10_000
    assert runs["place_lid"]["executed"] is False
    assert json.loads((out / "demo.json").read_text())["sequence"] == seq
