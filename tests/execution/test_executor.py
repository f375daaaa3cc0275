"""The executor runs the plan's machines on the simulator: events, samples, scoring, replay, control."""
from __future__ import annotations

import dataclasses
import math
import threading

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
    assert [e for _, e in events][2:-2] == ["reached", "reached", "gripper_closed", "reached", "reached", "contact",
                                            "gripper_opened", "reached", "machine_ended"]
    assert outcome.pose_error["position_m"] < 1e-3 and outcome.pose_error["angle_rad"] < 2e-3
    assert abs(outcome.final_axial_force_n) > 10.0 * 0.5  # the guarded move stopped on contact (|F| > 10 N)
    lid_z = ex.sim.part_pose["lid"][2, 3]
    assert lid_z == pytest.approx(world.part("housing").pose.xyz[2] + 0.222, abs=1e-3)  # seated on the housing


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
    assert len(original) == 8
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
