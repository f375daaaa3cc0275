"""The planner keeps the hand-written rule base unless the cell configuration names another."""
import pytest

from assembly_service.planning import PlanningError, default_cell, load_package_dir, make_plan, precedence_graph
from fuzzy import dump_yaml, insertion_rulebase, load_rulebase

from tests.conftest import REPO_ROOT


@pytest.fixture(scope="module")
def compressor():
    pkg, meshes = load_package_dir(REPO_ROOT / "cad_samples" / "compressor" / "package")
    return pkg, meshes, precedence_graph(pkg, meshes)


def _forces(plan) -> dict[str, tuple[str, float, dict]]:
    return {e.task: (e.process_parameters.source, e.process_parameters.insertion_force, e.process_parameters.inputs_mm)
            for e in plan.entries if e.process_parameters is not None}


def test_the_default_cell_plans_with_the_hand_base(compressor):
    pkg, meshes, prec = compressor
    forces = _forces(make_plan(pkg, meshes, prec))
    hand = insertion_rulebase()
    assert len(forces) == 2
    for src, force, inputs in forces.values():
        assert src == "fuzzy.insertion_rulebase"
        assert force == pytest.approx(hand.infer(inputs).outputs["insertion_force"])


def test_a_cell_that_names_a_rule_base_plans_with_it(compressor, tmp_path):
    pkg, meshes, prec = compressor
    data = insertion_rulebase().spec.model_dump()
    for s in data["outputs"][0]["sets"]:  # every force set 10 N stronger
        s["params"][1] -= 10.0
    other = tmp_path / "stronger.yaml"
    other.write_text(dump_yaml(type(insertion_rulebase().spec).model_validate(data)))
    cell = default_cell().model_copy(update={"rulebase": str(other)})
    hand, named = _forces(make_plan(pkg, meshes, prec)), _forces(make_plan(pkg, meshes, prec, cell=cell))
    rb = load_rulebase(other)
    for task, (src, force, inputs) in named.items():
        assert src == str(other) and force < hand[task][1] - 5.0
        assert force == pytest.approx(rb.infer(inputs).outputs["insertion_force"])
    with pytest.raises(PlanningError, match="cell rulebase 'missing.yaml'"):
        make_plan(pkg, meshes, prec, cell=default_cell().model_copy(update={"rulebase": "missing.yaml"}))


def test_the_committed_tuned_base_is_named_relative_to_fuzzy(compressor):
    pkg, meshes, prec = compressor
    committed = REPO_ROOT / "fuzzy" / "insertion_tuned.yaml"
    header = committed.read_text().split("schema_version")[0]
    assert "assembly_service/campaigns/specs/tuning.yaml" in header and "seed 2018" in header and "Trials: " in header
    cell = default_cell().model_copy(update={"rulebase": "insertion_tuned.yaml"})
    tuned = load_rulebase(committed)
    for src, force, inputs in _forces(make_plan(pkg, meshes, prec, cell=cell)).values():
        assert src == "insertion_tuned.yaml"
        assert force == pytest.approx(tuned.infer(inputs).outputs["insertion_force"])
