"""The engine's MATLAB semantics, checked against hand computation and skfuzzy's own set functions."""
import dataclasses
import json
import math

import numpy as np
import pytest
import skfuzzy
from pydantic import TypeAdapter

from fuzzy import InferenceResult, OutOfRangeError, RuleBase, RuleBaseError, RuleBaseSpec
from fuzzy.engine import BATCH_CHUNK
from fuzzy.membership import gauss2mf, gaussmf, trapmf, trimf


def test_membership_functions_match_matlab_formulas_and_skfuzzy():
    x = np.linspace(-2, 12, 1401)
    assert np.allclose(gaussmf(x, 1.5, 4.0), np.exp(-((x - 4.0) ** 2) / (2 * 1.5 ** 2)))
    assert np.allclose(gaussmf(x, 1.5, 4.0), skfuzzy.gaussmf(x, 4.0, 1.5))
    assert np.allclose(trimf(x, 1, 4, 9), skfuzzy.trimf(x, [1, 4, 9]))
    assert np.allclose(trapmf(x, 0, 2, 5, 9), skfuzzy.trapmf(x, [0, 2, 5, 9]))
    assert np.allclose(gauss2mf(x, 1.0, 3.0, 2.0, 6.0), skfuzzy.gauss2mf(x, 3.0, 1.0, 6.0, 2.0))
    # MATLAB's gauss2mf with c1 > c2 peaks below 1; shoulders of trimf/trapmf may be vertical
    assert gauss2mf(np.array([4.5]), 1.0, 5.0, 1.0, 4.0)[0] < 1.0
    assert trimf(np.array([0.0, 1.0, 2.0]), 0, 0, 2).tolist() == [1.0, 0.5, 0.0]
    assert trapmf(np.array([5.0, 5.5]), 0, 1, 5, 5).tolist() == [1.0, 0.0]


def spec(rules, resolution=11, **extra) -> RuleBaseSpec:
    return RuleBaseSpec.model_validate({
        "name": "toy", "resolution": resolution,
        "inputs": [
            {"name": "a", "unit": "mm", "universe": [0, 10], "sets": [
                {"name": "low", "mf": "trimf", "params": [0, 0, 10]},
                {"name": "high", "mf": "trimf", "params": [0, 10, 10]}]},
            {"name": "b", "unit": "mm", "universe": [0, 10], "sets": [
                {"name": "low", "mf": "trimf", "params": [0, 0, 10]},
                {"name": "high", "mf": "trimf", "params": [0, 10, 10]}]}],
        "outputs": [{"name": "y", "unit": "N", "universe": [0, 10], "sets": [
            {"name": "small", "mf": "trimf", "params": [0, 0, 10]},
            {"name": "big", "mf": "trimf", "params": [0, 10, 10]}]}],
        "rules": rules, **extra})


def matlab_reference(a, b, rules):
    """Hand-written MATLAB Mamdani for the toy: min/max, min implication, max aggregation, discrete centroid."""
    mu = {("a", "low"): 1 - a / 10, ("a", "high"): a / 10, ("b", "low"): 1 - b / 10, ("b", "high"): b / 10}
    y = np.linspace(0, 10, 11)
    curves = {"small": 1 - y / 10, "big": y / 10}
    agg = np.zeros_like(y)
    for clauses, conn, out, neg_out, w in rules:
        degs = [1 - mu[(v, s)] if neg else mu[(v, s)] for v, s, neg in clauses]
        fire = (min(degs) if conn == "and" else max(degs)) * w
        curve = 1 - curves[out] if neg_out else curves[out]
        agg = np.maximum(agg, np.minimum(fire, curve))
    return float((agg * y).sum() / agg.sum())


RULES_TEXT = [
    {"rule": "if a is low and b is low then y is small"},
    {"rule": "if a is high or b is high then y is big", "weight": 0.7},
    {"rule": "if a is not high and b is high then y is not small", "weight": 0.4},
]
RULES_REF = [
    ([("a", "low", False), ("b", "low", False)], "and", "small", False, 1.0),
    ([("a", "high", False), ("b", "high", False)], "or", "big", False, 0.7),
    ([("a", "high", True), ("b", "high", False)], "and", "small", True, 0.4),
]


@pytest.mark.parametrize("a,b", [(0, 0), (2.5, 7.5), (10, 3), (6.2, 1.7), (5, 5)])
def test_single_inference_equals_hand_computed_matlab_mamdani(a, b):
    rb = RuleBase(spec(RULES_TEXT))
    res = rb.infer({"a": a, "b": b})
    assert res.outputs["y"] == pytest.approx(matlab_reference(a, b, RULES_REF), rel=1e-12)
    f = res.firing
    assert [r.index for r in f] == [0, 1, 2]
    assert f[0].strength == pytest.approx(min(1 - a / 10, 1 - b / 10))
    assert f[1].strength == pytest.approx(max(a / 10, b / 10))
    assert f[1].activation == pytest.approx(0.7 * f[1].strength)
    assert f[2].strength == pytest.approx(min(1 - a / 10, b / 10))


def test_batch_equals_single_and_chunks_consistently():
    rb = RuleBase(spec(RULES_TEXT))
    rng = np.random.default_rng(3)
    n = BATCH_CHUNK * 2 + 17  # crosses chunk boundaries
    a, b = rng.uniform(0, 10, n), rng.uniform(0, 10, n)
    batch = rb.infer_batch({"a": a, "b": b})["y"]
    for i in rng.choice(n, 40, replace=False):
        assert batch[i] == pytest.approx(rb.infer({"a": a[i], "b": b[i]}).outputs["y"], rel=1e-12)
    strengths = rb.strengths_batch({"a": a[:5], "b": b[:5]})
    assert strengths.shape == (5, 3)


def test_no_rule_fires_gives_the_universe_midpoint_like_matlab():
    rb = RuleBase(spec([{"rule": "if a is high and b is high then y is big"}]))
    assert rb.infer({"a": 0.0, "b": 4.0}).outputs["y"] == 5.0
    assert rb.infer_batch({"a": [0.0, 10.0], "b": [4.0, 10.0]})["y"][0] == 5.0


def test_out_of_range_raises_naming_variable_value_and_range_or_clamps_and_flags():
    rb = RuleBase(spec(RULES_TEXT))
    with pytest.raises(OutOfRangeError) as err:
        rb.infer({"a": 12.5, "b": 1.0})
    e = err.value
    assert isinstance(e, ValueError)
    assert (e.variable, e.value, e.range) == ("a", 12.5, (0.0, 10.0))
    assert "'a'" in str(e) and "12.5" in str(e) and "[0, 10]" in str(e)
    res = rb.infer({"a": 12.5, "b": -1.0}, clamp=True)
    assert res.clamped == ["a", "b"] and res.inputs == {"a": 10.0, "b": 0.0}
    assert res.outputs == rb.infer({"a": 10.0, "b": 0.0}).outputs
    assert rb.infer({"a": 3.0, "b": 1.0}).clamped == []
    with pytest.raises(OutOfRangeError, match="'b'"):
        rb.infer_batch({"a": [1.0, 2.0], "b": [1.0, 11.0]})
    out = rb.infer_batch({"a": [1.0, 2.0], "b": [1.0, 11.0]}, clamp=True, with_clamped=True)
    assert out["clamped_b"].tolist() == [False, True] and out["clamped_a"].tolist() == [False, False]
    with pytest.raises(ValueError, match="NaN"):
        rb.infer({"a": math.nan, "b": 1.0})


def test_missing_and_unknown_inputs_are_named():
    rb = RuleBase(spec(RULES_TEXT))
    with pytest.raises(ValueError, match="missing input.*b"):
        rb.infer({"a": 1.0})
    with pytest.raises(ValueError, match="unknown input.*c"):
        rb.infer({"a": 1.0, "b": 1.0, "c": 2.0})
    with pytest.raises(ValueError, match="input 'b' must be a number, got 'wide'"):
        rb.infer({"a": 1.0, "b": "wide"})
    with pytest.raises(ValueError, match="differ in length"):
        rb.infer_batch({"a": [1.0, 2.0], "b": [1.0]})


def test_result_explains_itself_and_serializes_to_json():
    rb = RuleBase(spec(RULES_TEXT))
    res = rb.infer({"a": 2.0, "b": 6.0}, explain=True)
    agg = res.aggregated["y"]
    assert len(agg["universe"]) == len(agg["membership"]) == 11
    y, mu = np.array(agg["universe"]), np.array(agg["membership"])
    assert (mu * y).sum() / mu.sum() == pytest.approx(res.outputs["y"])
    doc = json.loads(json.dumps(res.to_dict()))
    assert doc["outputs"]["y"] == pytest.approx(res.outputs["y"])
    assert [r["rule"] for r in doc["rules"]] == [r["rule"] for r in RULES_TEXT]
    assert rb.infer({"a": 2.0, "b": 6.0}).aggregated is None
    # a plan can embed the result as it is: pydantic and dataclasses.asdict give the same plain fields
    dumped = TypeAdapter(InferenceResult).dump_python(res, mode="json")
    assert dumped == json.loads(json.dumps(dataclasses.asdict(res)))
    assert dumped["rules"] == [r["rule"] for r in RULES_TEXT] and dumped["weights"] == [1.0, 0.7, 0.4]
    assert TypeAdapter(InferenceResult).validate_python(dumped).firing == res.firing


def test_invalid_rule_bases_fail_with_the_element_named():
    with pytest.raises(ValueError, match=r"rules\[1\].*no set 'medium'"):
        spec([RULES_TEXT[0], {"rule": "if a is medium then y is big"}])
    with pytest.raises(ValueError, match="sigma must be > 0"):
        RuleBaseSpec.model_validate({"name": "x", "inputs": [{"name": "a", "universe": [0, 1], "sets": [
            {"name": "s", "params": [0, 0.5]}]}], "outputs": [], "rules": []})
    with pytest.raises(ValueError, match="lo < hi"):
        RuleBaseSpec.model_validate({"name": "x", "inputs": [{"name": "a", "universe": [1, 1], "sets": [
            {"name": "s", "params": [1, 0.5]}]}], "outputs": [], "rules": []})
    with pytest.raises(RuleBaseError, match="no rule concludes"):
        s = spec(RULES_TEXT).model_dump()
        s["outputs"].append({"name": "z", "universe": [0, 1], "sets": [{"name": "s", "params": [1, 0.5]}]})
        RuleBase(RuleBaseSpec.model_validate(s))
