"""The atomic skills of paper 4, as spec builders: application parameters in, an AtomicSkillSpec out.

Each builder only fills a declarative spec (parameters, constraints, monitors); nothing here runs.
"""
from __future__ import annotations

import math

from skills.atomic.spec import AtomicSkillSpec, FrameRef
from skills.world import Pose, WorldFrame

MOVE_SPEED = 0.15          # m/s per Cartesian axis
MOVE_ANGULAR_SPEED = 0.6   # rad/s per axis
MOVE_GAIN = 3.0            # 1/s
# K_f m/(N s) x3 and K_τ rad/(N m s) x3 (paper 7 used 0.01 / 0.1 at 125 Hz). At 1 kHz the damping loop
# gain K·k_contact·dt must stay below 1 for every contact (the runner checks it at skill start): K_f here
# gives 0.5 with the cell's contact stiffness of 1e6 N/m.
FORCE_GAINS = [0.0005, 0.0005, 0.0005, 0.02, 0.02, 0.02]


def offset_z(dz: float) -> Pose:
    """An offset along a frame's own z (negative: back out along an approach that points along +z)."""
    return Pose(xyz=[0.0, 0.0, dz], wxyz=[1.0, 0.0, 0.0, 0.0])


def grasp_goal(frame: WorldFrame, standoff: float = 0.0) -> tuple[str, Pose]:
    """(goal frame, offset) for the TCP at a grasp frame, backed off `standoff` m against the approach."""
    T = frame.tcp_offset()
    T[:3, 3] = -standoff * T[:3, 2]
    return frame.name, Pose.from_matrix(T)


def above(distance: float) -> Pose:
    """Offset for a task frame facing a seat or hole frame (z out of it): `distance` above, its z turned
    about x to point in (the package's convention for task frames: x kept, y and z reversed)."""
    return Pose(xyz=[0.0, 0.0, distance], wxyz=[0.0, 1.0, 0.0, 0.0])


def _speed_limits(frame: str) -> list[dict]:
    return [
        {"name": "linear_speed", "kind": "velocity_set", "hard": True, "lower": "$speed_lower", "upper": "$speed",
         "output": {"type": "world_twist", "frame": frame, "axes": [0, 1, 2]}},
        {"name": "angular_speed", "kind": "velocity_set", "hard": True, "lower": "$angular_speed_lower",
         "upper": "$angular_speed", "output": {"type": "world_twist", "frame": frame, "axes": [3, 4, 5]}},
    ]


def _speed_params(speed: float, angular_speed: float) -> dict[str, float]:
    return {"speed": speed, "speed_lower": -speed, "angular_speed": angular_speed,
            "angular_speed_lower": -angular_speed}


def _hold(frame: str) -> list[dict]:
    start = {"frame": "@start"}
    return [
        {"name": "hold_position", "kind": "equality", "gain": 5.0,
         "output": {"type": "frame_position", "frame": frame, "goal": start}},
        {"name": "hold_orientation", "kind": "equality", "gain": 5.0,
         "output": {"type": "frame_orientation", "frame": frame, "goal": start}},
    ]


COLLISION_FORCE = 100.0   # N at the wrist that stops a free-space move (a position-controlled insert drags ~10 N)
COLLISION_TORQUE = 10.0   # N m


def move_cartesian(goal: str, offset: Pose | None = None, frame: str = "tcp", symmetric: bool = False,
                   speed: float = MOVE_SPEED, angular_speed: float = MOVE_ANGULAR_SPEED, gain: float = MOVE_GAIN,
                   position_tolerance: float = 5e-4, angle_tolerance: float = 5e-3, timeout: float = 20.0,
                   collision_force: float = COLLISION_FORCE, collision_torque: float = COLLISION_TORQUE,
                   name: str | None = None) -> AtomicSkillSpec:
    """Move `frame` (a robot frame or a frame of the held part) to `goal` (+offset) under speed limits.

    With `symmetric`, only the z axes are aligned: the rotation about the part's symmetry axis stays free.
    A free-space move that meets more than `collision_force` / `collision_torque` at the wrist ends `collision`
    (the arm's collision detection): it never pushes on through what it ran into.
    """
    ref = FrameRef(frame=goal, offset=offset).model_dump()
    rot = ({"name": "axis", "kind": "equality", "gain": "$gain", "output": {"type": "frame_axis", "frame": frame, "goal": ref}}
           if symmetric else
           {"name": "orientation", "kind": "equality", "gain": "$gain",
            "output": {"type": "frame_orientation", "frame": frame, "goal": ref}})
    return AtomicSkillSpec(
        name=name or f"move_to_{goal}", skill="move_cartesian_symmetric" if symmetric else "move_cartesian",
        parameters={**_speed_params(speed, angular_speed), "gain": gain,
                    "position_tolerance": position_tolerance, "angle_tolerance": angle_tolerance, "timeout": timeout,
                    "collision_force": collision_force, "collision_torque": collision_torque},
        constraints=[{"name": "position", "kind": "equality", "gain": "$gain",
                      "output": {"type": "frame_position", "frame": frame, "goal": ref}}, rot, *_speed_limits(frame)],
        monitors=[
            {"event": "reached", "outcome": "success", "type": "pose_reached", "frame": frame, "goal": ref,
             "threshold": "$position_tolerance", "angle_tolerance": "$angle_tolerance", "symmetric": symmetric},
            {"event": "timeout", "outcome": "failure", "type": "timeout", "duration": "$timeout"},
            {"event": "collision", "outcome": "failure", "type": "wrench_above", "frame": frame,
             "threshold": "$collision_force", "torque_threshold": "$collision_torque"},
        ],
        inputs=["joint_position", "wrench"], outputs=["t", "q"], max_duration=timeout + 1.0,
    )


def move_cartesian_symmetric(goal: str, offset: Pose | None = None, frame: str = "tcp", **kw) -> AtomicSkillSpec:
    return move_cartesian(goal, offset, frame, symmetric=True, **kw)


def guarded_cartesian(frame: str = "tcp", speed: float = 0.02, force_threshold: float = 10.0,
                      max_travel: float = 0.05, exact_twist: bool = False, name: str | None = None) -> AtomicSkillSpec:
    """Move along `frame`'s z at `speed` until |F| > threshold (contact); fail after `max_travel`.

    `exact_twist` makes the twist a hard row: as a soft one the QP's joint-velocity regularisation biases it (by
    ~c = 1e-3 of the speed, into the other axes); a place, with no chamfer to centre the part, drifted 45 um
    sideways and tilted 64 urad over its 20 mm approach."""
    return AtomicSkillSpec(
        name=name or "guarded_cartesian", skill="guarded_cartesian", inputs=["wrench", "joint_position"],
        parameters={"speed": speed, "force_threshold": force_threshold, "max_travel": max_travel},
        constraints=[{"name": "approach", "kind": "velocity_equality", "hard": exact_twist,
                      "target": [0.0, 0.0, "$speed", 0.0, 0.0, 0.0], "output": {"type": "task_twist", "frame": frame}},
                     # a zero-gain admittance row binds the F/T input to this frame; its target is the motion
                     ],
        monitors=[
            {"event": "contact", "outcome": "success", "type": "force_above", "frame": frame,
             "threshold": "$force_threshold"},
            {"event": "too_far", "outcome": "failure", "type": "travel_above", "frame": frame, "threshold": "$max_travel"},
        ],
        outputs=["t", "q", "wrench"], max_duration=max_travel / speed * 2 + 1.0,
    )


SEAT_TOLERANCE = 5e-5      # m: seated within this of the CAD seat depth
SEAT_FORCE_BAND = 0.1      # the axial force within 10 % of its set-point ...
SEAT_HOLD = 0.2            # ... for this long, s (paper 4: v → 0 and F_z settles at the set-point)
TIP_ANGLE = math.radians(1.0)  # the part's axis this far from the hole's: tipped
JAM_TIME = 0.5             # s of no axial progress (along the hole's axis) ...
JAM_PROGRESS = 2.5e-4      # ... less than this, m ...
JAM_FORCE = 5.0            # ... under a lateral force above this, N, ...
JAM_TORQUE = 0.5           # ... or a lateral torque above this, N m: jammed


def cylinder_insert(frame: str, insertion_force: float, dither_amplitude: float, depth: float,
                    hole_frame: str | None = None, dither_frequency: float = 2.0, gains: list[float] | None = None,
                    seat_tolerance: float = SEAT_TOLERANCE, seat_force_band: float = SEAT_FORCE_BAND,
                    seat_hold: float = SEAT_HOLD, tip_angle: float = TIP_ANGLE, jam_time: float = JAM_TIME,
                    jam_progress: float = JAM_PROGRESS, jam_force: float = JAM_FORCE, jam_torque: float = JAM_TORQUE,
                    stall_time: float = 1.5, stall_progress: float = 5e-4, safety_force: float = 150.0,
                    safety_torque: float = 15.0, timeout: float = 30.0, name: str | None = None,
                    rotational_stiffness: float | str = "grasp") -> AtomicSkillSpec:
    """Force setpoint `insertion_force` along the task frame's z (paper sign: negative = pushing in),
    zero force and torque on the other axes, dither about x and y.

    `depth` is where the task frame sits at the seat: below the mouth of `hole_frame` (z out of the hole),
    or, without one, advanced from the start. `inserted` means seated: within `seat_tolerance` of that depth
    with the axial force within `seat_force_band` of the set-point for `seat_hold` s. `tipped`: the part's
    axis more than `tip_angle` from the hole's. `jammed`: less than `jam_progress` along the hole's axis in
    `jam_time` under a lateral force or torque, short of the seat.
    `rotational_stiffness` (N m/rad) pulls the orientation back to the start's, so a tilted peg drags on the
    wall; "grasp" (the default) takes the grasp's own stiffness from the runner's gripper model, 0 is the
    pure damping law (the part turns freely)."""
    hole = None if hole_frame is None else {"frame": hole_frame}
    seated = {"event": "inserted", "outcome": "success", "type": "seated", "frame": frame, "goal": hole,
              "depth": "$seat_depth", "tolerance": "$seat_tolerance", "threshold": "$seat_force_band",
              "setpoint": "$insertion_force", "hold": "$seat_hold"}
    monitors = [seated]
    if hole is not None:
        monitors += [
            {"event": "tipped", "outcome": "failure", "type": "tipped", "frame": frame, "goal": hole,
             "angle_tolerance": "$tip_angle"},
            {"event": "jammed", "outcome": "failure", "type": "jammed", "frame": frame, "goal": hole,
             "threshold": "$jam_progress", "duration": "$jam_time", "depth": "$seat_depth",
             "tolerance": "$seat_tolerance", "force_threshold": "$jam_force", "torque_threshold": "$jam_torque"}]
    params = {"insertion_force": insertion_force, "dither_amplitude": dither_amplitude,
              "dither_frequency": dither_frequency, "gains": list(gains or FORCE_GAINS),
              "seat_depth": depth, "seat_tolerance": seat_tolerance, "seat_force_band": seat_force_band,
              "seat_hold": seat_hold, "tip_angle": tip_angle, "jam_time": jam_time, "jam_progress": jam_progress,
              "jam_force": jam_force,
              "jam_torque": jam_torque,
              "stall_time": stall_time, "stall_progress": stall_progress, "safety_force": safety_force,
              "safety_torque": safety_torque, "timeout": timeout}
    admittance = {"gains": "$gains", "setpoint": [0.0, 0.0, "$insertion_force", 0.0, 0.0, 0.0],
                  "dither": {"amplitude": "$dither_amplitude", "frequency": "$dither_frequency"},
                  "rotational_stiffness": rotational_stiffness}
    if not isinstance(rotational_stiffness, str):
        params["rotational_stiffness"] = rotational_stiffness
        admittance["rotational_stiffness"] = "$rotational_stiffness"
    return AtomicSkillSpec(
        name=name or "cylinder_insert", skill="cylinder_insert", inputs=["wrench", "time", "joint_position"],
        parameters=params,
        constraints=[{"name": "admittance", "kind": "velocity_equality", "output": {"type": "task_twist", "frame": frame},
                      "admittance": admittance}],
        monitors=monitors + [
            {"event": "safety_wrench", "outcome": "failure", "type": "wrench_above", "frame": frame,
             "threshold": "$safety_force", "torque_threshold": "$safety_torque"},
            {"event": "stalled", "outcome": "failure", "type": "stalled", "frame": frame, "goal": hole,
             "threshold": "$stall_progress", "duration": "$stall_time", "depth": "$seat_depth"},
            {"event": "timeout", "outcome": "failure", "type": "timeout", "duration": "$timeout"},
        ],
        outputs=["t", "q", "wrench", "twist", "wrench_setpoint", "depth"], max_duration=timeout + 1.0,
    )


def gripper(close: bool, frame: str = "tcp", timeout: float = 3.0) -> AtomicSkillSpec:
    """Hold the current pose while the gripper opens or closes."""
    monitors = [{"event": "gripper_closed" if close else "gripper_opened", "outcome": "success", "type": "gripper_done"},
                {"event": "timeout", "outcome": "failure", "type": "timeout", "duration": "$timeout"}]
    if close:
        monitors.insert(0, {"event": "grasp_missed", "outcome": "failure", "type": "grasp_missed"})
    return AtomicSkillSpec(name="close_gripper" if close else "open_gripper",
                           skill="close_gripper" if close else "open_gripper",
                           parameters={"timeout": timeout}, gripper="close" if close else "open",
                           constraints=_hold(frame), monitors=monitors, max_duration=timeout + 1.0)


def open_gripper(**kw) -> AtomicSkillSpec:
    return gripper(False, **kw)


def close_gripper(**kw) -> AtomicSkillSpec:
    return gripper(True, **kw)


# The turn is an open-loop twist: at weight 1 the QP's q̇ regularisation (c = 1e-3) buys a slower wrist with
# mm/s of lateral TCP velocity (2 rad/s spread over joints 1-6 walked a screw 1.8 mm off its axis in 0.25 s)
TURN_WEIGHT = 1e4


def screw_insert(frame: str, hole_frame: str, pitch: float, engagement_length: float, turn_rate: float = 2.0,
                 axial_force: float = -10.0, reverse_turns: float = 1.5, final_torque: float = 3.0,
                 cross_thread_torque: float = 0.5, depth_tolerance: float = 5e-4, gains: list[float] | None = None,
                 safety_force: float = 100.0, safety_torque: float = 10.0, timeout: float = 30.0,
                 stroke_angle: float | None = None, find_start: bool = True,
                 max_axis_offset: float = 1e-3, max_tilt: float = math.radians(5.0),
                 turn_weight: float = TURN_WEIGHT, tighten: bool = False, name: str | None = None) -> AtomicSkillSpec:
    """Find the thread start by a reverse turn (the engagement drop of about a pitch), then turn in at
    `turn_rate` rad/s with the axial velocity following the pitch and a light axial force. Success only
    with the believed advance (encoders through the belief grasp) at the engagement length below the mouth of
    `hole_frame`, while on the hole's axis: `engaged` there, or `torque_reached` (|τ_z| at `final_torque`)
    there; a torque spike short of it is no success. Cross-thread
    if |τ_z| passes `cross_thread_torque` before that depth; `not_engaged` if the screw's believed axis
    leaves the hole's by more than `max_axis_offset` m or tilts from it by more than `max_tilt` rad (a screw
    in its thread cannot: it has walked out of it). `turn_weight` weighs the turn's twist against the
    CLIK's joint-velocity regularisation (see TURN_WEIGHT).

    A ratchet (a wrist that turns less than the screw must): with `stroke_angle` (rad) the reverse turn
    ends with `search_stroke_done` and the turn-in with `stroke_done` after that angle (the machine
    re-grasps and goes on); a later stroke passes `find_start=False` to turn in at once. With `tighten` the depth
    alone is no success (no `engaged`): only `torque_reached`, the head seated and tightened at the engagement length."""
    hole = {"frame": hole_frame}
    k = list(gains or FORCE_GAINS)
    k[5] = 0.0  # the turn about the screw axis is commanded, not complied
    advance = turn_rate * pitch / (2 * math.pi)
    admit = lambda ff: {"gains": "$gains", "setpoint": [0.0, 0.0, "$axial_force", 0.0, 0.0, 0.0],  # noqa: E731
                        "feedforward": ff}
    twist = {"type": "task_twist", "frame": frame}
    turn_monitors = [] if stroke_angle is None else [
        {"event": "stroke_done", "outcome": "success", "type": "timeout", "duration": "$stroke_time"}]
    search_monitors = [] if stroke_angle is None else [
        {"event": "search_stroke_done", "outcome": "success", "type": "timeout", "duration": "$stroke_time"}]
    find_phases = [
            {"name": "find_thread_start",
             "constraints": [{"name": "reverse_turn", "kind": "velocity_equality", "weight": turn_weight, "output": twist,
                              "admittance": admit([0.0, 0.0, 0.0, 0.0, 0.0, "$reverse_rate"])}],
             "monitors": [{"event": "next", "outcome": "success", "type": "drop_detected", "frame": frame,
                           "threshold": "$drop", "duration": 0.5},
                          {"event": "thread_start_not_found", "outcome": "failure", "type": "timeout",
                           "duration": "$find_time"}, *search_monitors]},
            {"name": "seat_on_thread",  # let the drop finish before turning in (else the start is missed)
             "constraints": [{"name": "settle", "kind": "velocity_equality", "weight": turn_weight, "output": twist,
                              "admittance": admit([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])}],
             "monitors": [{"event": "next", "outcome": "success", "type": "force_above", "frame": frame,
                           "threshold": "$seated_force"}]},
    ] if find_start else []
    return AtomicSkillSpec(
        name=name or "screw_insert", skill="screw_insert", inputs=["wrench", "time", "joint_position"],
        parameters={"gains": k, "axial_force": axial_force, "reverse_rate": -turn_rate, "turn_rate": turn_rate,
                    "advance": advance, "drop": 0.3 * pitch, "seated_force": 0.5 * abs(axial_force), "success_depth": engagement_length - depth_tolerance,
                    "final_torque": final_torque, "cross_thread_torque": cross_thread_torque,
                    "safety_force": safety_force, "safety_torque": safety_torque,
                    "find_time": reverse_turns * 2 * math.pi / turn_rate, "timeout": timeout,
                    "stroke_time": (stroke_angle or 0.0) / turn_rate, "max_axis_offset": max_axis_offset,
                    "max_tilt": max_tilt},
        phases=[*find_phases,
            {"name": "turn_in",
             "constraints": [{"name": "turn", "kind": "velocity_equality", "weight": turn_weight, "output": twist,
                              "admittance": admit([0.0, 0.0, "$advance", 0.0, 0.0, "$turn_rate"])}],
             "monitors": [*([] if tighten else [{"event": "engaged", "outcome": "success", "type": "depth_reached",
                                                 "frame": frame, "goal": hole, "threshold": "$success_depth"}]),
                          {"event": "cross_thread", "outcome": "failure", "type": "torque_above_before_depth",
                           "frame": frame, "goal": hole, "threshold": "$cross_thread_torque",
                           "depth": "$success_depth"},
                          {"event": "torque_reached", "outcome": "success", "type": "torque_above_at_depth",
                           "frame": frame, "goal": hole, "threshold": "$final_torque", "depth": "$success_depth"},
                          *turn_monitors]},
        ],
        monitors=[{"event": "safety_wrench", "outcome": "failure", "type": "wrench_above", "frame": frame,
                   "threshold": "$safety_force", "torque_threshold": "$safety_torque"},
                  {"event": "not_engaged", "outcome": "failure", "type": "off_axis", "frame": frame, "goal": hole,
                   "threshold": "$max_axis_offset"},
                  {"event": "not_engaged", "outcome": "failure", "type": "tipped", "frame": frame, "goal": hole,
                   "angle_tolerance": "$max_tilt"},
                  {"event": "timeout", "outcome": "failure", "type": "timeout", "duration": "$timeout"}],
        outputs=["t", "q", "wrench", "twist", "depth"], max_duration=timeout + 1.0,
    )
