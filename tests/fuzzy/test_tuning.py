"""Tuning from trials recovers a known rule base from a perturbed start."""
import csv

import numpy as np
import pytest

from fuzzy import RuleBase, RuleBaseError, insertion_rulebase, load_spec
from fuzzy.io import INSERTION_FILE
from fuzzy.spec import RuleBaseSpec
from fuzzy.tuning import fit, read_trials


def trials_from(rb: RuleBase, n: int, seed: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(seed)
    X = {k: rng.uniform(*rb.ranges[k], n) for k in rb.input_names}
    return {**X, **rb.infer_batch(X)}


def perturbed(spec: RuleBaseSpec, variables, seed: int, rel: float) -> RuleBaseSpec:
    rng = np.random.default_rng(seed)
    data = spec.model_dump()
    for v in data["inputs"] + data["outputs"]:
        if v["name"] not in variables:
            continue
        span = v["universe"][1] - v["universe"][0]
        for s in v["sets"]:
            s["params"][0] *= 1 + rng.uniform(-rel, rel)
            s["params"][1] += rng.uniform(-rel, rel) * 0.15 * span  # small enough to keep the order
    return RuleBaseSpec.model_validate(data)


def known_spec(y_centres=(20.0, 50.0, 80.0), weights=None) -> RuleBaseSpec:
    """A 2-input, 9-rule base whose every set is well excited by uniform trials."""
    def g(s, c):
        return {"mf": "gaussmf", "params": [s, c]}

    names = ["low", "mid", "high"]
    table = {("low", "low"): "low", ("low", "mid"): "low", ("low", "high"): "mid", ("mid", "low"): "low",
             ("mid", "mid"): "mid", ("mid", "high"): "high", ("high", "low"): "mid", ("high", "mid"): "high",
             ("high", "high"): "high"}
    weights = weights or [1.0] * 9
    return RuleBaseSpec.model_validate({
        "name": "known", "resolution": 201,
        "inputs": [
            {"name": "x", "universe": [0, 10],
             "sets": [{"name": n, **g(s, c)} for n, s, c in zip(names, [1.5, 1.2, 1.8], [1.5, 5.0, 8.0])]},
            {"name": "z", "universe": [0, 1],
             "sets": [{"name": n, **g(s, c)} for n, s, c in zip(names, [0.15, 0.12, 0.2], [0.2, 0.5, 0.85])]}],
        "outputs": [{"name": "y", "universe": [0, 100],
                     "sets": [{"name": n, **g(s, c)} for n, s, c in zip(names, [10, 8, 12], y_centres)]}],
        "rules": [{"rule": f"if x is {a} and z is {b} then y is {o}", "weight": w}
                  for ((a, b), o), w in zip(table.items(), weights)]})


def test_fit_recovers_every_set_of_a_known_rule_base_from_a_perturbed_start():
    truth = known_spec()
    trials = trials_from(RuleBase(truth), 200, seed=1)
    start = perturbed(truth, ["x", "z", "y"], seed=3, rel=0.2)
    tuned, report = fit(start, trials, digits=None)
    assert report.converged and report.n_parameters == 18 and report.n_trials == 200
    assert report.rmse_before["y"] > 1.0 and report.rmse_after["y"] < 1e-6
    for name in ("x", "z", "y"):
        for t, s, r in zip(truth.variable(name).sets, start.variable(name).sets, tuned.variable(name).sets):
            assert s.params != pytest.approx(t.params, rel=1e-2)  # the start really was off
            assert r.params == pytest.approx(t.params, rel=1e-6)
    assert [r.rule for r in tuned.rules] == [r.rule for r in truth.rules]  # rules stay readable text


def test_fit_recovers_rule_weights():
    true_weights = [1.0, 0.5, 0.8, 1.0, 0.6, 0.9, 0.7, 1.0, 0.4]
    truth = known_spec(weights=true_weights)
    trials = trials_from(RuleBase(truth), 200, seed=5)
    tuned, report = fit(known_spec(weights=[0.75] * 9), trials, variables=[], weights=True, digits=None)
    assert report.n_parameters == 9
    assert [r.weight for r in tuned.rules] == pytest.approx(true_weights, abs=1e-4)


def test_fit_keeps_sets_in_order_even_when_the_data_asks_for_a_swap():
    swapped = known_spec(y_centres=(20.0, 80.0, 50.0))  # 'mid' above 'high'
    trials = trials_from(RuleBase(swapped), 120, seed=2)
    tuned, report = fit(known_spec(), trials, variables=["y"])
    centres = [s.params[1] for s in tuned.variable("y").sets]
    assert centres == sorted(centres)
    assert report.rmse_after["y"] < report.rmse_before["y"]


def test_fit_on_the_insertion_rule_base_recovers_its_behaviour(tmp_path):
    truth = insertion_rulebase()
    trials = trials_from(truth, 120, seed=2)
    outputs = ["insertion_force", "dither_amplitude"]
    start = perturbed(truth.spec, outputs, seed=4, rel=0.25)
    tuned, report = fit(start, trials, variables=outputs)  # rounded to 4 digits, as written to a file
    held_out = trials_from(truth, 300, seed=8)
    pred = RuleBase(tuned).infer_batch({k: held_out[k] for k in truth.input_names})
    for name in outputs:
        span = np.ptp(truth.spec.variable(name).universe)
        assert report.rmse_before[name] > 10 * report.rmse_after[name]
        assert np.sqrt(np.mean((pred[name] - held_out[name]) ** 2)) < 1e-3 * span
    assert tuned.variable("length") == start.variable("length")  # untouched variables stay
    force_centres = [s.params[1] for s in tuned.variable("insertion_force").sets]
    assert force_centres == sorted(force_centres, reverse=True)  # written very_small (near 0) first


def test_read_trials_drops_failures_and_names_bad_cells(tmp_path):
    spec = load_spec(INSERTION_FILE)
    good = tmp_path / "trials.csv"
    with good.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["length", "diameter", "clearance", "insertion_force", "dither_amplitude", "success"])
        w.writerow([192, 61, 0.1, -31.1, 1.13, "true"])
        w.writerow([192, 75.5, 0.08, -33.5, 1.33, "1"])
        w.writerow([100, 50, 0.2, -5.0, 0.1, "false"])
    t = read_trials(good, spec)
    assert t["diameter"].tolist() == [61.0, 75.5]
    bad = tmp_path / "bad.csv"
    bad.write_text("length,diameter,clearance,insertion_force,dither_amplitude\n192,sixty,0.1,-31,1.1\n")
    with pytest.raises(RuleBaseError, match=r"bad.csv:2: column 'diameter' is not a number"):
        read_trials(bad, spec)
    missing = tmp_path / "missing.csv"
    missing.write_text("length,diameter\n1,2\n")
    with pytest.raises(RuleBaseError, match="missing column"):
        read_trials(missing, spec)
    with pytest.raises(ValueError, match="clearance"):
        fit(spec, {**t, "clearance": np.array([0.1, 0.9])})
