"""Composed-skill machines: the library loads, binds and checks; a faulty machine is refused naming its fault."""
from __future__ import annotations

import copy
import json

import pytest

from skills import composed
from skills.atomic import library as L
from skills.composed import ComposedSkillError, ComposedSkillSpec, load_json
from skills.composed.registry import ATOMIC_SKILLS, STATE_TIMEOUT
from skills.world import Pose

LIBRARY = ("grasp_and_insert", "grasp_and_insert_position", "grasp_and_place", "grasp_and_screw", "tool_change")


def test_the_library_has_the_five_machines_and_each_loads():
    assert tuple(composed.names()) == LIBRARY
    for name in LIBRARY:
        m = composed.get(name)
        assert m.name == name and m.unbound(), name  # library entries leave the task's values to the planner


def test_grasp_and_insert_runs_the_papers_event_chain():
    m = composed.get("grasp_and_insert")
    chain, name = [], m.initial
    while name != m.final:
        s = m.state(name)
        chain.append((name, s.skill))
        ok = next(t for t in s.transitions if t.event in ATOMIC_SKILLS[s.skill].success)
        name = ok.to
    assert chain == [("pregrasp", "move_cartesian"), ("grasp", "move_cartesian"), ("close", "close_gripper"),
                     ("postgrasp", "move_cartesian"), ("clearance", "move_cartesian"), ("prehole", "move_cartesian"),
                     ("approach", "guarded_cartesian"),
                     ("insert", "cylinder_insert"), ("seat", "guarded_cartesian"), ("release", "open_gripper"),
                     ("retract", "move_cartesian")]


def test_the_registry_names_the_events_the_built_specs_raise():
    off = Pose(xyz=[0, 0, 0], wxyz=[1, 0, 0, 0])
    built = {"move_cartesian": L.move_cartesian("g", off), "move_cartesian_symmetric": L.move_cartesian_symmetric("g"),
             "guarded_cartesian": L.guarded_cartesian(), "cylinder_insert": L.cylinder_insert("f", -30, 1, 0.1, "h"),
             "screw_insert": L.screw_insert("f", "h", 0.001, 0.01, stroke_angle=2.0), "open_gripper": L.open_gripper(),
             "close_gripper": L.close_gripper()}
    for name, spec in built.items():
        monitors = list(spec.monitors) + [m for p in spec.phases or [] for m in p.monitors]
        events = {m.event for m in monitors if m.event != "next"}
        entry = ATOMIC_SKILLS[name]
        assert events == set(entry.success) | set(entry.failure), name
        assert {m.event for m in monitors if m.outcome == "failure"} == set(entry.failure), name
        assert STATE_TIMEOUT in entry.failures


def _doc() -> dict:
    return json.loads(composed.get("grasp_and_place").model_dump_json())


def _fault(mutate) -> str:
    doc = _doc()
    mutate(doc)
    with pytest.raises(ComposedSkillError) as exc:
        load_json(doc)
    return str(exc.value)


def _state(doc, name):
    return next(s for s in doc["states"] if s["name"] == name)


def test_unknown_skill_is_refused_by_name():
    msg = _fault(lambda d: _state(d, "grasp").__setitem__("skill", "teleport"))
    assert "state 'grasp': unknown skill 'teleport'" in msg


def test_unknown_event_is_refused_by_name():
    msg = _fault(lambda d: _state(d, "close")["transitions"][0].__setitem__("event", "gripper_melted"))
    assert "state 'close': skill 'close_gripper' raises no event 'gripper_melted'" in msg


def test_unknown_parameter_of_a_skill_is_refused_by_name():
    msg = _fault(lambda d: _state(d, "approach")["parameters"].__setitem__("warp", 9))
    assert "state 'approach': unknown parameter(s) warp of skill 'guarded_cartesian'" in msg


def test_undeclared_machine_parameter_is_refused_by_name():
    msg = _fault(lambda d: _state(d, "approach")["parameters"].__setitem__("speed", "$hurry"))
    assert "state 'approach': $hurry is not a parameter of the machine" in msg


def test_unreachable_state_is_refused_by_name():
    def orphan(d):
        extra = copy.deepcopy(_state(d, "retract"))
        extra["name"] = "orphan"
        d["states"].append(extra)
    assert "state 'orphan' is unreachable from 'pregrasp'" in _fault(orphan)


def test_a_state_with_no_way_out_is_refused_by_name():
    def loop(d):
        _state(d, "retract")["transitions"] = [{"event": "reached", "to": "retract"}]
    assert "state 'retract' has no way out to the final state 'done'" in _fault(loop)


def test_a_failure_event_must_lead_to_an_error_state():
    msg = _fault(lambda d: _state(d, "approach")["transitions"][1].__setitem__("to", "pregrasp"))
    assert "failure event 'too_far' must lead to an error state, not 'pregrasp'" in msg
    msg = _fault(lambda d: _state(d, "approach").__setitem__("on_failure", "retract"))
    assert "on_failure 'retract' is not an error state" in msg


def test_unknown_frame_is_refused_when_bound_against_a_world():
    m = composed.get("grasp_and_place").bind({"grasp_frame": "lid_grasp", "task_frame": "nowhere",
                                               "fixed_frame": "housing_top"})
    with pytest.raises(ComposedSkillError, match="state 'prehole': frame frame 'nowhere' is not a frame of the world"):
        m.check_frames({"lid_grasp", "housing_top"})
    with pytest.raises(ComposedSkillError, match="unknown parameter.*bogus"):
        m.bind({"bogus": 1})


def test_set_parameter_action_names_a_real_parameter_of_a_real_state():
    def act(d):
        _state(d, "grasp")["transitions"][0]["actions"] = [
            {"type": "set_parameter", "state": "retract", "parameter": "warp", "value": 1}]
    assert "'warp' is not a parameter of state 'retract'" in _fault(act)


def test_a_bound_state_builds_its_atomic_skill():
    m = composed.get("grasp_and_insert").bind({
        "grasp_frame": "g", "task_frame": "t", "fixed_frame": "h", "insertion_force": -31.0, "dither_amplitude": 1.1,
        "insertion_length": 0.19, "seat_force": 30.0, "seat_depth": 0.189,
        **{k: {"xyz": [0, 0, 0.05], "wxyz": [1, 0, 0, 0]} for k in (
            "pregrasp_offset", "grasp_offset", "postgrasp_offset", "retract_offset", "prehole_offset",
            "clearance_offset")}})
    assert m.unbound() == []
    spec = m.atomic("insert")
    assert spec.skill == "cylinder_insert" and spec.parameters["insertion_force"] == -31.0
    assert spec.parameters["seat_depth"] == pytest.approx(0.189)  # seated: the task frame at the CAD seat
    assert m.atomic("pregrasp", {"speed": 0.01}).parameters["speed"] == 0.01  # a set_parameter override
    assert isinstance(ComposedSkillSpec.model_json_schema(), dict)
