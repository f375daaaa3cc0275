"""`arbench bench fidelity`: does the simulated cell behave like the physics it claims, through the full robot?

Each figure comes from a run of the compressor cell (grasp, approach, insertion), never from a constant:
- `seat_*`: both rotors seated with the nominal plan; the part's true pose relative to the housing against the
  CAD assembled pose (this is scoring, the one place that compares the truth with the CAD), and the axial
  force over the seating hold against its set-point;
- `drag_over_mu_wall`: per μ, the drag the F/T sensor measures along the hole's axis during a steady insertion
  with the rotor pressed against the wall by a 10 N lateral set-point (no dither, so the wall slides axially),
  over μ times the walls' normal force;
- `tip_detect_s`: the housing 2 mm from where the robot believes, from first contact to `tipped`/`jammed`;
- `unstable_gains_handled`: 10× contact stiffness at a 2 ms step (K·k·dt = 10), the rotor pressed on the
  housing's face beside its bore (FACE_OFFSET): refused with the three values named, and rescaled without exploding (after the approach's impact has rung out, IMPACT_S, the force stays
  below the safety limit); the same run with the check off is the baseline that explodes;
- `presentation_3mm_event`: the big rotor presented 3 mm off, the nominal plan, the event it ends with;
- `demo_drag_n` beside paper 4's ~10 N: the mean axial force during the nominal big-rotor insertion's travel,
  and `tilted_grasp_drag_n`, the same with the rotor standing 0.4° tilted on the shelf (grasped tilted).
- `oversize_depth_mm`: the contact layer's `push_oversize_peg` (a big rotor 0.01 mm wider than its bore under
  −33.5 N for 5 s) at the cell's stiffness for the rotor on the housing.
The time figures are simulated seconds.
"""
from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from skills.atomic import library as L
from skills.atomic.exceptions import SkillError
from skills.atomic.spec import AtomicSkillSpec, FrameRef
from skills.atomic.sequence import grasp_specs, insert_specs, run_chain
from skills.contact import ContactParams, MaterialPair
from skills.contact.oversize import push_oversize_peg
from skills.scenario import Scenario
from skills.sim.cell import (CELL_CONTACT_STIFFNESS, ROTOR_SEAT_STIFFNESS, TABLE_II, Cell, cell_contact_params,
                             compressor_cell, make_cell_sim)
from skills.sim.simulator import SimConfig
from skills.world import Pose

ROTORS = ("small_rotor", "big_rotor")
MUS = (0.05, 0.1, 0.2, 0.4)
PAPER4_DRAG_N = 10.0
FIRST_CONTACT_N = 1.0  # |F| that counts as first contact in the guarded approach
SIDE_FORCE_N = 10.0  # the drag run's lateral set-point: the rotor pressed against the bore's wall
IMPACT_S = 0.1  # the guarded approach's last step (20 mm/s into the stiffer contact) rings out within this
FACE_OFFSET = 0.004  # the unstable-gains case's housing offset: the rotor (75.5 mm) lands on the face beside its bore


def _offset(dx: float = 0.0, tilt_deg: float = 0.0) -> Pose:
    a = math.radians(tilt_deg) / 2
    return Pose(xyz=[dx, 0.0, 0.0], wxyz=[math.cos(a), math.sin(a), 0.0, 0.0])


def insertion(cell: Cell, part: str, *, scenario: Scenario | None = None, contact_params: ContactParams | None = None,
              config: SimConfig | None = None, last_duration: float | None = None, runner_kw: dict | None = None,
              **insert_kw):
    """Grasp `part` and insert it with the nominal plan (Table II); the cell-sim and the chain's results."""
    cs = make_cell_sim(cell, config, contact_params=contact_params, scenario=scenario)
    for k, v in (runner_kw or {}).items():
        setattr(cs.runner, k, v)
    task = cell.insert_for(part)
    tab = {**TABLE_II[part], **{k: insert_kw.pop(k) for k in ("dither_amplitude",) if k in insert_kw}}
    specs = grasp_specs(cell.world, task.grasp_frame) + insert_specs(
        task.task_frame, task.hole_frame, task.seat_depth, tab["insertion_force"], tab["dither_amplitude"], **insert_kw)
    return cs, run_chain(cs.runner, specs, last_duration=last_duration)


def _rotation_angle(R: np.ndarray) -> float:
    return math.acos(max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0)))


def seat(cell: Cell, part: str) -> dict[str, Any]:
    """Seat `part`; its true pose error against the CAD assembled pose, and the force error over the hold."""
    cs, results = insertion(cell, part)
    ins = results[-1]
    task = cell.insert_for(part)
    f_des = TABLE_II[part]["insertion_force"]
    t, fz = ins.column("t"), ins.column("fz")
    hold = t >= ins.t - L.SEAT_HOLD
    T_rel = np.linalg.inv(cs.sim.part_pose[task.hole_part]) @ cs.sim.part_pose[part]
    E = np.linalg.inv(task.seated_pose(cell.world)) @ T_rel
    world_part = cell.world.part(part)
    if world_part.symmetry_frame:  # the turn about its own symmetry axis is free (the task leaves it open)
        axis = world_part.frames[[f.name for f in world_part.frames].index(world_part.symmetry_frame)].pose.matrix()[:3, 2]
        angle = math.acos(max(-1.0, min(1.0, float(axis @ E[:3, :3] @ axis))))
    else:
        angle = _rotation_angle(E[:3, :3])
    travel = (t > 0.3) & (t < ins.t - 1.0)
    return {"event": ins.event, "skill": ins.skill, "t": round(ins.t, 3),
            "position_error_mm": float(np.linalg.norm(E[:3, 3]) * 1e3),
            "angle_error_deg": math.degrees(angle),
            "force_error_pct": float(np.max(np.abs(fz[hold] - f_des)) / abs(f_des) * 100) if hold.any() else math.inf,
            "travel_drag_n": float(np.mean(fz[travel])) if travel.any() else math.nan}


class _WallRecorder:
    """Wraps the contact model: the walls' normal force per step (the friction law's other side)."""

    def __init__(self, model) -> None:
        self.model, self.wall_normal = model, []

    def set_held(self, part):
        self.model.set_held(part)

    def step(self, T, twist, dt):
        res = self.model.step(T, twist, dt)
        # the bore's wall on the peg's tip ring, and the bore's mouth edge on the peg's side
        self.wall_normal.append(res.normal_force("wall") + res.normal_force("peg_side"))
        return res

    def __getattr__(self, name):
        return getattr(self.model, name)


def _axial_forces(cs, task, rows: np.ndarray) -> np.ndarray:
    """The F/T readings of log rows (task axes) along the believed hole's axis: the robot's own measure of the
    drag (the walls' normal forces, perpendicular to that axis, drop out)."""
    R_tcp_task = cs.runner.moved_frame(task.task_frame).offset[:3, :3]
    hole_axis = cs.runner.goal_matrix(FrameRef(frame=task.hole_frame), None)[:3, 2]
    return np.array([abs(float(hole_axis @ (cs.robot.fk(r[1:8])[:3, :3] @ R_tcp_task @ r[8:11]))) for r in rows])


def drag_over_mu_wall(cell: Cell, mus=MUS, part: str = "big_rotor", tilt_deg: float = 0.0,
                      side_force: float = SIDE_FORCE_N, seconds: float = 3.0) -> list[tuple[float, float]]:
    """Per μ: the measured axial drag over μ × the walls' normal force, and the drag itself (N), during
    `seconds` of steady insertion with the rotor pressed against the wall by a `side_force` set-point (task x)."""
    out = []
    scenario = Scenario(offsets={part: _offset(tilt_deg=tilt_deg)}) if tilt_deg else None
    for mu in mus:
        cs, results = insertion(cell, part, scenario=scenario, contact_params=cell_contact_params(mu=mu),
                                dither_amplitude=0.0, last_duration=0.0)
        if not results[-1].ok and results[-1].skill != "cylinder_insert":
            raise RuntimeError(f"drag run failed at {results[-1].skill}: {results[-1].event}")
        rec = _WallRecorder(cs.sim.contact)
        cs.sim.contact = rec
        task = cell.insert_for(part)
        spec = L.cylinder_insert(task.task_frame, TABLE_II[part]["insertion_force"], 0.0, depth=task.seat_depth,
                                 hole_frame=task.hole_frame).model_dump()
        spec["constraints"][0]["admittance"]["setpoint"][0] = side_force  # the wall pushes back with it
        spec = AtomicSkillSpec.model_validate(spec)
        res = cs.runner.run(spec, stop_on_event=False, duration=seconds)
        wall = np.array(rec.wall_normal[:len(res.log)])
        steady = np.arange(len(res.log) // 3, len(res.log), 10)  # engaged and sliding, every 10th step
        drag = float(np.mean(_axial_forces(cs, task, res.log[steady])))
        out.append((drag / (mu * float(np.mean(wall[steady]))), drag))
    return out


def tilted_grasp_drag(cell: Cell, part: str = "big_rotor", tilt_deg: float = 0.4) -> float:
    """The mean axial force during the travel of an insertion whose part stands `tilt_deg` tilted on the shelf
    (so it is grasped tilted, unknown to the robot): the drag the grasp's compliance presses onto the wall."""
    _, results = insertion(cell, part, scenario=Scenario(offsets={part: _offset(tilt_deg=tilt_deg)}))
    ins = results[-1]
    t = ins.column("t")
    return float(np.mean(ins.column("fz")[(t > 0.3) & (t < ins.t - 1.0)]))


def tip_detect(cell: Cell, part: str = "big_rotor", hole_offset: float = 0.002, **insert_kw) -> dict[str, Any]:
    """The housing `hole_offset` m from the belief: the event, and the time from first contact to it."""
    task = cell.insert_for(part)
    cs, results = insertion(cell, part, scenario=Scenario(offsets={task.hole_part: _offset(dx=hole_offset)}), **insert_kw)
    guarded = next(r for r in results if r.skill == "guarded_cartesian")
    f = np.linalg.norm(guarded.log[:, 8:11], axis=1)
    t_first = float(guarded.column("t")[np.argmax(f > FIRST_CONTACT_N)])
    ins = results[-1]
    return {"event": ins.event, "skill": ins.skill, "seconds": (guarded.t - t_first) + ins.t}


def unstable_gains(cell: Cell, part: str = "big_rotor", stiffness_factor: float = 10.0, dt: float = 0.002,
                   seconds: float = 1.0, face_offset: float = FACE_OFFSET) -> dict[str, Any]:
    """The 10× stiffness, 2 ms case: refused (message), rescaled (peak force, what was recorded), and unchecked.
    The housing is `face_offset` from the belief, so the rotor lands on its flat face and stays in contact:
    the admittance loop against the stiff contact decides, not how the part happens to enter (a grip that
    slips at the impact can let it drop in clean, and an unstable loop out of contact shows nothing)."""
    task = cell.insert_for(part)
    scenario = Scenario(offsets={task.hole_part: _offset(dx=face_offset)})
    params = cell_contact_params(stiffness=CELL_CONTACT_STIFFNESS * stiffness_factor, pairs=[
        MaterialPair(a="steel", b="aluminium", stiffness=ROTOR_SEAT_STIFFNESS * stiffness_factor)])
    out: dict[str, Any] = {}
    for policy in ("refuse", "rescale", "unchecked"):
        kw = {"gain_policy": policy} if policy != "unchecked" else {"contact_stiffness": None}
        try:
            cs, results = insertion(cell, part, scenario=scenario, contact_params=params, config=SimConfig(dt=dt), runner_kw=kw,
                                    last_duration=seconds, safety_force=math.inf, safety_torque=math.inf)
        except SkillError as exc:
            out[policy] = {"refused": True, "message": str(exc)}
            continue
        ins = results[-1]
        f = np.linalg.norm(ins.log[:, 8:11], axis=1)
        after = ins.column("t") >= IMPACT_S
        out[policy] = {"refused": False, "skill": ins.skill, "first_step_force_n": float(f[0]),
                       "peak_force_n": float(np.nanmax(f[after])), "adjustments": ins.adjustments,
                       "finite": bool(np.isfinite(ins.log).all())}
    return out


def unstable_gains_handled(result: dict[str, Any], safety_force: float = 150.0) -> bool:
    refused = result["refuse"].get("refused", False)
    r = result["rescale"]
    rescaled = (not r.get("refused") and r["skill"] == "cylinder_insert" and bool(r["adjustments"])
                and r["finite"] and r["peak_force_n"] < safety_force)
    return refused and rescaled


def presentation_event(cell: Cell, part: str = "big_rotor", mm: float = 3.0) -> dict[str, Any]:
    cs, results = insertion(cell, part, scenario=Scenario(offsets={part: _offset(dx=mm * 1e-3)}))
    last = results[-1]
    return {"skill": last.skill, "event": last.event, "outcome": last.outcome}


def run(log: Callable[[str], None]) -> dict[str, Any]:
    cell = compressor_cell()
    seats = {}
    for part in ROTORS:
        log(f"fidelity: seating the {part} through the full robot")
        seats[part] = s = seat(cell, part)
        log(f"fidelity:   {s['event']} after {s['t']} s: {s['position_error_mm']:.4f} mm, {s['angle_error_deg']:.4f}°, "
            f"force {s['force_error_pct']:.2f} % off its set-point over the hold")
    log(f"fidelity: drag over μ × wall normal force, μ in {list(MUS)}")
    drag = [d for d, _ in drag_over_mu_wall(cell, MUS)]
    log(f"fidelity:   {[round(d, 3) for d in drag]}")
    log("fidelity: the big rotor grasped 0.4° tilted (the robot does not know), the nominal plan")
    tilted = tilted_grasp_drag(cell)
    log(f"fidelity:   drag {tilted:.2f} N during the travel (paper 4: ~{PAPER4_DRAG_N:g} N)")
    log("fidelity: the hole frame 2 mm off")
    tip = tip_detect(cell)
    log(f"fidelity:   {tip['event']} {tip['seconds']:.3f} s after first contact")
    log(f"fidelity: 10x contact stiffness at a 2 ms step, the rotor on the housing face {FACE_OFFSET * 1e3:g} mm off its bore")
    gains = unstable_gains(cell)
    log(f"fidelity:   refused: {gains['refuse'].get('message')}; rescaled: peak {gains['rescale'].get('peak_force_n')} N;"
        f" unchecked (baseline): peak {gains['unchecked'].get('peak_force_n')} N")
    log("fidelity: a peg 0.01 mm oversize under -33.5 N for 5 s (the contact layer's push)")
    oversize = push_oversize_peg(oversize=1e-5, force=-33.5, seconds=5.0, stiffness=ROTOR_SEAT_STIFFNESS)
    log(f"fidelity:   {oversize.depth_mm:.3f} mm past the mouth")
    log("fidelity: the big rotor presented 3 mm off, nominal plan")
    pres = presentation_event(cell)
    log(f"fidelity:   {pres['skill']} -> {pres['event']}")
    worst = lambda key: round(max(s[key] for s in seats.values()), 4)  # noqa: E731
    return {
        "oversize_depth_mm": round(oversize.depth_mm, 4),
        "seat_position_error_mm": worst("position_error_mm"),
        "seat_angle_error_deg": worst("angle_error_deg"),
        "seat_force_error_pct": worst("force_error_pct"),
        "seat_events": {p: s["event"] for p, s in seats.items()},
        "drag_over_mu_wall": [round(d, 4) for d in drag],
        "drag_over_mu_wall_mu": list(MUS),
        "tip_detect_s": round(tip["seconds"], 3),
        "tip_detect_event": tip["event"],
        "unstable_gains_handled": unstable_gains_handled(gains),
        "unstable_gains": {"refused_message": gains["refuse"].get("message"),
                           "rescaled_peak_force_n": gains["rescale"].get("peak_force_n"),
                           "rescaled": gains["rescale"].get("adjustments"),
                           "unchecked_peak_force_n_baseline": gains["unchecked"].get("peak_force_n")},
        "presentation_3mm_event": pres["event"],
        "presentation_3mm": pres,
        "demo_drag_n": round(seats["big_rotor"]["travel_drag_n"], 3),
        "tilted_grasp_drag_n": round(tilted, 3),  # negative: against the motion (paper sign)
        "paper4_drag_n": PAPER4_DRAG_N,
    }
