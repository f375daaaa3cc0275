"""Cross-check against scikit-fuzzy's ControlSystemSimulation, the reference engine.

Like with like (see fuzzy/reference.py): skfuzzy interpolates input memberships on the antecedent
grid (20 001 points here, so the formula and the grid agree to ~1e-9) and its centroid integrates the
piecewise-linear aggregate, where MATLAB sums the samples. So the engine's rule activations are
compared directly, its crisp outputs are compared through skfuzzy's centroid rule on the same output
discretization, and the MATLAB-centroid outputs are checked to stay close (a documented difference).
"""
import numpy as np
import pytest
from skfuzzy import control as ctrl

from fuzzy import RuleBase, RuleBaseSpec, insertion_rulebase
from fuzzy.reference import build_skfuzzy, infer_skfuzzy_convention

# skfuzzy 0.5 calls np.maximum(a, b, out) positionally, which numpy 2 deprecates
pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional arguments:DeprecationWarning")


def run_skfuzzy(system, rb, X, i):
    sim = ctrl.ControlSystemSimulation(system, cache=False)
    for k in rb.input_names:
        sim.input[k] = float(X[k][i])
    sim.compute()
    cuts = {}
    for cons in system.consequents:
        cuts[cons.label] = [term.membership_value[sim] for term in cons.terms.values()]
    return dict(sim.output), cuts


def cross_check(rb: RuleBase, n: int, seed: int):
    system = build_skfuzzy(rb.spec)
    rng = np.random.default_rng(seed)
    X = {k: rng.uniform(*rb.ranges[k], n) for k in rb.input_names}
    ours = infer_skfuzzy_convention(rb, X)
    our_cuts = rb.cuts_batch(X)
    matlab = rb.infer_batch(X)
    worst = {o: 0.0 for o in rb.output_names}
    worst_matlab = dict(worst)
    for i in range(n):
        out, cuts = run_skfuzzy(system, rb, X, i)
        for o in rb.output_names:
            ref = out[o]
            worst[o] = max(worst[o], abs(ours[o][i] - ref) / abs(ref))
            worst_matlab[o] = max(worst_matlab[o], abs(matlab[o][i] - ref) / abs(ref))
            n_sets = len(rb.spec.variable(o).sets)
            sk = np.array([np.nan if c is None else c for c in cuts[o]])
            used = ~np.isnan(sk)
            assert np.allclose(our_cuts[o][i, :n_sets][used], sk[used], rtol=1e-6, atol=1e-9)
    return worst, worst_matlab


def test_insertion_rule_base_agrees_with_skfuzzy_on_1000_random_inputs():
    worst, worst_matlab = cross_check(insertion_rulebase(), 1000, seed=7)
    assert max(worst.values()) < 1e-6, worst
    # MATLAB's discrete centroid differs from skfuzzy's piecewise-linear one by up to a few percent
    assert 1e-6 < max(worst_matlab.values()) < 0.05, worst_matlab


def test_or_not_weights_and_other_set_shapes_agree_with_skfuzzy():
    # set corners on the skfuzzy input grid, where its interpolation of trimf/trapmf is exact
    spec = RuleBaseSpec.model_validate({
        "name": "mixed", "resolution": 201,
        "inputs": [
            {"name": "u", "universe": [0, 10], "sets": [
                {"name": "lo", "mf": "trapmf", "params": [0, 0, 2, 5]},
                {"name": "mid", "mf": "trimf", "params": [2, 5, 8]},
                {"name": "hi", "mf": "gauss2mf", "params": [1.5, 7, 1.0, 8.5]}]},
            {"name": "v", "universe": [-1, 1], "sets": [
                {"name": "neg", "mf": "gaussmf", "params": [0.4, -1]},
                {"name": "pos", "mf": "gaussmf", "params": [0.5, 1]}]}],
        "outputs": [
            {"name": "p", "universe": [1, 3], "sets": [
                {"name": "a", "mf": "gaussmf", "params": [0.3, 1.2]},
                {"name": "b", "mf": "trimf", "params": [1.5, 2, 2.5]},
                {"name": "c", "mf": "gaussmf", "params": [0.4, 2.8]}]},
            {"name": "q", "universe": [10, 20], "sets": [
                {"name": "a", "mf": "gaussmf", "params": [2, 10]},
                {"name": "b", "mf": "gaussmf", "params": [2, 20]}]}],
        "rules": [
            {"rule": "if u is lo or v is neg then p is a and q is a"},
            {"rule": "if u is mid and v is not neg then p is b", "weight": 0.6},
            {"rule": "if u is not lo and v is pos then p is c and q is b", "weight": 0.9},
            {"rule": "if u is hi then q is b", "weight": 0.5},
        ]})
    worst, _ = cross_check(RuleBase(spec), 1000, seed=11)
    assert max(worst.values()) < 1e-6, worst


def test_skfuzzy_single_inference_matches_engine_point():
    rb = insertion_rulebase()
    system = build_skfuzzy(rb.spec)
    X = {"length": np.array([192.0]), "diameter": np.array([61.0]), "clearance": np.array([0.1])}
    out, _ = run_skfuzzy(system, rb, X, 0)
    ours = infer_skfuzzy_convention(rb, X)
    for o in rb.output_names:
        assert ours[o][0] == pytest.approx(out[o], rel=1e-6)
