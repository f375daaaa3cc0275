"""Plans: sequence cost, skill selection rules, application and fuzzy process parameters, bound machines."""
from __future__ import annotations

import numpy as np
import pytest

from assembly_service.planning import (CellConfig, Plan, PlanningError, SkillSelectionRules, default_cell,
                                       generated_stack, make_plan, precedence_graph)
from assembly_service.planning.sequence import choose_sequence
from assembly_service.execution.world import world_model
from assembly_service.planning.skills import ATOMIC_SKILLS
from fuzzy import insertion_rulebase
from tests.planning.builders import rebuild



@pytest.fixture(scope="module")
def compressor_plan(compressor):
    pkg, meshes = compressor
    return make_plan(pkg, meshes, precedence_graph(pkg, meshes))


def test_compressor_sequence_and_skills(compressor_plan):
    plan = compressor_plan
    assert plan.sequence == ["insert_littlerotor", "insert_bigrotor", "place_lid"]
    assert plan.sequence_choice.optimal and plan.sequence_choice.tool_changes == 0
    assert plan.sequence_choice.reorientations == 0 and plan.feasible_sequences == 2
    skills = {e.task: e.skill for e in plan.entries}
    assert skills == {"insert_littlerotor": "grasp_and_insert", "insert_bigrotor": "grasp_and_insert",
                      "place_lid": "grasp_and_place"}
    rotor = plan.entries[0]
    assert rotor.atomic_skills == ["move_cartesian_symmetric", "guarded_cartesian", "cylinder_insert"]
    assert rotor.selection.values["tight"] is True and "clearance 0.100 mm" in rotor.selection.reason
    assert "axisymmetric" in rotor.selection.reason
    lid = plan.entries[2]
    assert lid.atomic_skills == ["move_cartesian", "guarded_cartesian"] and lid.process_parameters is None
    assert plan.warnings == []


def test_compressor_fuzzy_parameters_are_in_the_plan(compressor_plan):
    expected = {"insert_littlerotor": {"length": 192.0, "diameter": 61.0, "clearance": 0.1},
                "insert_bigrotor": {"length": 192.0, "diameter": 75.5, "clearance": 0.08}}
    for e in compressor_plan.entries[:2]:
        p = e.process_parameters
        assert p is not None and p.out_of_universe == []
        assert p.inputs_mm == pytest.approx(expected[e.task])
        direct = insertion_rulebase().infer(expected[e.task])
        assert p.insertion_force == pytest.approx(direct.outputs["insertion_force"])
        assert p.dither_amplitude == pytest.approx(direct.outputs["dither_amplitude"])
        assert [f.strength for f in p.firing] == pytest.approx([f.strength for f in direct.firing])
        assert any(f.strength > 0 for f in p.firing) and all(f.text for f in p.firing)
        machine = e.composed_skill
        assert machine.state("insert").skill == "cylinder_insert"
        insert = machine.arguments("insert")
        assert insert["insertion_force"] == p.insertion_force
        assert insert["dither_amplitude"] == p.dither_amplitude
        assert insert["depth"] == pytest.approx(0.191)  # the task frame's CAD seat: 192 mm less the 1 mm tip chamfer


def test_compressor_machines_reference_frames_by_name(compressor_plan, compressor):
    pkg, _ = compressor
    cell = default_cell()
    rotor = compressor_plan.entries[0]
    machine = rotor.composed_skill
    assert machine.name == "grasp_and_insert" and machine.unbound() == []
    assert [s.name for s in machine.states] == ["pregrasp", "grasp", "close", "postgrasp", "clearance", "prehole",
                                                "approach", "insert", "seat", "release", "retract"]
    assert [s.skill for s in machine.states] == [
        "move_cartesian", "move_cartesian", "close_gripper", "move_cartesian", "move_cartesian", "move_cartesian",
        "guarded_cartesian",
        "cylinder_insert", "guarded_cartesian", "open_gripper", "move_cartesian"]
    assert machine.parameters["symmetric"] is True
    app = rotor.application_parameters
    assert app.grasp_frame == "small_rotor_grasp" and app.presentation_frame == "feeder_small_rotor"
    assert app.tcp_frame == "gripper_tcp" and app.symmetry_frame == "small_rotor_body"
    # The grasp frame's approach is -z (down onto the rotor's top): the TCP points down and pregrasp is above.
    from skills.world import pose_matrix

    assert app.grasp_approach == pytest.approx([0.0, 0.0, -1.0])
    pre = pose_matrix(app.pregrasp_tcp_pose.xyz, app.pregrasp_tcp_pose.wxyz)
    assert app.pregrasp_tcp_pose.relative_to == "small_rotor_grasp"
    assert pre[:3, 3] == pytest.approx([0.0, 0.0, 0.05]) and pre[:3, 2] == pytest.approx([0.0, 0.0, -1.0])
    assert app.retract_tcp_pose.xyz == pytest.approx([0.0, 0.0, 0.05]) and app.grasp_tcp_pose.xyz == pytest.approx([0, 0, 0])
    # The task frame (peg tip, z down) sits 191 mm deep in the bore (mouth frame, z up) when assembled;
    # the prehole pose is that backed off by insertion length + stand-off along the axis.
    assert app.assembled_pose.xyz == pytest.approx([0.0, 0.0, -0.191], abs=1e-9)
    assert app.prehole_pose.xyz == pytest.approx([0.0, 0.0, 0.021], abs=1e-9)
    back = np.asarray(app.assembled_pose.xyz) - np.asarray(app.prehole_pose.xyz)
    assert back == pytest.approx(np.asarray(app.direction_in_fixed_frame) * (0.192 + 0.02), abs=1e-9)
    assert machine.arguments("pregrasp")["offset"] == app.pregrasp_tcp_pose.model_dump(include={"xyz", "wxyz"})
    assert machine.arguments("prehole")["goal"] == "housing_small_bore"
    world = world_model(pkg, cell, None)
    for e in compressor_plan.entries:
        e.composed_skill.check_frames(world.frame_names())  # every frame resolves against the executor's world


def test_plan_round_trips_through_json(compressor_plan):
    again = Plan.model_validate_json(compressor_plan.model_dump_json())
    assert again == compressor_plan


def _with_clearance(pkg, task: str, peg: float, hole: float):
    tasks = []
    for t in pkg.tasks:
        d = t.model_dump(mode="json")
        if t.name == task:
            d["parameters"].update(peg_diameter=peg, hole_diameter=hole, clearance=hole - peg)
        tasks.append(d)
    return rebuild(pkg, tasks=tasks)


def test_large_clearance_selects_position_control_and_says_why(compressor):
    pkg, meshes = compressor
    loose = _with_clearance(pkg, "insert_littlerotor", 0.061, 0.0616)  # 0.6 mm on 61.6 mm: ratio 0.0097
    plan = make_plan(loose, meshes, precedence_graph(pkg, meshes))
    e = next(x for x in plan.entries if x.task == "insert_littlerotor")
    assert e.skill == "grasp_and_insert_position"
    assert e.atomic_skills == ["move_cartesian_symmetric", "guarded_cartesian", "move_cartesian"]
    assert e.selection.values["tight"] is False and "position control" in e.selection.reason
    insert = e.composed_skill.state("insert")
    assert e.composed_skill.name == "grasp_and_insert_position" and insert.skill == "move_cartesian"
    assert e.composed_skill.arguments(insert)["offset"] == e.application_parameters.assembled_pose.model_dump(
        include={"xyz", "wxyz"})
    # The thresholds are configurable: a looser rule sends the same task back to force control.
    rules = SkillSelectionRules(tight_clearance=1e-3)
    plan = make_plan(loose, meshes, precedence_graph(pkg, meshes), rules=rules)
    assert next(x for x in plan.entries if x.task == "insert_littlerotor").skill == "grasp_and_insert"


def test_symmetric_moves_can_be_switched_off(compressor):
    pkg, meshes = compressor
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes), rules=SkillSelectionRules(use_symmetric_moves=False))
    assert all(e.composed_skill.parameters["symmetric"] is False for e in plan.entries)


def test_fuzzy_input_outside_its_universe_is_reported(compressor):
    pkg, meshes = compressor
    huge = _with_clearance(pkg, "insert_bigrotor", 0.0755, 0.0855)  # 10 mm clearance
    plan = make_plan(huge, meshes, precedence_graph(pkg, meshes))
    p = next(x for x in plan.entries if x.task == "insert_bigrotor").process_parameters
    [o] = p.out_of_universe
    assert o.variable == "clearance" and o.value == pytest.approx(10.0) and o.used == o.universe[1]
    assert p.inputs_mm["clearance"] == pytest.approx(10.0)
    assert any("insert_bigrotor" in w and "outside the universe" in w for w in plan.warnings)


def _two_tool_cell() -> CellConfig:
    doc = default_cell().model_dump(mode="json")
    doc["tools"][0]["task_types"] = ["insert"]
    doc["tools"].append({"name": "lid_gripper", "kind": "gripper", "tcp_frame": "lid_gripper_tcp",
                         "stand_frame": "stand_lid_gripper", "task_types": ["place"], "max_opening": 0.3})
    doc["frames"].append({"name": "stand_lid_gripper",
                          "pose": {"relative_to": "tool_stand", "xyz": [0.2, 0, 0], "wxyz": [1, 0, 0, 0]}})
    return CellConfig.model_validate(doc)


def test_tool_change_machine_where_the_cell_has_several_tools(compressor):
    pkg, meshes = compressor
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes), cell=_two_tool_cell())
    assert [e.tool for e in plan.entries] == ["parallel_gripper", "parallel_gripper", "lid_gripper"]
    assert [e.tool_change for e in plan.entries] == [False, False, True]
    lid = plan.entries[2]
    change = lid.tool_change_skill
    assert change is not None and change.name == "tool_change" and plan.entries[0].tool_change_skill is None
    assert (change.parameters["old_tool"], change.parameters["new_tool"]) == ("parallel_gripper", "lid_gripper")
    assert change.parameters["new_stand"] == "stand_lid_gripper"
    assert lid.application_parameters.tcp_frame == "lid_gripper_tcp"
    assert plan.sequence_choice.tool_changes == 1


def test_sequence_cost_prefers_fewer_tool_changes_then_reorientations():
    down, side = (0.0, 0.0, -1.0), (1.0, 0.0, 0.0)
    tasks = ["a", "b", "c", "d"]
    tools = {"a": "g1", "b": "g2", "c": "g1", "d": "g2"}
    dirs = {"a": down, "b": down, "c": side, "d": down}
    free = choose_sequence(tasks, set(), tools, dirs, "g1")
    # The g1 tasks first (one tool change), and c (the only sideways task) first so it costs no reorientation.
    assert free.tool_changes == 1 and free.optimal
    assert free.order == ["c", "a", "b", "d"] and free.reorientations == 1
    # c after b and d: two tool changes are unavoidable; of the (2, 1) orders the earliest-in-package wins.
    forced = choose_sequence(tasks, {("b", "c"), ("d", "c")}, tools, dirs, "g1")
    assert forced.order == ["a", "b", "d", "c"] and forced.tool_changes == 2 and forced.reorientations == 1
    # Same tools everywhere: reorientations decide, then package order.
    same = choose_sequence(tasks, set(), dict.fromkeys(tasks, "g1"), dirs, "g1")
    assert same.order == ["a", "b", "d", "c"] and same.reorientations == 1 and same.tool_changes == 0
    # Above the exact limit a greedy pass still respects the precedences.
    greedy = choose_sequence(tasks, {("c", "a")}, tools, dirs, "g1", exact_limit=2)
    assert not greedy.optimal and greedy.order.index("c") < greedy.order.index("a")


def test_generated_stack_plan_uses_the_fallback_presentation_and_warns():
    pkg, meshes, truth = generated_stack(7)
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes))
    order = plan.sequence
    assert all(order.index(a) < order.index(b) for a, b in truth)
    assert {e.application_parameters.presentation_frame for e in plan.entries} == {"presentation_area"}
    assert any("presentation_area" in w for w in plan.warnings)


def test_cell_without_presentation_names_the_part():
    pkg, meshes, _ = generated_stack(3)
    doc = default_cell().model_dump(mode="json")
    doc["fallback_presentation"] = None
    with pytest.raises(PlanningError, match="part 'plate_1'"):
        make_plan(pkg, meshes, precedence_graph(pkg, meshes), cell=CellConfig.model_validate(doc))


def test_cell_rejects_unknown_frames():
    doc = default_cell().model_dump(mode="json")
    doc["tools"][0]["stand_frame"] = "nowhere"
    with pytest.raises(ValueError, match="stand_frame 'nowhere'"):
        CellConfig.model_validate(doc)
    doc = default_cell().model_dump(mode="json")
    doc["initial_tool"] = "hammer"
    with pytest.raises(ValueError, match="initial_tool 'hammer'"):
        CellConfig.model_validate(doc)


def test_rules_reject_unknown_skills_and_atoms_are_known():
    from assembly_service.planning.skills import COMPOSED_SKILLS

    with pytest.raises(ValueError, match="is not a composed skill"):
        SkillSelectionRules(candidates={"insert": ["grasp_and_wiggle"]})
    assert all(a in ATOMIC_SKILLS for atoms in COMPOSED_SKILLS.values() for a in atoms)


def test_candidates_restrict_what_the_rules_may_choose(compressor):
    pkg, meshes = compressor
    rules = SkillSelectionRules(candidates={"insert": ["grasp_and_insert_position"], "place": ["grasp_and_place"]})
    with pytest.raises(PlanningError, match="'grasp_and_insert', which is not among the candidates"):
        make_plan(pkg, meshes, precedence_graph(pkg, meshes), rules=rules)
    with pytest.raises(PlanningError, match="no candidate composed skills for type 'place'"):
        make_plan(pkg, meshes, precedence_graph(pkg, meshes),
                  rules=SkillSelectionRules(candidates={"insert": ["grasp_and_insert"]}))


def test_precedence_of_another_assembly_is_refused(compressor):
    pkg, meshes = compressor
    other, other_meshes, _ = generated_stack(3)
    with pytest.raises(PlanningError, match="not of assembly"):
        make_plan(pkg, meshes, precedence_graph(other, other_meshes))
