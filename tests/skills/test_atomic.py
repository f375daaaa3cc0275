"""Atomic skills on the compressor package's geometry: success events, failure events, limits."""
import math

import numpy as np
import pytest

from skills.atomic import AtomicSkillSpec, SkillError
from skills.atomic import library as L
from skills.atomic.sequence import grasp_specs, insert_specs, run_chain
from skills.sim.cell import TABLE_II, compressor_cell, make_cell_sim
from skills.contact import ContactParams
from skills.scenario import Scenario
from skills.world import Pose

SETTLE = 1.5  # s kept in cylinder_insert after the bottom, as in paper 4's Fig. 7


@pytest.fixture(scope="module")
def cell():
    return compressor_cell()


def _insert(cell, part, grasp_offset=None, settle=None, scenario=None, **insert_kw):
    cs = make_cell_sim(cell, scenario=scenario)
    task = cell.insert_for(part)
    tab = TABLE_II[part]
    specs = grasp_specs(cell.world, task.grasp_frame, grasp_offset) + insert_specs(
        task.task_frame, task.hole_frame, task.seat_depth, tab["insertion_force"], tab["dither_amplitude"], **insert_kw)
    # with `settle`, stay in cylinder_insert after the bottom (as paper 4's Fig. 7 does)
    results = run_chain(cs.runner, specs, last_duration=None if settle is None else 15.0)
    if settle is not None and results[-1].skill == "cylinder_insert":
        r = results[-1]
        keep = r.column("t") <= r.t + settle
        r.log = r.log[keep]
    return cs, results


@pytest.fixture(scope="module")
def big_rotor_run(cell):
    return _insert(cell, "big_rotor", settle=SETTLE)


@pytest.fixture(scope="module")
def small_rotor_run(cell):
    return _insert(cell, "small_rotor")


def _assert_within_limits(cs, results):
    r = cs.robot
    assert cs.sim.violations() == []
    for res in results:
        q = res.log[:, 1:8]
        assert np.all(q >= r.q_min) and np.all(q <= r.q_max)
        if len(q) > 1:
            qd = np.diff(q, axis=0) / cs.sim.cfg.dt
            assert np.all(np.abs(qd) <= r.v_max * (1 + 1e-9))


def test_small_rotor_grasp_and_insert_reaches_every_success_event(small_rotor_run, cell):
    cs, results = small_rotor_run
    assert [(r.skill, r.event) for r in results] == [
        ("pregrasp", "reached"), ("grasp", "reached"), ("close_gripper", "gripper_closed"),
        ("postgrasp", "reached"), ("prehole", "reached"), ("guarded_cartesian", "contact"),
        ("cylinder_insert", "inserted")]
    task = cell.insert_for("small_rotor")
    pair = next(p for p in cs.contact.pairs if p.peg_part == "small_rotor")
    assert pair.insertion_depth(cs.sim.part_pose["small_rotor"], cs.sim.part_pose["housing"]) > task.depth - 0.003
    _assert_within_limits(cs, results)


def test_open_gripper_releases_the_inserted_rotor_where_it_is(small_rotor_run):
    cs, _ = small_rotor_run
    where = cs.sim.part_pose["small_rotor"].copy()
    res = cs.runner.run(L.open_gripper())
    assert (res.event, res.outcome) == ("gripper_opened", "success")
    assert cs.sim.held is None
    released = cs.sim.part_pose["small_rotor"].copy()  # sprung back out of the seat's penalty contact, no further
    assert np.linalg.norm(released[:3, 3] - where[:3, 3]) < 1e-4 and np.allclose(released[:3, :3], where[:3, :3], atol=1e-3)
    away = cs.runner.run(L.move_cartesian("@start", L.offset_z(-0.08), name="retreat"))
    assert away.ok
    assert np.allclose(cs.sim.part_pose["small_rotor"], released)


def test_big_rotor_insertion_reproduces_paper4_fig7(big_rotor_run):
    """~constant velocity while the set-point exceeds friction; at the bottom v → 0, F_z → set-point."""
    cs, results = big_rotor_run
    ins = results[-1]
    assert (ins.skill, ins.event, ins.outcome) == ("cylinder_insert", "inserted", "success")
    t, vz, fz = ins.column("t"), ins.column("vz"), ins.column("fz")
    f_des = TABLE_II["big_rotor"]["insertion_force"]
    travel = (t > 0.3) & (t < ins.t - 0.3)
    v_mid = vz[travel]
    assert v_mid.mean() > 0.01                          # moving in ...
    assert v_mid.std() < 0.1 * v_mid.mean()            # ... at about constant velocity
    drag = fz[travel].mean()
    assert f_des < drag < 0                             # friction opposes, and is below the set-point
    # the damping law: v = K_f (F_meas - F_des) along z
    k_f = L.FORCE_GAINS[2]
    assert v_mid.mean() == pytest.approx(k_f * (drag - f_des), rel=0.05)
    settled = t > t[-1] - 0.5
    assert abs(vz[settled]).max() < 2e-3
    assert fz[settled].mean() == pytest.approx(f_des, abs=1.0)
    _assert_within_limits(cs, results)


def test_dither_torques_are_in_quadrature_about_task_x_and_y(big_rotor_run):
    ins = big_rotor_run[1][-1]
    t = ins.column("t")
    amp, freq = TABLE_II["big_rotor"]["dither_amplitude"], 2.0
    assert np.allclose(ins.column("tx_des"), amp * np.sin(2 * np.pi * freq * t))
    assert np.allclose(ins.column("ty_des"), amp * np.cos(2 * np.pi * freq * t))
    settled = t > t[-1] - 0.5  # at the bottom the measured torques follow the dither (bounded)
    assert np.abs(ins.column("tx")[settled]).max() < 1.5 * amp


def test_symmetric_move_reaches_where_the_full_pose_move_hits_joint_limits(cell):
    """Rotating the goal by 170° about the rotor axis: a full-pose move runs joint 7 into its limit."""
    cs = make_cell_sim(cell)
    frame = next(f for f in cell.world.part("big_rotor").frames if f.name == "big_rotor_grasp")
    goal, off = L.grasp_goal(frame, 0.1)
    turned = Pose.from_matrix(off.matrix() @ Pose(xyz=[0, 0, 0], wxyz=[math.cos(1.48), 0, 0, -math.sin(1.48)]).matrix())
    full = cs.runner.run(L.move_cartesian(goal, turned, timeout=6.0))
    assert (full.event, full.outcome) == ("timeout", "failure")
    assert cs.sim.violations() == []  # the set constraint stopped it, the simulator never had to clip
    cs = make_cell_sim(cell)
    sym = cs.runner.run(L.move_cartesian_symmetric(goal, turned, timeout=6.0))
    assert (sym.event, sym.outcome) == ("reached", "success")


def test_guarded_move_fails_when_it_travels_too_far(cell):
    cs = make_cell_sim(cell)
    res = cs.runner.run(L.guarded_cartesian(frame="tcp", max_travel=0.03))
    assert (res.event, res.outcome) == ("too_far", "failure")
    robot = cs.robot
    T0, T1 = robot.fk(res.log[0, 1:8]), robot.fk(cs.sim.q)
    travel = T1[:3, 3] - T0[:3, 3]
    assert travel @ T0[:3, 2] == pytest.approx(0.03, abs=1e-3)   # along the TCP's own z
    assert np.linalg.norm(travel) == pytest.approx(0.03, abs=1e-3)
    assert res.t == pytest.approx(0.03 / 0.02, abs=0.05)


def test_close_gripper_away_from_a_part_raises_grasp_missed(cell):
    cs = make_cell_sim(cell)
    res = cs.runner.run(L.close_gripper())
    assert (res.event, res.outcome) == ("grasp_missed", "failure")


def test_a_part_presented_4mm_off_lands_on_the_face_and_jams_within_a_second(cell):
    """The rotor is 4 mm from where the robot believes (beyond chamfer and clearance): it is grasped with that
    error, lands on the housing's face, and `jammed` ends the insertion within 1 s (default parameters)."""
    off = Scenario(offsets={"small_rotor": Pose(xyz=[0.004, 0, 0], wxyz=[1, 0, 0, 0])})
    cs, results = _insert(cell, "small_rotor", scenario=off)
    assert results[-1].skill == "cylinder_insert"
    assert (results[-1].event, results[-1].outcome) == ("jammed", "failure")
    assert results[-1].t <= 1.0
    grasped = next(e for e in cs.sim.events if e.kind == "grasped")
    assert grasped.detail["position_error"] == pytest.approx(0.004, abs=6e-4)


def test_cylinder_insert_stops_on_the_safety_wrench(cell):
    cs, results = _insert(cell, "small_rotor", safety_force=8.0)
    assert (results[-1].skill, results[-1].event, results[-1].outcome) == ("cylinder_insert", "safety_wrench", "failure")


def test_spec_validation_names_what_is_wrong(cell):
    spec = L.move_cartesian("housing_top")
    data = spec.model_dump()
    data["constraints"][0]["gain"] = "$not_a_parameter"
    with pytest.raises(ValueError, match=r"\$not_a_parameter"):
        AtomicSkillSpec(**data)
    cs = make_cell_sim(cell)
    with pytest.raises(SkillError, match="no_such_frame"):
        cs.runner.run(L.move_cartesian("no_such_frame"))
    with pytest.raises(SkillError, match="big_rotor_body.*nothing held"):
        cs.runner.run(L.guarded_cartesian(frame="big_rotor_body"))


def test_specs_are_declarative_json(cell):
    spec = L.cylinder_insert("insert_bigrotor_task", -33.5, 1.33, depth=0.19)
    again = AtomicSkillSpec.model_validate_json(spec.model_dump_json())
    assert again == spec
    assert again.resolved().constraints[0].admittance.setpoint == [0.0, 0.0, -33.5, 0.0, 0.0, 0.0]


def test_a_run_is_deterministic_for_a_seed(cell):
    from skills.sim import SimConfig

    def run(seed):
        cs = make_cell_sim(cell, SimConfig(seed=seed), sensor_noise=(0.5, 0.02), sensor_bias=(0.2, 0, 0, 0, 0, 0))
        spec = L.cylinder_insert("tcp", -20.0, 1.0, depth=0.5, timeout=0.3)  # in free air: noise-driven motion
        return cs.runner.run(spec).log
    a, b, c = run(1), run(1), run(2)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_a_held_part_frame_used_first_time_starts_from_its_true_pose(cell):
    """@start of a held-part frame that the model has not seen before is where that frame really is."""
    cs = make_cell_sim(cell)
    task = cell.insert_for("small_rotor")
    assert run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame))[-1].ok
    hold = cs.runner.run(L.move_cartesian("@start", frame=task.task_frame, timeout=0.5, name="hold"))
    assert (hold.event, hold.outcome) == ("reached", "success") and hold.t < 0.01


def test_the_null_space_solver_runs_the_same_skills(cell):
    cs = make_cell_sim(cell, solver="nullspace")
    results = run_chain(cs.runner, grasp_specs(cell.world, "big_rotor_grasp"))
    assert [(r.skill, r.event) for r in results] == [
        ("pregrasp", "reached"), ("grasp", "reached"), ("close_gripper", "gripper_closed"), ("postgrasp", "reached")]
    assert cs.sim.held == "big_rotor" and cs.sim.violations() == []


def test_insertion_survives_a_low_level_lag_and_transport_delay(cell):
    from skills.sim import SimConfig

    # a transport delay and a lag shrink the damping loop's margin (K·k·dt < 1 holds without them): this
    # runs at a tenth of the cell's contact stiffness with twice the force gain, K·k·dt = 0.1
    cs = make_cell_sim(cell, SimConfig(delay_cycles=5, lag_time_constant=0.01),
                       contact_params=ContactParams(stiffness=1e5))
    task = cell.insert_for("big_rotor")
    results = run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame) + insert_specs(
        task.task_frame, task.hole_frame, task.seat_depth, **TABLE_II["big_rotor"],
        gains=[0.001] * 3 + L.FORCE_GAINS[3:], seat_tolerance=5e-4))
    assert (results[-1].skill, results[-1].event) == ("cylinder_insert", "inserted")
    assert cs.sim.violations() == []


def test_the_gain_bound_is_the_delayed_loops_stability_limit():
    """The closed form 2 sin(π/(4d + 2)) of x[n+1] = x[n] − a·x[n−d] against the roots of its polynomial."""
    from skills.atomic.gain_bound import gain_bound, spectral_radius, stability_limit

    for d in (0, 1, 2, 5):
        a = stability_limit(d)
        assert spectral_radius(0.99 * a, d) < 1.0 < spectral_radius(1.01 * a, d)
    assert stability_limit(1) == pytest.approx(1.0) and gain_bound(0) == 1.0  # the documented K·k·dt < 1
    # x[n+1] = x[n] − a·x[n−5] simulated: just below the limit it dies out, just above it grows
    for factor, grows in ((0.95, False), (1.05, True)):
        a, x = factor * stability_limit(5), [1.0] * 6
        for _ in range(3000):
            x.append(x[-1] - a * x[-6])
        assert (abs(x[-1]) > 1.0) == grows
    lag = 0.001 / (0.01 + 0.001)  # a 10 ms lag at 1 kHz narrows it further
    assert spectral_radius(0.99 * stability_limit(5, lag), 5, lag) < 1.0 < spectral_radius(1.01 * stability_limit(5, lag), 5, lag)
    assert stability_limit(5, lag) < stability_limit(5)


def test_a_gain_inside_the_undelayed_bound_is_rescaled_for_a_transport_delay(cell):
    """K·k·dt = 0.3 passes the undelayed bound (1) but a 5-cycle delay makes the limit 2 sin(π/22) = 0.285:
    unchecked the insertion blows up to the safety stop, checked it is rescaled (recorded with the delay) and
    presses steadily."""
    from skills.sim import SimConfig

    gains = [0.003] * 3 + L.FORCE_GAINS[3:]  # at 1e5 N/m and 1 ms: K·k·dt = 0.3
    runs = {}
    for checked in (False, True):
        cs = make_cell_sim(cell, SimConfig(delay_cycles=5), contact_params=ContactParams(stiffness=1e5))
        if not checked:
            cs.runner.contact_stiffness = None
        task = cell.insert_for("big_rotor")
        results = run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame) + insert_specs(
            task.task_frame, task.hole_frame, task.seat_depth, **TABLE_II["big_rotor"], gains=gains),
            last_duration=1.0)
        runs[checked] = ins = results[-1]
        assert ins.skill == "cylinder_insert"
    f = {c: np.linalg.norm(r.log[:, 8:11], axis=1) for c, r in runs.items()}
    assert runs[False].event == "safety_wrench" and f[False].max() > 500.0
    adj = runs[True].adjustments
    assert adj and adj[0]["bound"] == pytest.approx(0.3) and adj[0]["delay_cycles"] == 5
    assert adj[0]["limit"] == pytest.approx(math.sin(math.pi / 22)) and adj[0]["scale"] == pytest.approx(0.5 * adj[0]["limit"] / 0.3)
    assert runs[True].event != "safety_wrench" and f[True].max() < 50.0


def _in_hand_tilt(T_tcp_part: np.ndarray) -> float:
    """The angle, rad, of the part's axis (its z) off the TCP's z line in the hand."""
    return math.acos(min(1.0, abs(float(T_tcp_part[2, 2]))))


def test_the_grasp_compliance_turns_a_grasp_tilt_into_drag_and_friction_in_the_fingers_caps_it(cell):
    """Paper 4 saw ~10 N of friction. The rotor stands 0.4° tilted on the shelf (the robot does not know), so
    it is grasped tilted. With the pure damping law (K_θ = 0) it aligns itself in the bore and drags little.
    In a rigid hand with the grasp's rotational stiffness K_θ it presses on the wall and drags several N,
    roughly constant once engaged. But K_θ·0.4° exceeds τ_slip = μF·span/2, what friction at the grip force
    holds: with the default grasp the part turns in the fingers towards the bore's axis, the turn stays in
    the hand, the drag late in the travel is well below the rigid hand's, and it still seats."""
    from skills.sim.grasp import DEFAULT_GRASP

    tilt = math.radians(0.4)
    assert DEFAULT_GRASP.rotational_stiffness * tilt > DEFAULT_GRASP.slip_torque  # the case is past slip onset
    tilted = Scenario(offsets={"big_rotor": Pose(xyz=[0, 0, 0], wxyz=[math.cos(tilt / 2), math.sin(tilt / 2), 0, 0])})
    drags, sims = {}, {}
    for case, k_rot, grasp in (("free", 0.0, None), ("rigid", "grasp", None), ("default", "grasp", DEFAULT_GRASP)):
        cs = make_cell_sim(cell, scenario=tilted, grasp=grasp)
        task = cell.insert_for("big_rotor")
        tab = TABLE_II["big_rotor"]
        results = run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame) + insert_specs(
            task.task_frame, task.hole_frame, task.seat_depth, tab["insertion_force"], tab["dither_amplitude"],
            rotational_stiffness=k_rot))
        ins = results[-1]
        assert (ins.skill, ins.event, ins.outcome) == ("cylinder_insert", "inserted", "success")
        t, fz = ins.column("t"), ins.column("fz")
        travel = fz[(t > 0.3) & (t < ins.t - 0.3)]
        drags[case] = np.array([c.mean() for c in np.array_split(travel, 5)[1:]])  # once engaged
        sims[case] = cs.sim
        _assert_within_limits(cs, results)
    assert np.abs(drags["free"]).max() < 0.5 * np.abs(drags["rigid"]).min()
    steady = drags["rigid"]
    assert steady.mean() < -3.0                                   # several N against the motion
    assert np.abs(steady - steady.mean()).max() < 0.3 * abs(steady.mean())  # roughly constant
    # the default grasp: friction gives way, the part turns in the fingers towards the bore's axis and keeps it
    sim = sims["default"]
    t_insert = sim.t - results[-1].t
    assert any(e.kind == "grasp_slipped" and e.t >= t_insert for e in sim.events)
    in_hand = np.linalg.inv(sim.T_world_tcp) @ sim.part_pose["big_rotor"]
    assert _in_hand_tilt(sim.T_tcp_held) == pytest.approx(tilt, rel=0.05)  # as grasped
    assert 0.1 * tilt < tilt - _in_hand_tilt(in_hand) < tilt                 # turned, not past the bore's axis
    assert _in_hand_tilt(np.linalg.inv(sims["rigid"].T_world_tcp) @ sims["rigid"].part_pose["big_rotor"]) == (
        pytest.approx(tilt, rel=0.05))                                       # the rigid hand keeps its tilt
    assert abs(drags["default"][-1]) < 0.75 * abs(drags["rigid"][-1])
    assert abs(drags["default"][-1]) > abs(drags["free"][-1])               # what friction holds still presses


def test_a_monitor_reads_a_frame_no_constraint_uses(cell):
    """The travel of the flange (no constraint moves it explicitly) ends a TCP guarded move like the TCP's."""
    ends = {}
    for frame in ("tcp", "flange"):
        cs = make_cell_sim(cell)
        spec = L.guarded_cartesian(frame="tcp", speed=0.02, max_travel=0.01).model_dump()
        spec["monitors"][1]["frame"] = frame
        res = cs.runner.run(AtomicSkillSpec.model_validate(spec))
        assert (res.event, res.outcome) == ("too_far", "failure")
        ends[frame] = res.t
    assert ends["flange"] == pytest.approx(ends["tcp"], abs=0.02)  # 1 cm at 2 cm/s: ~0.5 s either way


def test_a_free_space_move_into_the_housing_stops_on_collision(cell):
    """The held rotor sent 5 mm into the housing's top face, beside its bore: the move ends `collision` at the
    collision force (the arm's collision detection), instead of pushing on at the contact stiffness."""
    cs = make_cell_sim(cell)
    task = cell.insert_for("small_rotor")
    beside = Pose(xyz=[0.05, 0.0, -0.005], wxyz=[0, 1, 0, 0])  # 50 mm off the axis: over the face, r = 30.5 mm
    specs = grasp_specs(cell.world, task.grasp_frame) + [
        L.move_cartesian(task.hole_frame, L.above(0.02), frame=task.task_frame, symmetric=True, name="above"),
        L.move_cartesian(task.hole_frame, beside, frame=task.task_frame, symmetric=True, speed=0.02, name="into")]
    results = run_chain(cs.runner, specs)
    assert [r.event for r in results] == ["reached"] * 2 + ["gripper_closed"] + ["reached"] * 2 + ["collision"]
    log = results[-1]
    peak = float(np.sqrt(np.max(log.column("fx") ** 2 + log.column("fy") ** 2 + log.column("fz") ** 2)))
    assert 0.8 * L.COLLISION_FORCE <= peak < 1.5 * L.COLLISION_FORCE  # the log's last row is a step before the stop
