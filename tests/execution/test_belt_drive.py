"""The belt_drive through the executor: through-insertions seat at their travel, holes on the moving part."""
from __future__ import annotations

import numpy as np
import pytest

from skills.executor.simulation import mate_pair


def test_through_shaft_is_bound_to_its_travel_not_its_engagement(belt_drive_planned):
    pkg, plan, world, _ = belt_drive_planned
    entry = next(e for e in plan.entries if e.task == "insert_shaft")
    prm = pkg.task("insert_shaft").parameters
    assert (prm.insertion_length, prm.travel) == (0.03, 0.065)  # the sample's through-shaft
    insert = entry.composed_skill.atomic("insert")
    # the insertion succeeds within its tolerance of the travel, never at the 30 mm engagement
    depth = next(m for m in insert.monitors if m.event == "inserted")
    # (seated: the task frame, the chamfer above the tip, at the travel below the mouth)
    assert np.isclose(insert.parameters["seat_depth"], 0.065 - prm.peg_chamfer)
    assert insert.parameters["seat_depth"] > prm.insertion_length + 0.02
    # the assembled pose has the shaft's tip face exactly the travel below the bearing's mouth
    assert np.isclose(-entry.application_parameters.assembled_pose.xyz[2] + prm.peg_chamfer, prm.travel)
    mate = next(m for m in world.mates if m.name == "insert_shaft")
    assert mate.depth == 0.065 and mate_pair(mate).hole_depth == 0.065
    assert depth.frame == entry.application_parameters.task_frame


def test_hole_on_the_moving_part_swaps_the_pair(belt_drive_planned):
    _, _, world, _ = belt_drive_planned
    pulley = next(m for m in world.mates if m.name == "insert_drive_pulley")
    pair = mate_pair(pulley)
    assert pulley.hole_on == "moving"
    assert (pair.peg_part, pair.hole_part) == ("shaft", "drive_pulley")
    assert (pair.peg_frame, pair.hole_frame) == (pulley.fixed_frame, pulley.moving_frame)
    fixed = mate_pair(next(m for m in world.mates if m.name == "insert_shaft"))
    assert (fixed.peg_part, fixed.hole_part) == ("shaft", "bearing")


def test_arbench_plan_picks_up_the_cell_beside_the_sample(tmp_path):
    from assembly_service.cli.plan import ClientError, cell_request
    from assembly_service.planning import CellConfig
    from tests.execution.conftest import BELT_DRIVE, PACKAGE

    cell = CellConfig.model_validate(cell_request(BELT_DRIVE / "package", None)["cell"])
    assert cell.name == "belt_drive_cell"
    assert cell_request(PACKAGE, None) == {}  # the compressor has none: the planner's default cell
    (tmp_path / "bad.yaml").write_text("- not a cell\n")
    with pytest.raises(ClientError, match="bad.yaml"):
        cell_request(PACKAGE, tmp_path / "bad.yaml")


def test_the_belt_drive_cell_presents_every_loose_part(belt_drive_planned):
    pkg, plan, _, _ = belt_drive_planned
    loose = {p.name for p in pkg.parts if not p.fixed}
    assert {p.part for p in plan.cell.presentations} == loose
    assert plan.cell.fallback_presentation is None


def _axis_errors(ex, world, pkg, task) -> tuple[float, float, float]:
    """The released part against its CAD pose in its fixed part's frame (simulated truth): the position error
    along the mate's axis and across it (m), and the tilt of the axis (rad)."""
    rel = np.linalg.inv(ex.sim.part_pose[task.fixed_part]) @ ex.sim.part_pose[task.moving_part]
    want = task.assembled.matrix()
    _, local = world.frame_owner(pkg.task(task.task).moving_frame)
    axis_local = local.matrix()[:3, 2]
    axis = want[:3, :3] @ axis_local
    d = rel[:3, 3] - want[:3, 3]
    along = float(d @ axis)
    tilt = float(np.arccos(np.clip((rel[:3, :3] @ axis_local) @ axis, -1.0, 1.0)))
    return along, float(np.linalg.norm(d - along * axis)), tilt


def test_the_bearing_chain_seats_the_bearing_in_its_panel_and_the_end_cap_on_the_bearing(belt_drive_planned):
    """The bearing goes through the right panel from the front (its flange on the panel's face), the shaft
    through it from behind, the end cap over its rear end (then the spacer and the drive pulley onto the shaft in
    front): each pushed onto its seat at its setpoint, then released
    where the fit lets it lie: within the acceptance's 0.05 mm and 0.1 deg of its CAD pose (measured in
    docs/README-execution.md: 0.011 mm / 0.011 deg and 0.024 mm / 0.022 deg)."""
    from assembly_service.execution.tasks import HOME_Q
    from skills.executor import Executor
    from skills.executor.executor import ACCEPTANCE_TOLERANCE
    from skills.sim.cell import ROTOR_SEAT_STIFFNESS

    pkg, _, world, tasks = belt_drive_planned
    names = ("place_panel_left", "place_panel_right", "insert_bearing", "insert_shaft", "insert_end_cap",
             "insert_shaft_spacer", "insert_drive_pulley")  # the left panel first: it stands in the bearing's way
    run = [t for t in tasks if t.task in names]
    assert [t.task for t in run] == list(names)  # the plan's order
    ex = Executor(world, run, HOME_Q, seed=0, max_attempts=1)
    scored = {}
    score = ex._score

    def keep(task, outcome):  # each part's errors when it was released (later tasks may push on it)
        score(task, outcome)
        scored[task.task] = _axis_errors(ex, world, pkg, task)
    ex._score = keep
    outcomes = {o.task: o for o in ex.run()}
    assert [outcomes[n].status for n in names] == ["succeeded"] * len(names) and ex.status == "succeeded"
    for name in ("insert_shaft", "insert_shaft_spacer", "insert_drive_pulley"):  # the shaft, and onto it in front
        o = outcomes[name]
        assert o.verified and abs(o.final_axial_force_n - o.setpoint_n) <= 0.1 * abs(o.setpoint_n), name
    for name in ("insert_bearing", "insert_end_cap"):
        o, prm = outcomes[name], pkg.task(name).parameters
        assert o.attempts[-1]["end_state"] == "done" and len(o.attempts) == 1
        assert abs(o.final_axial_force_n - o.setpoint_n) <= 0.1 * abs(o.setpoint_n)  # pressed at its setpoint
        along, across, tilt = scored[name]
        # steel on aluminium gives |F| / k (25 um) under the setpoint; released, the part relaxes out of it
        assert abs(along) <= 0.5 * abs(o.setpoint_n) / ROTOR_SEAT_STIFFNESS, (name, along)
        # across the axis: inside the fit's radial play (25 um), and no more tilted than the play lets a body of
        # its engaged length (0.29 / 0.19 deg)
        assert across <= prm.clearance / 2 + 5e-6, (name, across)
        assert tilt <= np.arctan(prm.clearance / prm.insertion_length), (name, np.degrees(tilt))
        assert o.pose_error["position_m"] == pytest.approx(np.hypot(along, across), abs=1e-9)
        assert o.verified and o.tolerance == ACCEPTANCE_TOLERANCE  # the 0.05 mm / 0.1 deg


def test_the_motor_goes_against_the_left_panel_and_its_pulley_onto_its_shaft(belt_drive_planned):
    """The left panel placed on the base, the motor placed against the panel's back (sideways, -y), the pulley slid
    onto the motor's shaft (the hole on the moving part): each succeeds; the panel and the pulley within the
    acceptance. The motor's axis and face are (along its approach and tilt); across it, it is placed against the
    believed panel, which keeps the pose it was pressed to (0.09 mm low; README-execution, the belt_drive)."""
    from assembly_service.execution.tasks import HOME_Q
    from skills.executor import Executor

    pkg, _, world, tasks = belt_drive_planned
    names = ("place_panel_left", "place_motor", "insert_motor_pulley")
    run = [t for t in tasks if t.task in names]
    assert [t.task for t in run] == list(names)  # the plan's order
    ex = Executor(world, run, HOME_Q, seed=0, max_attempts=1)
    panel, motor, pulley = ex.run()
    assert [o.status for o in (panel, motor, pulley)] == ["succeeded"] * 3 and ex.status == "succeeded"
    assert panel.verified and pulley.verified
    assert abs(pulley.final_axial_force_n - pulley.setpoint_n) <= 0.1 * abs(pulley.setpoint_n)
    along, across, tilt = _axis_errors(ex, world, pkg, run[1])
    assert abs(along) < 0.01e-3 and tilt < np.radians(0.01)  # face to face with the panel's back, square to it
    assert across < 0.2e-3


def test_the_idler_stack_goes_onto_the_pin_and_the_nut_tightens_on_it(belt_drive_planned):
    """The pin through its panel (a through-insertion, 45 mm), the spacer, the pulley and the washer onto it (holes
    on the moving parts), the tool change, then the nut ratcheted down the pin's thread and tightened: every task
    succeeds, the inserts within the acceptance at their setpoint, and the nut stays on the pin's axis, stroke after
    stroke, advancing the pitch's share of each stroke. (At the turn's old weight 1 the CLIK spread the 2 rad/s over
    the arm and the nut walked 1.8 mm off the pin in 0.25 s: not_engaged.)"""
    from assembly_service.execution.tasks import HOME_Q
    from skills.executor import Executor

    pkg, _, world, tasks = belt_drive_planned
    names = ("place_panel_right", "insert_idler_pin", "insert_idler_spacer", "insert_idler_pulley", "insert_washer",
             "screw_nut:tool_change", "screw_nut")
    run = [t for t in tasks if t.task in names]
    assert [t.task for t in run] == list(names)  # the plan's order
    ex = Executor(world, run, HOME_Q, seed=0, max_attempts=1)
    outcomes = {o.task: o for o in ex.run()}
    assert [outcomes[n].status for n in names] == ["succeeded"] * len(names) and ex.status == "succeeded"
    for name in names[1:5]:
        o = outcomes[name]
        assert o.verified, (name, o.pose_error)  # the acceptance's 0.05 mm / 0.1 deg
        if name != "insert_washer":  # the washer goes on under position control
            assert abs(o.final_axial_force_n - o.setpoint_n) <= 0.1 * abs(o.setpoint_n), name
    # 35 mm further than the engagement: bound to the engagement, the pin would have stopped 35 mm out
    prm = pkg.task("insert_idler_pin").parameters
    assert prm.travel - prm.insertion_length > 0.03

    events = [e for e in ex.stream.snapshot("event") if e["task"] == "screw_nut"]
    assert [e["event"] for e in events if e["state"] == "turn_on" and e["event"] in ("engaged", "torque_reached")] \
        == ["torque_reached"]  # tightened at its seat, not a depth alone
    strokes = [e for e in events if e["state"] in ("screw", "turn_on") and e["event"] == "stroke_done"]
    samples = ex.stream.snapshot("sample")
    [thread] = [m for m in world.mates if m.kind == "thread"]
    pin_axis = world.frame_owner(thread.fixed_frame)[1].matrix()
    positions = []
    for e in strokes:
        s = [r for r in samples if r["t"] <= e["t"]][-1]
        T_pin = _matrix(s["parts"]["idler_pin"]) @ pin_axis
        positions.append((np.linalg.inv(T_pin) @ np.append(s["parts"]["nut"]["xyz"], 1.0))[:3])
    positions = np.array(positions)
    assert len(strokes) >= 15
    # on the pin's axis at every stroke: the thread's 0.1 mm radial fit and the bore's give (measured 0.11 mm at most)
    assert np.all(np.hypot(positions[:, 0], positions[:, 1]) < 0.25e-3)
    share = run[-1].machine.parameters["stroke_angle"] / (2 * np.pi) * thread.pitch
    down = -np.diff(positions[:, 2])
    assert np.all(down > 0) and np.all(down <= 1.05 * share)  # down the helix, never faster than the thread lets it
    assert np.sum(np.abs(down - share) <= 0.05 * share) >= len(down) - 3  # but the last strokes, into the seat
    along, across, _ = _axis_errors(ex, world, pkg, run[-1])
    assert along > -0.05e-3 and across < 0.25e-3  # home on the washer, not short of it (README: the seat's penetration)


def _matrix(pose: dict) -> np.ndarray:
    from skills.world import Pose

    return Pose(xyz=pose["xyz"], wxyz=pose["wxyz"]).matrix()


# the arm where insert_drive_pulley's retract leaves it in the whole plan (measured, seed 0): the tool change starts here
AFTER_DRIVE_PULLEY = [-0.702, 1.315, 0.32, -1.001, 0.933, 1.836, -0.722]


def test_the_tool_change_after_the_drive_pulley_keeps_the_wrist_unflipped(belt_drive_planned):
    """From the drive pulley the arm goes to the tool stand, swaps to the screwdriver and then ratchets the nut:
    joint 7 turns 2.4 rad per stroke, so the wrist must not flip on the way (q6 through 0 takes q5 and q7 by
    about pi, to 2.9 of their 2.97 and 3.05 rad: the nut's first stroke then ran joint 7 into its limit)."""
    from skills.executor import Executor

    _, _, world, tasks = belt_drive_planned
    [change] = [t for t in tasks if t.task == "screw_nut:tool_change"]
    ex = Executor(world, [change], np.array(AFTER_DRIVE_PULLEY), seed=0, max_attempts=1)
    [outcome] = ex.run()
    assert outcome.status == "succeeded" and outcome.state == "done"
    q = np.array([r["q"] for r in ex.stream.snapshot("sample")])
    assert len(q) > 100
    assert np.all(q[:, 5] > 0.1)  # q6 keeps its sign, clear of the wrist singularity
    stroke = next(t for t in tasks if t.task == "screw_nut").machine.parameters["stroke_angle"]
    limit = ex.sim.robot.q_max
    assert np.all(np.abs(q[:, 4]) < limit[4] - 0.5)
    assert np.all(np.abs(q[-1, 6]) < limit[6] - stroke / 2)  # the wrist leaves the stand with room to turn
