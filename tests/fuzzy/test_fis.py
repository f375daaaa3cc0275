"""MATLAB .fis import and export."""
import numpy as np
import pytest

from fuzzy import RuleBase, RuleBaseError, dump_yaml, insertion_rulebase, load_rulebase, load_spec, save_spec
from fuzzy.io import INSERTION_FILE
from fuzzy.fis import spec_from_fis, spec_to_fis

MATLAB_WRITTEN = """[System]
Name='tipper'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='service'
Range=[0 10]
NumMFs=3
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 5]
MF3='excellent':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[0 0 1 3]
MF2='very tasty':'trapmf',[7 9 10 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=3
MF1='cheap':'trimf',[0 5 10]
MF2='average':'trimf',[10 15 20]
MF3='generous':'trimf',[20 25 30]

[Rules]
1 1, 1 (1) : 2
2 0, 2 (1) : 1
3 -1, 3 (0.5) : 1
"""


def test_imports_a_matlab_file_with_or_not_weights_and_spaced_names():
    spec = spec_from_fis(MATLAB_WRITTEN)
    assert spec.name == "tipper" and [v.name for v in spec.inputs] == ["service", "food"]
    assert spec.inputs[1].sets[1].name == "very_tasty"
    assert [r.rule for r in spec.rules] == [
        "if service is poor or food is rancid then tip is cheap",
        "if service is good then tip is average",
        "if service is excellent and food is not rancid then tip is generous"]
    assert [r.weight for r in spec.rules] == [1.0, 1.0, 0.5]
    rb = RuleBase(spec)
    y = rb.infer({"service": 10.0, "food": 10.0}).outputs["tip"]
    assert 20 < y < 30
    # names become identifiers ('very tasty' -> very_tasty); otherwise the file is already canonical
    assert spec_to_fis(spec) == MATLAB_WRITTEN.replace("'very tasty'", "'very_tasty'")


def test_insertion_round_trip_through_fis(tmp_path):
    original = insertion_rulebase()
    path = save_spec(original.spec, tmp_path / "insertion.fis")
    text = path.read_text()
    assert text.startswith("[System]\nName='insertion'\nType='mamdani'")
    assert "NumRules=21" in text and "[Input3]" in text and "[Output2]" in text
    assert "5 0 -5, 5 0 (1) : 1" in text  # NOT as a negative index
    back = load_rulebase(path)
    assert spec_to_fis(back.spec) == text
    for a, b in zip(original.spec.inputs + original.spec.outputs, back.spec.inputs + back.spec.outputs):
        assert (a.name, a.universe, a.sets) == (b.name, b.universe, b.sets)
    assert [r.weight for r in back.spec.rules] == [r.weight for r in original.spec.rules]
    def meaning(rb):  # .fis lists clauses in input order; the meaning is the same
        return [(frozenset(r.antecedents), r.connective, frozenset(r.consequents)) for r in rb.parsed]

    assert meaning(back) == meaning(original)
    rng = np.random.default_rng(5)
    X = {k: rng.uniform(*original.ranges[k], 500) for k in original.input_names}
    for o in original.output_names:
        assert np.array_equal(original.infer_batch(X)[o], back.infer_batch(X)[o])
    # and to YAML and back
    yaml_path = save_spec(back.spec, tmp_path / "from_fis.yaml")
    assert load_spec(yaml_path) == back.spec


@pytest.mark.parametrize("edit,match", [
    (("Type='mamdani'", "Type='sugeno'"), "Type='sugeno' is not supported"),
    (("DefuzzMethod='centroid'", "DefuzzMethod='bisector'"), "DefuzzMethod"),
    (("'gaussmf',[1.5 0]", "'sigmf',[1.5 0]"), "'sigmf' is not supported"),
    (("2 0, 2 (1) : 1", "2 0 0, 2 (1) : 1"), "expected 2 and 1"),
    (("2 0, 2 (1) : 1", "4 0, 2 (1) : 1"), "no membership function 4"),
    (("2 0, 2 (1) : 1", "2 0 2 (1) 1"), "cannot read rule"),
    (("NumMFs=2", "NumMFs=3"), "NumMFs=3"),
])
def test_bad_fis_files_fail_with_a_clear_error(edit, match):
    with pytest.raises(RuleBaseError, match=match):
        spec_from_fis(MATLAB_WRITTEN.replace(*edit))


def test_yaml_writer_round_trips_and_loader_names_errors(tmp_path):
    spec = load_spec(INSERTION_FILE)
    path = save_spec(spec, tmp_path / "copy.yaml")
    assert load_spec(path) == spec
    assert "reason:" in path.read_text() and path.read_text() == dump_yaml(spec)
    bad = tmp_path / "bad.yaml"
    bad.write_text(path.read_text().replace("universe: [0, 400]", "universe: [400, 0]"))
    with pytest.raises(RuleBaseError, match=r"bad.yaml: invalid rule base:\n  inputs.0: .*'length'.*lo < hi"):
        load_spec(bad)
    with pytest.raises(RuleBaseError, match="cannot read rule base"):
        load_spec(tmp_path / "missing.yaml")
