"""The belt_drive sample: support precedence, holes on the moving parts, a through-shaft, a nut on a pin."""
from __future__ import annotations

import numpy as np
import pytest

from assembly_service.planning import make_plan, precedence_graph
from assembly_service.planning.geometry import pose_matrix
from tests.planning.test_precedence import _count_by_brute_recursion

# Worked out by hand from the model (cad_samples/belt_drive/generate.py): (before, after, reason, part).
# Blocking: the part of `after` is in the way when `before`'s part is taken off (removal = reverse of its assembly
# direction); support: `before` places the fixed part of `after`.
EXPECTED = {
    # the panels lift off the base (+z): the motor's shaft, the bearing, the shaft and the pin pass through them
    ("place_panel_left", "place_motor", "blocking", "motor"),
    ("place_panel_right", "insert_bearing", "blocking", "bearing"),
    ("place_panel_right", "insert_shaft", "blocking", "shaft"),
    ("place_panel_right", "insert_idler_pin", "blocking", "idler_pin"),
    # the bearing leaves forwards (-y): its flange meets the spacer and the pulley (the shaft's collar is behind it)
    ("insert_bearing", "insert_shaft_spacer", "blocking", "shaft_spacer"),
    ("insert_bearing", "insert_drive_pulley", "blocking", "drive_pulley"),
    # the shaft leaves backwards (+y): its collar meets the end cap's wall
    ("insert_shaft", "insert_end_cap", "blocking", "end_cap"),
    ("insert_shaft_spacer", "insert_drive_pulley", "blocking", "drive_pulley"),
    # on the pin, front to back: nut, washer, idler pulley (on the spacer), spacer flange
    ("insert_idler_spacer", "insert_idler_pulley", "blocking", "idler_pulley"),
    ("insert_idler_spacer", "insert_washer", "blocking", "washer"),
    ("insert_idler_spacer", "screw_nut", "blocking", "nut"),
    ("insert_idler_pulley", "insert_washer", "blocking", "washer"),
    ("insert_idler_pulley", "screw_nut", "blocking", "nut"),
    ("insert_washer", "screw_nut", "blocking", "nut"),
    # support: each task's fixed part is in place first (the base plate is fixed)
    ("place_panel_left", "place_motor", "support", "panel_left"),
    ("place_motor", "insert_motor_pulley", "support", "motor"),
    ("place_panel_right", "insert_bearing", "support", "panel_right"),
    ("insert_bearing", "insert_shaft", "support", "bearing"),
    ("insert_bearing", "insert_end_cap", "support", "bearing"),
    ("insert_shaft", "insert_shaft_spacer", "support", "shaft"),
    ("insert_shaft", "insert_drive_pulley", "support", "shaft"),
    ("place_panel_right", "insert_idler_pin", "support", "panel_right"),
    ("insert_idler_pin", "insert_idler_spacer", "support", "idler_pin"),
    ("insert_idler_spacer", "insert_idler_pulley", "support", "idler_spacer"),
    ("insert_idler_pin", "insert_washer", "support", "idler_pin"),
    ("insert_idler_pin", "screw_nut", "support", "idler_pin"),
}
HOLE_ON_MOVING = {"insert_motor_pulley", "insert_end_cap", "insert_shaft_spacer", "insert_drive_pulley",
                  "insert_idler_spacer", "insert_idler_pulley", "insert_washer", "screw_nut"}


@pytest.fixture(scope="module")
def graph(belt_drive):
    pkg, meshes = belt_drive
    return precedence_graph(pkg, meshes)


@pytest.fixture(scope="module")
def plan(belt_drive, graph):
    pkg, meshes = belt_drive
    return make_plan(pkg, meshes, graph)


def test_the_graph_equals_the_hand_written_one(graph):
    got = [(e.before, e.after, e.reason, e.blocking_part or e.supporting_part) for e in graph.edges]
    assert len(got) == len(set(got)) and set(got) == EXPECTED
    for e in graph.edges:
        assert (e.blocking_part is None) == (e.reason == "support") and (e.supporting_part is None) == (e.reason != "support")
    assert graph.conflicts == [] and graph.untasked_parts == [] and graph.warnings == []


def test_the_count_is_over_the_support_edges_too(belt_drive, graph):
    pkg, _ = belt_drive
    pairs = {(a, b) for a, b, _r, _p in EXPECTED}
    assert graph.feasible_sequences_exact and graph.feasible_sequences == _count_by_brute_recursion(pkg, pairs)
    blocking_only = {(a, b) for a, b, r, _p in EXPECTED if r == "blocking"}
    assert graph.feasible_sequences < _count_by_brute_recursion(pkg, blocking_only) / 10


def test_the_chosen_sequence_respects_every_edge(plan, graph):
    position = {t: i for i, t in enumerate(plan.sequence)}
    assert sorted(position) == sorted(n.task for n in graph.nodes)
    for e in graph.edges:
        assert position[e.before] < position[e.after], (e.before, e.after, e.reason)


def test_holes_on_the_moving_parts_give_the_hole_frame_and_its_axis(belt_drive, plan):
    pkg, _ = belt_drive
    assert {t.name for t in pkg.tasks if t.hole_on == "moving"} == HOLE_ON_MOVING
    for entry in plan.entries:
        app, task = entry.application_parameters, pkg.task(entry.task)
        if task.type == "place":
            assert app.hole_frame is None
            continue
        assert app.hole_on == task.hole_on
        assert app.hole_frame == (task.moving_frame if task.hole_on == "moving" else task.fixed_frame)
        assert pkg.frame(app.hole_frame).primitive.hole is True  # the frame named is the hole's
        assert pkg.frame(task.task_frame).part == task.moving_part
        # the workbench turns the task frame's z along the assembly direction: the insertion axis is its z
        assert app.insertion_axis == pytest.approx([0.0, 0.0, 1.0], abs=1e-9)
    pulley = next(e for e in plan.entries if e.task == "insert_drive_pulley").application_parameters
    assert (pulley.peg_diameter, pulley.hole_diameter) == pytest.approx((0.010, 0.01005))
    assert pulley.clearance == pytest.approx(5e-5) and pulley.engagement == pytest.approx(0.020)


def _extent_along(mesh, T, d):
    v = np.asarray(mesh.vertices) @ T[:3, :3].T + T[:3, 3]
    return float(np.min(v @ d)), float(np.max(v @ d))


def test_the_through_shaft_approaches_from_outside_the_bearing(belt_drive, plan):
    pkg, meshes = belt_drive
    app = next(e for e in plan.entries if e.task == "insert_shaft").application_parameters
    assert (app.engagement, app.travel) == pytest.approx((0.030, 0.065))  # it passes 35 mm beyond the bearing
    assert app.approach_depth == pytest.approx(app.travel + app.prehole_offset)
    d = np.asarray(app.assembly_direction)
    bearing_entry, _ = _extent_along(meshes["bearing"], pose_matrix(pkg.part("bearing").placement), d)
    placed = pose_matrix(pkg.part("shaft").placement)

    def tip_past_the_entry(distance):
        """How far the shaft's leading end reaches into the bearing when backed off by `distance` (m)."""
        T = placed.copy()
        T[:3, 3] -= d * distance
        return _extent_along(meshes["shaft"], T, d)[1] - bearing_entry

    assert tip_past_the_entry(0.0) == pytest.approx(app.travel, abs=1e-4)  # mouth to tip, measured on the meshes
    assert tip_past_the_entry(app.approach_depth) == pytest.approx(-app.prehole_offset, abs=1e-4)  # 20 mm out
    assert tip_past_the_entry(app.engagement + app.prehole_offset) > 0.010  # by the overlap: 15 mm inside


def _world(pkg, frame_name):
    frame = pkg.frame(frame_name)
    return pose_matrix(pkg.part(frame.part).placement) @ pose_matrix(frame.pose)


@pytest.mark.parametrize("task_name", ["insert_bearing", "insert_idler_pin", "insert_shaft"])
def test_a_through_holes_frame_is_at_the_mouth_the_part_enters_z_out_of_the_hole(belt_drive, task_name):
    """The bearing goes into the panel from the front: its hole frame on the panel's front face, z out of the hole
    (against the insertion), and the task frame at the bearing's tip, z along the insertion."""
    pkg, meshes = belt_drive
    task = pkg.task(task_name)
    d = np.asarray(task.assembly_direction)
    hole, tip = _world(pkg, task.fixed_frame), _world(pkg, task.task_frame)
    entry_face, _ = _extent_along(meshes[task.fixed_part], pose_matrix(pkg.part(task.fixed_part).placement), d)
    assert hole[:3, 3] @ d == pytest.approx(entry_face, abs=1e-6)  # on the face the part comes from
    assert hole[:3, 2] == pytest.approx(-d, abs=1e-9)
    assert tip[:3, 2] == pytest.approx(d, abs=1e-9)
    _, moving_lead = _extent_along(meshes[task.moving_part], pose_matrix(pkg.part(task.moving_part).placement), d)
    assert moving_lead - tip[:3, 3] @ d == pytest.approx(task.parameters.peg_chamfer, abs=1e-6)  # tip, below its chamfer


def test_only_the_motor_needs_holding(plan):
    s = plan.stability
    assert s.needs_holding == ["motor"] and all(step.unsupported == [] for step in s.steps)
    motor = next(p for p in s.parts if p.part == "motor")
    assert (motor.held_by, motor.seat_tilt_deg, motor.held_until) == ("nothing", 90.0, None)
    assert motor.held_from == plan.sequence.index("place_motor")
    assert {p.part: p.held_by for p in s.parts if p.part != "motor"} == {
        "panel_left": "seat", "panel_right": "seat", "nut": "thread",
        **{t.removeprefix("insert_"): "fit" for t in plan.sequence if t.startswith("insert_")}}
