"""The packaged insertion rule base: the paper's structure, its five rules, Table II and monotonicity."""
import numpy as np
import pytest

from fuzzy import insertion_rulebase
from fuzzy.io import INSERTION_FILE

PUBLISHED = [
    "if diameter is small then insertion force is large",
    "if clearance is medium then insertion force is medium",
    "if length is long then insertion force is small",
    "if clearance is very small then dither amplitude is very large",
    "if diameter is small and length is long then dither amplitude is medium",
]
TABLE_II = [  # paper 4, Table II: (length, diameter, clearance) mm -> force N, dither N*m
    ((192.0, 61.0, 0.10), -31.1, 1.13),
    ((192.0, 75.5, 0.08), -33.5, 1.33),
]


def test_structure_follows_the_paper():
    rb = insertion_rulebase()
    spec = rb.spec
    assert rb.input_names == ["length", "diameter", "clearance"]
    assert rb.output_names == ["insertion_force", "dither_amplitude"]
    assert {v.name: v.unit for v in spec.inputs + spec.outputs} == {
        "length": "mm", "diameter": "mm", "clearance": "mm", "insertion_force": "N", "dither_amplitude": "N*m"}
    for v in spec.inputs + spec.outputs:
        assert len(v.sets) == 5 and all(s.mf == "gaussmf" for s in v.sets), v.name
        centres = [s.params[1] for s in v.sets]
        assert centres == sorted(centres, reverse=v.name == "insertion_force"), v.name
    assert len(spec.rules) == 21
    texts = [r.rule for r in spec.rules]
    assert texts[:5] == PUBLISHED
    others = spec.rules[5:]
    assert len(others) == 16 and all(r.reason and len(r.reason) > 20 for r in others)
    assert any(c.negated for r in rb.parsed for c in r.antecedents)  # NOT is used
    assert any(r.weight < 1 for r in spec.rules)  # so are weights
    assert INSERTION_FILE.read_text().count("reason:") == 16


@pytest.mark.parametrize("inputs,force,dither", TABLE_II)
def test_reproduces_table_ii_within_3_percent(inputs, force, dither):
    rb = insertion_rulebase()
    res = rb.infer(dict(zip(rb.input_names, inputs)))
    assert res.outputs["insertion_force"] == pytest.approx(force, rel=0.03)
    assert res.outputs["dither_amplitude"] == pytest.approx(dither, rel=0.03)
    assert res.outputs["insertion_force"] < 0  # negative pushes the peg in
    batch = rb.infer_batch({n: [v] for n, v in zip(rb.input_names, inputs)})
    assert batch["insertion_force"][0] == pytest.approx(res.outputs["insertion_force"], rel=1e-12)


def test_dither_never_increases_with_clearance_on_a_grid():
    rb = insertion_rulebase()
    L, D, C = np.meshgrid(np.linspace(0, 400, 41), np.linspace(0, 150, 31), np.linspace(0, 0.5, 201), indexing="ij")
    dither = rb.infer_batch({"length": L.ravel(), "diameter": D.ravel(), "clearance": C.ravel()})[
        "dither_amplitude"].reshape(L.shape)
    rises = np.diff(dither, axis=2)
    assert rises.max() <= 1e-12, f"dither rises by {rises.max():.3g} somewhere along clearance"
    # and it really depends on clearance: tight fits get much more dither than loose ones
    assert (dither[..., 0] - dither[..., -1]).min() > 0.5


def test_out_of_universe_inputs_raise():
    rb = insertion_rulebase()
    with pytest.raises(ValueError, match="clearance"):
        rb.infer({"length": 192.0, "diameter": 61.0, "clearance": 0.9})
