"""`arbench infer`, `arbench fuzzy ...` and `arbench bench fuzzy`, run through the real CLI entry point."""
import csv
import json

import numpy as np
import pytest

from assembly_service.cli import main
from fuzzy import insertion_rulebase, load_rulebase, load_spec
from fuzzy.io import INSERTION_FILE


def test_infer_prints_both_outputs(capsys):
    assert main(["infer", "--length", "192", "--diameter", "61", "--clearance", "0.1"]) == 0
    out = capsys.readouterr().out
    assert "insertion_force" in out and "dither_amplitude" in out and "-31.1" in out


def test_infer_json_has_the_documented_keys(capsys):
    assert main(["infer", "--length", "192", "--diameter", "75.5", "--clearance", "0.08", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    expected = insertion_rulebase().infer({"length": 192, "diameter": 75.5, "clearance": 0.08})
    assert doc["insertion_force"] == pytest.approx(expected.outputs["insertion_force"])
    assert doc["dither_amplitude"] == pytest.approx(expected.outputs["dither_amplitude"])
    assert len(doc["rules"]) == 21
    assert set(doc["rules"][0]) == {"index", "rule", "strength", "weight", "activation"}
    assert doc["rules"][3]["rule"] == "if clearance is very small then dither amplitude is very large"
    assert doc["clamped"] == []


def test_infer_out_of_range_fails_unless_clamped(capsys):
    assert main(["infer", "--length", "500", "--diameter", "61", "--clearance", "0.1"]) == 2
    assert "'length' = 500.0 is outside its universe [0, 400]" in capsys.readouterr().err
    assert main(["infer", "--length", "500", "--diameter", "61", "--clearance", "0.1", "--clamp", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["clamped"] == ["length"]


def test_fuzzy_plot_writes_pngs(tmp_path, capsys):
    out = tmp_path / "plots"
    assert main(["fuzzy", "plot", str(INSERTION_FILE), "-o", str(out),
                 "--surface", "diameter", "clearance", "--at", "length=192"]) == 0
    names = sorted(p.name for p in out.iterdir())
    for v in ("length", "diameter", "clearance", "insertion_force", "dither_amplitude"):
        assert f"sets_{v}.png" in names
    assert "surface_dither_amplitude_diameter_clearance.png" in names and "sets.png" in names
    for p in out.iterdir():
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_fuzzy_export_and_import_fis_round_trip(tmp_path, capsys):
    fis, yml = tmp_path / "ins.fis", tmp_path / "back.yaml"
    assert main(["fuzzy", "export-fis", str(INSERTION_FILE), "-o", str(fis)]) == 0
    assert main(["fuzzy", "import-fis", str(fis), "-o", str(yml)]) == 0
    back, orig = load_rulebase(yml), insertion_rulebase()
    X = {"length": np.array([192.0, 50.0]), "diameter": np.array([61.0, 120.0]), "clearance": np.array([0.1, 0.3])}
    assert np.array_equal(back.infer_batch(X)["dither_amplitude"], orig.infer_batch(X)["dither_amplitude"])
    assert main(["fuzzy", "check", str(yml)]) == 0


def test_fuzzy_fit_writes_a_new_rule_base_and_reports_errors(tmp_path, capsys):
    rb = insertion_rulebase()
    rng = np.random.default_rng(0)
    trials = tmp_path / "trials.csv"
    with trials.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(rb.input_names + rb.output_names + ["success"])
        for _ in range(40):
            x = {k: rng.uniform(*rb.ranges[k]) for k in rb.input_names}
            y = rb.infer(x).outputs
            w.writerow([x[k] for k in rb.input_names] + [y[k] * 1.05 for k in rb.output_names] + ["true"])
    out = tmp_path / "tuned.yaml"
    assert main(["fuzzy", "fit", str(INSERTION_FILE), str(trials), "-o", str(out),
                 "--variables", "insertion_force,dither_amplitude", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["n_trials"] == 40
    for name in rb.output_names:
        assert report["rmse_after"][name] < report["rmse_before"][name]
    tuned = load_spec(out)
    assert [r.reason for r in tuned.rules] == [r.reason for r in rb.spec.rules]  # reasons survive tuning
    assert main(["fuzzy", "fit", str(INSERTION_FILE), str(tmp_path / "nope.csv"), "-o", str(out)]) == 2


def test_bench_returns_the_documented_keys():
    from fuzzy import bench

    lines = []
    figures = bench.run(lines.append)
    for key in ("single_us", "batch_us_per_inference", "skfuzzy_single_us", "single_speedup", "batch_speedup"):
        assert figures[key] > 0, key
    assert figures["single_speedup"] == pytest.approx(figures["skfuzzy_single_us"] / figures["single_us"])
    assert any("skfuzzy" in line for line in lines)
    json.dumps(figures)


def test_infer_plot_draws_the_aggregated_sets(tmp_path, capsys):
    png = tmp_path / "inference.png"
    assert main(["infer", "--length", "192", "--diameter", "61", "--clearance", "0.1", "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
