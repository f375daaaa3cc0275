"""Tuning the rule base from insertion trials: scores, targets, the fit, the held-out comparison, the file."""
import json

import numpy as np
import pytest

from assembly_service.campaigns.record import PoseError, TaskRecord, TrialRecord
from assembly_service.campaigns.tuning import (FAILURE_PENALTY_S, FORCE_PENALTY_S_PER_N, TuningSpec, score,
                                               targets)
from assembly_service.cli import main
from fuzzy import RuleBase, insertion_rulebase, load_rulebase

from .conftest import PIN, PLUG


def _rec(force, dither, ok=True, t=2.0, peak=20.0, event=None, geometry=PIN):
    task = TaskRecord(task="insert", status="succeeded" if ok else "failed", event=event, duration_s=t,
                      peak_force_n=peak, pose_error=PoseError(position_m=0, angle_rad=0))
    return TrialRecord(index=0, seed=0, success=ok, event=event, tasks=[task],
                       params={"geometry": geometry.model_dump(), "insertion_force": force, "dither_amplitude": dither})


def test_score_penalises_failure_jam_and_force_over_the_limit():
    assert score(_rec(-30, 0), 40, 10) == 2.0
    assert score(_rec(-30, 0, ok=False, event="timeout", t=10), 40, 10) == 10 + FAILURE_PENALTY_S
    assert score(_rec(-30, 0, ok=False, event="stalled", t=3), 40, 10) > 10 + FAILURE_PENALTY_S
    assert score(_rec(-45, 0, peak=46.0), 40, 10) == pytest.approx(2.0 + 6 * FORCE_PENALTY_S_PER_N)


def test_the_target_is_the_best_mean_cell_per_geometry():
    records = [_rec(-20, 0, t=3.0), _rec(-20, 0, t=3.2), _rec(-40, 0, t=1.5), _rec(-40, 0, ok=False, event="timeout"),
               _rec(-30, 1, t=2.0), _rec(-30, 1, t=2.1), _rec(-30, 0, t=2.0, geometry=PLUG), _rec(-50, 0, t=1.0, peak=55,
                                                                                                  geometry=PLUG)]
    best = targets(records, limit_n=45, timeout_s=10)
    assert (best["pin"]["insertion_force"], best["pin"]["dither_amplitude"]) == (-30, 1)
    assert best["plug"]["insertion_force"] == -30 and best["plug"]["score_s"] == 2.0


def test_the_tuning_campaign_end_to_end(tmp_path, capsys):
    spec = TuningSpec(name="tiny", seed=3, trials=1, hand_error_mm=0.3, hand_error_deg=0.3, peak_force_limit_n=40,
                      timeout_s=5.0, forces=[-15.0, -35.0], dithers=[0.3], evaluation_trials=1,
                      geometries=[PIN, PLUG], holdout=[PIN.model_copy(update={"name": "pin_b", "length_mm": 22})])
    spec_file = tmp_path / "tuning.json"
    spec_file.write_text(spec.model_dump_json())
    out = tmp_path / "tuned.yaml"
    assert main(["campaign", "tuning", "--spec", str(spec_file), "-o", str(tmp_path / "run"), "--rulebase-out",
                 str(out), "--workers", "2", "--no-progress", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["trials"] == 2 * 2 + 2 and doc["tuned_rulebase"] == str(out)
    assert {g["name"] for g in doc["geometries"]} == {"pin", "plug"}
    assert [g["name"] for g in doc["holdout_geometries"]] == ["pin_b"]
    for key in ("mean_time_to_seat_s", "success_rate"):
        assert set(doc[key]) == {"hand", "tuned"}
    # the fit moved the outputs towards the targets, and the file says where it came from
    assert doc["fit"]["rmse_after"]["insertion_force"] < doc["fit"]["rmse_before"]["insertion_force"]
    text = out.read_text()
    assert spec_file.as_posix() in text and "seed 3" in text and "Trials: 6" in text
    tuned = load_rulebase(out)
    hand = insertion_rulebase()
    targets_f = np.array([g["insertion_force"] for g in doc["geometries"]])
    rows = {k: np.array([g[f"{k}_mm"] for g in doc["geometries"]]) for k in ("length", "diameter", "clearance")}
    err = lambda rb: np.abs(rb.infer_batch(rows)["insertion_force"] - targets_f).mean()  # noqa: E731
    assert err(tuned) < err(hand)
    assert isinstance(tuned, RuleBase) and len(tuned.spec.rules) == len(hand.spec.rules)
