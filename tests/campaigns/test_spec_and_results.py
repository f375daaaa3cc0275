"""Campaign specs expand deterministically; results files survive a cut-off last line; bad input is named."""
import json

import pytest

from assembly_service.campaigns import results
from assembly_service.campaigns.record import TaskRecord, TrialRecord
from assembly_service.campaigns.runner import CampaignError, pending_trials
from assembly_service.campaigns.spec import SpecError, load_spec

from .conftest import PIN, PLUG, small_spec


def test_expansion_is_the_grid_times_the_repetitions(spec):
    trials = spec.expand()
    assert [t.index for t in trials] == [0, 1, 2, 3]
    assert [t.params["insertion_force"] for t in trials] == [-30.0, -30.0, -45.0, -45.0]
    assert len({t.seed for t in trials}) == 4
    assert [t.seed for t in spec.expand()] == [t.seed for t in trials]  # the same every time
    assert [t.seed for t in small_spec(seed=12).expand()] != [t.seed for t in trials]


def test_paired_cells_share_the_draws_of_their_geometry():
    spec = small_spec().model_copy(update={"paired": True, "geometries": [PIN, PLUG]})
    seeds = {(t.params["geometry"]["name"], t.params["insertion_force"], i % 2): t.seed
             for i, t in enumerate(spec.expand())}
    assert seeds[("pin", -30.0, 0)] == seeds[("pin", -45.0, 0)] != seeds[("pin", -30.0, 1)]
    assert seeds[("plug", -30.0, 0)] not in {seeds[("pin", -30.0, 0)], seeds[("pin", -30.0, 1)]}


def test_a_bad_spec_names_the_field(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nkind: insertion\ntrials: 0\ngeometries: [{name: a, length_mm: 10, diameter_mm: 5, clearance_mm: 0.1}]\n")
    with pytest.raises(SpecError, match=r"bad.yaml: trials: "):
        load_spec(bad)
    bad.write_text("name: x\nkind: insertion\n")
    with pytest.raises(SpecError, match="at least one entry in geometries"):
        load_spec(bad)
    bad.write_text("name: x\nkind: [\n")
    with pytest.raises(SpecError, match="not valid YAML"):
        load_spec(bad)


def _record(i: int) -> dict:
    return TrialRecord(index=i, seed=i, success=True, tasks=[TaskRecord(task="insert", status="succeeded")]).model_dump(mode="json")


def test_a_cut_off_last_line_is_dropped_and_truncated(tmp_path, spec):
    out = tmp_path / "r.jsonl"
    w = results.Writer(out, spec)
    w.write(_record(0))
    w.write(_record(2))
    w.close()
    whole = out.read_bytes()
    out.write_bytes(whole + json.dumps(_record(1)).encode()[:25])  # a kill in the middle of a write
    todo, done = pending_trials(spec, out)
    assert sorted(r.index for r in done) == [0, 2] and [t.index for t in todo] == [1, 3]
    assert out.read_bytes() == whole  # the partial line is gone, appending starts on a clean line


def test_a_results_file_of_another_spec_is_refused(tmp_path, spec):
    out = tmp_path / "r.jsonl"
    results.Writer(out, spec).close()
    with pytest.raises(CampaignError, match="another campaign"):
        pending_trials(small_spec(seed=99), out)
    out.write_text(json.dumps(_record(0)) + "\n")
    with pytest.raises(results.ResultsError, match="header"):
        results.read(out)
