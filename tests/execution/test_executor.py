"""The executor runs the plan's machines on the simulator: events, samples, scoring, replay, control."""
from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np
import pytest

from assembly_service.execution.tasks import HOME_Q
from skills.executor import Control, ControlConflict, Executor, RecordStream, replay, state_sequence
from skills.executor.executor import TaskOutcome
from skills.world import Pose


@pytest.fixture(scope="module")
def lid_run(compressor_planned):
    pkg, plan, world, tasks = compressor_planned
    lid = [t for t in tasks if t.task == "place_lid"]
    ex = Executor(world, lid, HOME_Q, seed=3)
    return world, ex, ex.run()


def test_place_lid_runs_its_machine_to_done_and_scores_the_pose(lid_run):
    world, ex, [outcome] = lid_run
    assert outcome.status == "succeeded" and outcome.state == "done"
    events = [(r["state"], r["event"]) for r in ex.stream.snapshot("event") if r["event"] not in (
        "state_entered", "transition", "log", "gripper")]
    assert [e for _, e in events][2:-2] == ["reached", "reached", "gripper_closed", "reached", "reached", "reached",
                                            "contact", "gripper_opened", "reached", "machine_ended"]
    assert outcome.pose_error["position_m"] < 1e-3 and outcome.pose_error["angle_rad"] < 2e-3
    assert abs(outcome.final_axial_force_n) > 10.0 * 0.5  # the guarded move stopped on contact (|F| > 10 N)
    lid_z = ex.sim.part_pose["lid"][2, 3]
    assert lid_z == pytest.approx(world.part("housing").pose.xyz[2] + 0.222, abs=1e-3)  # seated on the housing


def test_the_placed_lid_ends_on_its_seat_where_the_stand_off_put_it(lid_run):
    """The lid's error in the housing's frame: sideways no more than the stand-off move's place_tolerance (the
    guarded approach's exact twist adds no drift: its soft twist had added 45 um), and on the seat, not pressed
    F/k into it (the release settles it)."""
    world, ex, _ = lid_run
    [task] = [t for t in ex.tasks if t.task == "place_lid"]
    rel = np.linalg.inv(ex.sim.part_pose["housing"]) @ ex.sim.part_pose["lid"]
    err = rel[:3, 3] - task.assembled.matrix()[:3, 3]
    assert np.linalg.norm(err[:2]) <= task.machine.parameters["place_tolerance"] + 1e-6
    assert abs(err[2]) < 1e-5  # the 10 N guarded stop pressed it ~90 um in


def test_a_part_off_its_cad_pose_succeeds_but_is_not_verified(lid_run):
    """Scoring checks the released part against its CAD pose: the same run scored against an assembled
    pose 1 mm away is a machine success that is not assembled (verified False)."""
    world, ex, [outcome] = lid_run
    assert outcome.verified is (outcome.pose_error["position_m"] <= 5e-5
                                and outcome.pose_error["angle_rad"] <= math.radians(0.1))
    [task] = [t for t in ex.tasks if t.task == "place_lid"]
    moved = task.assembled.matrix()
    moved[0, 3] += 1e-3
    shifted = dataclasses.replace(task, assembled=Pose.from_matrix(moved))
    scored = TaskOutcome(task.task, task.machine.name, status="succeeded")
    ex._score(shifted, scored)
    assert scored.verified is False and scored.pose_error["position_m"] > 9e-4
    assert scored.to_json()["verified"] is False and scored.to_json()["status"] == "succeeded"


def test_records_follow_the_interface(lid_run):
    _, ex, _ = lid_run
    recs = ex.stream.snapshot()
    assert [r["seq"] for r in recs] == list(range(len(recs)))
    assert [r["status"] for r in recs if r["kind"] == "status"] == ["running", "succeeded"]
    samples = [r for r in recs if r["kind"] == "sample"]
    dt = [b["t"] - a["t"] for a, b in zip(samples, samples[1:]) if a["state"] == b["state"]]
    assert min(dt) == pytest.approx(0.02, abs=1e-6)  # 50 Hz of sim time
    s = samples[len(samples) // 2]
    assert len(s["q"]) == 7 and len(s["wrench_task"]) == 6 and set(s["parts"]) >= {"lid", "housing"}
    assert any(r["held"] == "lid" for r in samples)


def test_replay_from_the_log_and_seed_reproduces_the_state_sequence(lid_run, compressor_planned):
    world = compressor_planned[2]
    _, ex, _ = lid_run
    original = state_sequence(ex.stream.snapshot())
    assert len(original) == 9
    assert replay(ex.stream.snapshot(), world, HOME_Q) == original


def test_pause_resume_step_and_abort_during_an_insertion(compressor_planned):
    _, _, world, tasks = compressor_planned
    control = Control()
    ex = Executor(world, tasks[:1], HOME_Q, control=control)
    seen = []

    def drive():
        for rec in ex.stream.follow(timeout=60):
            if rec["kind"] == "event" and rec["event"] == "state_entered" and rec["state"] == "insert" and not seen:
                seen.append("insert")
                for _ in range(2):
                    control.command("pause")
                    with pytest.raises(ControlConflict):
                        control.command("pause")
                    control.command("resume")
                control.command("abort")

    reader = threading.Thread(target=drive)
    reader.start()
    [outcome] = ex.run()
    reader.join(30)
    statuses = [r["status"] for r in ex.stream.snapshot("status")]
    assert seen == ["insert"] and outcome.status == "aborted" and statuses[-1] == "aborted"
    assert ex.sim.held == "small_rotor" and ex.sim.gripper.state == "closed"  # ended safe: the gripper holds
    with pytest.raises(ControlConflict):
        control.command("resume")


def test_a_hole_2_mm_off_in_the_truth_ends_in_an_error_state_and_the_recovery_seats_the_rotor(compressor_planned):
    from assembly_service.execution.recovery import recovery_policy
    from skills.scenario import Scenario

    _, plan, world, tasks = compressor_planned
    off = Scenario(offsets={"housing": {"xyz": [0.002, 0.0, 0.0], "wxyz": [1.0, 0.0, 0.0, 0.0]}})
    ex = Executor(world, tasks[:1], HOME_Q, scenario=off, recover=recovery_policy(plan))
    [outcome] = ex.run()
    events = ex.stream.snapshot("event")
    first, second = outcome.attempts
    assert first["end_state"] in ("insertion_failed", "insertion_stalled", "insertion_jammed", "insertion_tipped",
                                  "excess_force", "no_contact")
    failed = next(r for r in events if r["event"] == "task_failed")
    assert failed["values"]["error_state"] == first["end_state"] and failed["values"]["reason"]
    recovery = next(r for r in events if r["event"] == "recovery")
    assert recovery["values"]["kind"] == "retry_adjusted" and "re-localise 'housing'" in recovery["values"]["why"]
    relocalised = next(r for r in events if r["event"] == "relocalised")
    assert relocalised["values"]["moved_m"] == pytest.approx(0.002, abs=3e-4)  # the camera found the hole 2 mm off
    assert second["start_state"] == "prehole" and second["recovery"] == "retry_adjusted"
    assert outcome.status == "succeeded" and second["end_state"] == "done"
    assert outcome.pose_error["position_m"] < 1e-3


def test_the_tool_change_machine_docks_at_both_stands_and_swaps_the_tool(compressor_planned):
    from assembly_service.planning.composed import tool_change_machine
    from skills.executor import ExecutionTask
    from skills.world import Pose

    from assembly_service.app.routers.executions import TaskResult

    _, plan, world, tasks = compressor_planned
    machine = tool_change_machine(plan.cell, "parallel_gripper", "screwdriver", plan.rules, "swap")
    task = ExecutionTask("swap", machine, "lid", "housing", Pose(xyz=[0, 0, 0], wxyz=[1, 0, 0, 0]), scored=False)
    control = Control()

    def abort_after_the_swap(rec: dict) -> None:  # the lid's machine need not run
        if rec.get("event") == "task_succeeded" and rec["task"] == "swap":
            control.command("abort")

    ex = Executor(world, [task, next(t for t in tasks if t.task == "place_lid")], HOME_Q, control=control,
                  stream=RecordStream(sink=abort_after_the_swap))
    outcome, lid = ex.run()
    assert lid.status == "aborted"
    # the plan's task entry carries the tool change run before it (GET /v1/executions/{eid} shows it)
    [entry] = [TaskResult.model_validate(o.to_json()) for o in ex.plan_outcomes()]
    assert entry.task == "place_lid" and entry.tool_change.task == "swap"
    assert entry.tool_change.composed_skill == "tool_change" and entry.tool_change.status == "succeeded"
    assert entry.tool_change.duration_s == outcome.duration_s > 1.0 and entry.tool_change.state == "done"
    events = [(r["state"], r["event"]) for r in ex.stream.snapshot("event")]
    assert outcome.status == "succeeded" and ex.tool == "screwdriver"
    assert ("dock_old", "tool_detached") in events and ("dock_new", "tool_attached") in events
    assert events.index(("dock_old", "tool_detached")) < events.index(("dock_new", "tool_attached"))
    flange = ex.sim.robot.pose(ex.sim.robot.frame_id("flange"))
    stand = world.part("fixture").pose.matrix() @ world.frame_owner("stand_screwdriver")[1].matrix()
    assert abs((world.robot_base.matrix() @ flange)[2, 3] - stand[2, 3] - 0.10) < 2e-3  # left 0.1 m above it


def _released_pressed(compressor_planned, task_name: str, press_m: float):
    """The compressor cell's simulator with a task's part at its CAD pose on the housing, `press_m` further along its
    −z into its seat (a released part where the fingers left it), and that CAD pose in the world."""
    from skills.executor.simulation import build_sim

    _, _, world, tasks = compressor_planned
    task = next(t for t in tasks if t.task == task_name)
    sim = build_sim(world, HOME_Q).sim
    cad = sim.part_pose["housing"] @ task.assembled.matrix()
    pressed = cad.copy()
    pressed[:3, 3] -= press_m * cad[:3, 2]  # both seats face the part's +z
    sim.part_pose[task.moving_part] = pressed
    return sim, cad


def _wrench_at(sim, part: str, T):
    """The contact wrench on `part` at pose T, at rest."""
    sim.contact.set_held(part)
    w = sim.contact.step(T, np.zeros(6), sim.cfg.dt).wrench.copy()
    sim.contact.set_held(None)
    return w


def test_a_released_part_springs_back_out_of_its_penalty_contact_to_where_it_touches(compressor_planned):
    """The lid pressed 90 um into its seat (where a 10 N push leaves it at the cell's contact stiffness) and let go
    with no load on it (the simulator applies no gravity to parts) ends where its contact force is zero: at the CAD
    seat, not F/k below it."""
    sim, cad = _released_pressed(compressor_planned, "place_lid", 9e-5)
    pressed = sim.part_pose["lid"].copy()
    assert _wrench_at(sim, "lid", pressed)[2] > 5.0  # the seat pushes the pressed lid out along +z
    detail = sim.settle("lid")
    settled = sim.part_pose["lid"]
    assert np.linalg.norm(_wrench_at(sim, "lid", settled)[:3]) < 1e-2 and detail["residual_force_n"] < 1e-2
    assert abs((settled[:3, 3] - cad[:3, 3]) @ cad[:3, 2]) < 5e-6  # back on the seat (it was 90 um in)
    assert np.linalg.norm((settled[:3, 3] - cad[:3, 3])[:2]) < 2e-6  # rising, not sliding: the contacts stick
    assert any(e.kind == "settled" and e.detail["part"] == "lid" for e in sim.events)
    assert sim.contact.part_pose("lid") == pytest.approx(settled)  # the next part meets it there


def test_a_released_part_under_a_load_settles_at_load_over_stiffness(compressor_planned):
    """A rotor pressed 30 um onto its bore's bottom (30 N there) and let go under its weight W sinks until the bottom
    carries W: the penalty law F = k·δ puts it W/k deep (k from the pressed pose: the same law), not 30 um; with no
    load it rises to the seat."""
    sim, cad = _released_pressed(compressor_planned, "insert_littlerotor", 3e-5)
    press = _wrench_at(sim, "small_rotor", sim.part_pose["small_rotor"])[2]
    k = press / 3e-5  # the bottom's stiffness, from the pressed pose
    weight = 4.5 * 9.80665  # the rotor's mass under gravity, N
    sim.settle("small_rotor", load=np.array([0.0, 0.0, -weight, 0.0, 0.0, 0.0]))
    settled = sim.part_pose["small_rotor"]
    assert -(settled[:3, 3] - cad[:3, 3]) @ cad[:3, 2] == pytest.approx(weight / k, rel=1e-3)
    assert _wrench_at(sim, "small_rotor", settled)[2] == pytest.approx(weight, rel=1e-3)
    sim.settle("small_rotor")
    assert np.linalg.norm(sim.part_pose["small_rotor"][:3, 3] - cad[:3, 3]) < 1e-7


def test_a_released_part_springs_back_no_further_than_it_was_pressed_in(compressor_planned):
    """The lid pressed 40 um in and tilted 1 deg about its x = y diagonal, so that it bears on two points of one
    edge: let go, it moves no further than its deepest penetration (an elastic spring-back undoes it, nothing more;
    unbounded least-squares steps moved it 1.44x as far here, and once carried a lid 44 mm and turned it 14 deg)."""
    import pinocchio as pin

    sim, cad = _released_pressed(compressor_planned, "place_lid", 4e-5)
    tilted = sim.part_pose["lid"].copy()
    tilted[:3, :3] = tilted[:3, :3] @ pin.exp3(np.radians(1.0) * np.array([1.0, 1.0, 0.0]) / np.sqrt(2.0))
    sim.part_pose["lid"] = tilted
    sim.contact.set_held("lid")
    deepest = max(c.depth for c in sim.contact.step(tilted, np.zeros(6), sim.cfg.dt).contacts)
    sim.contact.set_held(None)
    detail = sim.settle("lid")
    assert 1e-4 < deepest < 2e-3
    assert 0 < detail["moved_m"] <= deepest + 1e-6
