"""The peg_board sample on its own cell: task frames at the peg tips, a peg seated, the screw ratcheted."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from assembly_service.cli.plan import cell_request
from assembly_service.execution.tasks import HOME_Q, execution_tasks
from assembly_service.execution.world import world_model
from assembly_service.planning import load_package_dir, make_plan, precedence_graph
from assembly_service.planning.cell import CellConfig
from assembly_service.planning.geometry import pose_matrix
from skills.executor import Executor

SAMPLE = Path(__file__).resolve().parents[2] / "cad_samples" / "peg_board"
PACKAGE = SAMPLE / "package"


@pytest.fixture(scope="module")
def peg_board_planned():
    pkg, meshes = load_package_dir(PACKAGE)
    cell = CellConfig.model_validate(cell_request(PACKAGE, None)["cell"])
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes), cell=cell)
    return pkg, plan, world_model(pkg, plan.cell, PACKAGE), execution_tasks(pkg, plan)


def test_each_insert_task_frame_sits_on_the_peg_axis_at_the_top_of_its_tip_chamfer():
    pkg, _ = load_package_dir(PACKAGE)
    frames = {f.name: f for f in pkg.frames}
    inserts = [t for t in pkg.tasks if t.type == "insert"]
    assert len(inserts) == 4
    for t in inserts:
        T = pose_matrix(frames[t.task_frame].pose)  # in the peg's part frame
        chamfer = t.parameters.peg_chamfer
        assert T[:3, 3] == pytest.approx([0.0, 0.0, chamfer], abs=1e-9), t.name
        placement = pose_matrix(pkg.part(t.moving_part).placement)
        assert placement[:3, :3] @ T[:3, 2] == pytest.approx(list(t.assembly_direction), abs=1e-9), t.name


def test_the_sample_cell_beside_the_package_is_the_one_planned_with():
    assert cell_request(PACKAGE, None)["cell"]["name"] == "peg_board_cell"
    assert cell_request(SAMPLE.parent / "compressor" / "package", None) == {}  # the planner's default cell


def test_the_tightest_peg_seats_in_its_blind_hole(peg_board_planned):
    pkg, plan, world, tasks = peg_board_planned
    [task] = [t for t in tasks if t.task == "insert_peg_10"]
    ex = Executor(world, [task], HOME_Q, seed=0)
    [outcome] = ex.run()
    assert outcome.status == "succeeded" and outcome.state == "done"
    hole = pkg.task("insert_peg_10").parameters
    peg_z = ex.sim.part_pose["peg_10"][2, 3] - ex.sim.part_pose["plate"][2, 3]
    # seated: the peg's tip chamfer is at the hole bottom (CAD: 5 mm above the plate's underside)
    assert peg_z == pytest.approx(0.005, abs=5e-4)
    assert outcome.pose_error["position_m"] < 1e-3 and outcome.pose_error["angle_rad"] < 0.01
    assert hole.clearance == pytest.approx(5e-5)


def test_the_screw_machine_ratchets_inside_joint_7s_range_and_counts_its_strokes(peg_board_planned):
    _, _, world, tasks = peg_board_planned
    [task] = [t for t in tasks if t.task == "screw_m8_in"]
    # the loop's mechanics only: the axis monitors are opened up (the shallow screw walks off its axis, see below)
    short = dataclasses.replace(task, machine=task.machine.bind({"max_strokes": 2, "max_axis_offset": 1.0,
                                                                 "max_tilt": 3.0}))
    ex = Executor(world, [short], HOME_Q, seed=0)
    [outcome] = ex.run()
    events = ex.stream.snapshot("event")
    strokes = [e for e in events if e["state"] in ("screw", "turn_on") and e["event"] == "stroke_done"]
    regrips = [e for e in events if e["state"] == "regrip_close" and e["event"] == "gripper_closed"]
    # the first stroke (after the thread search) and two more, then the counter ends the loop
    assert outcome.state == "too_many_strokes" and len(strokes) == 3 and len(regrips) == 2
    samples = [r for r in ex.stream.snapshot("sample") if r["state"] in ("screw", "turn_on", "turn_back")]
    q7 = np.array([r["q"][6] for r in samples])
    limit = ex.sim.robot.q_max[6]
    assert np.all(np.abs(q7) < limit)  # every stroke turned inside the wrist's range
    all_samples = ex.stream.snapshot("sample")
    z = [[r for r in all_samples if r["t"] <= e["t"]][-1]["parts"]["screw_m8"]["xyz"][2] for e in strokes]
    [thread] = [m for m in world.mates if m.kind == "thread"]
    advance = task.machine.parameters["stroke_angle"] / (2 * np.pi) * thread.pitch  
    assert np.diff(z) == pytest.approx([-advance, -advance], abs=0.25 * advance)  # each stroke went down the helix


def test_a_screw_that_walks_off_its_hole_axis_is_not_engaged_and_never_a_success(peg_board_planned):
    """The believed screw axis (encoders through the belief grasp) leaving the hole's by more than
    max_axis_offset ends the machine in `not_engaged`, whatever depth or torque the strokes reached. The walk
    is made: the turn at weight 1 (the CLIK's q̇ regularisation then buys mm/s of lateral drift, see
    skills.atomic.library.TURN_WEIGHT), which walked the planned screw off its axis before the weight."""
    _, _, world, tasks = peg_board_planned
    [task] = [t for t in tasks if t.task == "screw_m8_in"]
    offset = task.machine.parameters["max_axis_offset"]  # the plan's own machine, as planned
    states = [s.model_copy(update={"parameters": {**s.parameters, "turn_weight": 1.0}}) if s.skill == "screw_insert"
              else s for s in task.machine.states]
    task = dataclasses.replace(task, machine=task.machine.model_copy(update={"states": states}))
    ex = Executor(world, [task], HOME_Q, seed=0)
    [outcome] = ex.run()
    assert outcome.status == "failed" and outcome.state == "not_engaged" and outcome.verified is None
    assert ex.status == "failed"
    [failed] = [e for e in ex.stream.snapshot("event") if e["event"] == "not_engaged"]
    assert failed["state"] in ("screw", "turn_on")
    hole = world.part("plate").pose.matrix() @ world.frame_owner("plate_thread_m8")[1].matrix()
    tip = ex.runner.belief.part_pose["screw_m8"] @ world.frame_owner("screw_m8_in_task")[1].matrix()
    rel = np.linalg.inv(hole) @ tip
    assert np.hypot(rel[0, 3], rel[1, 3]) > offset  # the belief the monitor read is off the axis


def test_the_screw_turns_in_seats_and_is_tightened_to_its_torque(peg_board_planned):
    """The plan's own machine, from home after its tool change: the ratchet turns the screw in on its hole's axis,
    the head seats and the turn-on ends on torque_reached (the depth alone is no success), verified."""
    _, _, world, tasks = peg_board_planned
    chain = [t for t in tasks if t.task.startswith("screw_m8_in")]
    assert [t.task for t in chain] == ["screw_m8_in:tool_change", "screw_m8_in"]
    ex = Executor(world, chain, HOME_Q, seed=0)
    change, screw = ex.run()
    assert change.status == "succeeded" and screw.status == "succeeded" and screw.state == "done"
    events = ex.stream.snapshot("event")
    assert not [e for e in events if e["event"] == "engaged"]
    [tight] = [e for e in events if e["event"] == "torque_reached"]
    final_torque = chain[1].machine.parameters["final_torque"]
    [sample] = [r for r in ex.stream.snapshot("sample") if r["t"] <= tight["t"]][-1:]
    assert abs(sample["wrench_task"][5]) >= 0.9 * final_torque  # the seat built the tightening torque
    # seated and centred by its flanks (the fit's play is 0.1 mm radially): within the acceptance of 0.05 mm, 0.1°
    assert screw.verified and screw.pose_error["position_m"] <= screw.tolerance["position_m"]
