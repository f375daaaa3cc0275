"""`arbench campaign report`: rates with Wilson intervals, failure counts, the capture range and its plots."""
import json

import pytest

from assembly_service.campaigns import results
from assembly_service.campaigns.record import ForceTrace, TaskRecord, TrialRecord
from assembly_service.campaigns.report import capture_range, fifty_percent_size, summarize
from assembly_service.cli import main

from .conftest import small_spec

# successes out of 10 at each swept presentation error (mm)
SWEEP = {0.0: 10, 1.0: 9, 2.0: 6, 3.0: 2}


def _records() -> list[TrialRecord]:
    out, i = [], 0
    for size, ok in SWEEP.items():
        for j in range(10):
            success = j < ok
            event = None if success else ("stalled" if j % 2 else "too_far")
            grasp = TaskRecord(task="grasp", status="succeeded")
            insert = TaskRecord(task="insert", status="succeeded" if success else "failed", event=event,
                                trace=None if success else ForceTrace(t=[0.0, 0.1, 0.2], fz=[0.0, -12.0, -30.0]))
            out.append(TrialRecord(index=i, seed=i, params={"presentation_mm": size}, success=success, event=event,
                                   perturbation_size_mm=size * 0.7, tasks=[grasp, insert]))
            i += 1
    return out


def test_summary_counts_and_intervals():
    s = summarize(_records())
    assert s["overall"]["n"] == 40 and s["overall"]["successes"] == 27
    assert s["overall"]["wilson95_low"] < 27 / 40 < s["overall"]["wilson95_high"]
    assert s["tasks"]["grasp"]["success_rate"] == 1.0 and s["tasks"]["insert"]["successes"] == 27
    assert sum(s["by_event"].values()) == 13 and set(s["by_event"]) == {"stalled", "too_far"}
    assert [c["size_mm"] for c in s["capture_range"]] == list(SWEEP)
    assert [c["successes"] for c in s["capture_range"]] == list(SWEEP.values())


def test_fifty_percent_is_interpolated_between_the_sizes_either_side():
    curve = capture_range(_records())
    assert fifty_percent_size(curve) == pytest.approx(2.0 + (0.6 - 0.5) / (0.6 - 0.2))
    assert fifty_percent_size(curve[:3]) is None


def test_without_a_swept_range_the_drawn_size_is_binned():
    records = [r.model_copy(update={"params": {}}) for r in _records()]
    curve = capture_range(records, bins=4)
    assert sum(c["n"] for c in curve) == 40 and curve[0]["size_mm"] < curve[-1]["size_mm"]


def test_the_cli_writes_the_summary_and_plots(tmp_path, capsys):
    path = tmp_path / "r.jsonl"
    w = results.Writer(path, small_spec())
    for r in _records():
        w.write(r.model_dump(mode="json"))
    w.close()
    assert main(["campaign", "report", str(path), "-o", str(tmp_path / "rep"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["overall"]["successes"] == 27 and doc["capture_50_mm"] == pytest.approx(2.25)
    for name in ("summary", "capture_range", "failure_forces"):
        f = tmp_path / "rep" / {"summary": "summary.json"}.get(name, f"{name}.png")
        assert f.stat().st_size > 1000 if f.suffix == ".png" else json.loads(f.read_text())["overall"]["n"] == 40
    assert main(["campaign", "report", str(tmp_path / "missing.jsonl"), "-o", str(tmp_path / "x")]) == 2
