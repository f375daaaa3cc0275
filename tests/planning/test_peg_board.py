"""The peg_board sample: four independent pegs of different clearances and one M8 screw."""
from __future__ import annotations

from assembly_service.planning import liaison_graph, make_plan, precedence_graph

TASKS = ["insert_peg_6", "insert_peg_10", "insert_peg_16", "insert_peg_20", "screw_m8_in"]


def test_peg_board_liaison_is_the_tasks_only(peg_board):
    pkg, meshes = peg_board
    g = liaison_graph(pkg, meshes)
    assert {(e.kind, e.a, e.b, e.task) for e in g.edges} == {
        ("task", "peg_6", "plate", "insert_peg_6"), ("task", "peg_10", "plate", "insert_peg_10"),
        ("task", "peg_16", "plate", "insert_peg_16"), ("task", "peg_20", "plate", "insert_peg_20"),
        ("task", "screw_m8", "plate", "screw_m8_in")}
    assert all(e.in_contact for e in g.edges)


def test_peg_board_has_no_precedence_and_120_orders(peg_board):
    pkg, meshes = peg_board
    g = precedence_graph(pkg, meshes)
    assert [n.task for n in g.nodes] == TASKS
    assert g.edges == [] and g.conflicts == [] and g.untasked_parts == []
    assert g.feasible_sequences == 120 and g.feasible_sequences_exact  # 5!: every order works


def test_peg_board_plan_selects_by_clearance_and_changes_tool_once(peg_board):
    pkg, meshes = peg_board
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes))
    # The screwdriver is the second tool: the screw goes last, so the tool changes once.
    assert plan.sequence == TASKS and plan.sequence_choice.tool_changes == 1
    by_task = {e.task: e for e in plan.entries}
    assert {t: e.skill for t, e in by_task.items()} == {
        "insert_peg_6": "grasp_and_insert",  # 0.02 mm
        "insert_peg_10": "grasp_and_insert",  # 0.05 mm
        "insert_peg_16": "grasp_and_insert",  # 0.10 mm
        "insert_peg_20": "grasp_and_insert_position",  # 0.50 mm
        "screw_m8_in": "grasp_and_screw"}
    screw = by_task["screw_m8_in"]
    assert screw.tool == "screwdriver" and screw.tool_change
    assert screw.tool_change_skill.name == "tool_change"
    assert screw.tool_change_skill.parameters["new_tool"] == "screwdriver"
    turn = screw.composed_skill.arguments("screw")
    assert turn["pitch"] == 0.00125 and turn["engagement_length"] == 0.016
    assert screw.process_parameters is None
    assert by_task["insert_peg_20"].process_parameters is not None  # fuzzy parameters for every insertion
    assert plan.warnings == []  # the default cell presents every part of both samples
