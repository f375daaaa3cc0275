"""The atomic skills of paper 4, as spec builders: application parameters in, an AtomicSkillSpec out.

Each builder only fills a declarative spec (parameters, constraints, monitors); nothing here runs.
"""
from __future__ import annotations

from skills.atomic.spec import AtomicSkillSpec, FrameRef
from skills.world import Pose, WorldFrame

MOVE_SPEED = 0.15          # m/s per Cartesian axis
MOVE_ANGULAR_SPEED = 0.6   # rad/s per axis
MOVE_GAIN = 3.0            # 1/s
# K_f m/(N s) x3 and K_τ rad/(N m s) x3 (paper 7 used 0.01 / 0.1 at 125 Hz). At 1 kHz the damping loop
# gain K·k_contact·dt must stay well below 1 for every contact, so these suit contact stiffness ~1e5 N/m.
FORCE_GAINS = [0.001, 0.001, 0.001, 0.02, 0.02, 0.02]


def offset_z(dz: float) -> Pose:
    """An offset along a frame's own z (negative: back out along an approach that points along +z)."""
    return Pose(xyz=[0.0, 0.0, dz], wxyz=[1.0, 0.0, 0.0, 0.0])


def grasp_goal(frame: WorldFrame, standoff: float = 0.0) -> tuple[str, Pose]:
    """(goal frame, offset) for the TCP at a grasp frame, backed off `standoff` m against the approach."""
    T = frame.tcp_offset()
    T[:3, 3] = -standoff * T[:3, 2]
    return frame.name, Pose.from_matrix(T)


def above(distance: float) -> Pose:
    """Offset for a task frame facing a hole frame (z out of the hole): `distance` above its mouth, z into it."""
    return Pose(xyz=[0.0, 0.0, distance], wxyz=[0.0, 0.0, 1.0, 0.0])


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


def move_cartesian(goal: str, offset: Pose | None = None, frame: str = "tcp", symmetric: bool = False,
                   speed: float = MOVE_SPEED, angular_speed: float = MOVE_ANGULAR_SPEED, gain: float = MOVE_GAIN,
                   position_tolerance: float = 5e-4, angle_tolerance: float = 5e-3, timeout: float = 20.0,
                   name: str | None = None) -> AtomicSkillSpec:
    """Move `frame` (a robot frame or a frame of the held part) to `goal` (+offset) under speed limits.

    With `symmetric`, only the z axes are aligned: the rotation about the part's symmetry axis stays free.
    """
    ref = FrameRef(frame=goal, offset=offset).model_dump()
    rot = ({"name": "axis", "kind": "equality", "gain": "$gain", "output": {"type": "frame_axis", "frame": frame, "goal": ref}}
           if symmetric else
           {"name": "orientation", "kind": "equality", "gain": "$gain",
            "output": {"type": "frame_orientation", "frame": frame, "goal": ref}})
    return AtomicSkillSpec(
        name=name or f"move_to_{goal}", skill="move_cartesian_symmetric" if symmetric else "move_cartesian",
        parameters={**_speed_params(speed, angular_speed), "gain": gain,
                    "position_tolerance": position_tolerance, "angle_tolerance": angle_tolerance, "timeout": timeout},
        constraints=[{"name": "position", "kind": "equality", "gain": "$gain",
                      "output": {"type": "frame_position", "frame": frame, "goal": ref}}, rot, *_speed_limits(frame)],
        monitors=[
            {"event": "reached", "outcome": "success", "type": "pose_reached", "frame": frame, "goal": ref,
             "threshold": "$position_tolerance", "angle_tolerance": "$angle_tolerance", "symmetric": symmetric},
            {"event": "timeout", "outcome": "failure", "type": "timeout", "duration": "$timeout"},
        ],
        outputs=["t", "q"], max_duration=timeout + 1.0,
    )


def move_cartesian_symmetric(goal: str, offset: Pose | None = None, frame: str = "tcp", **kw) -> AtomicSkillSpec:
    return move_cartesian(goal, offset, frame, symmetric=True, **kw)


def guarded_cartesian(frame: str = "tcp", speed: float = 0.02, force_threshold: float = 10.0,
                      max_travel: float = 0.05, name: str | None = None) -> AtomicSkillSpec:
    """Move along `frame`'s z at `speed` until |F| > threshold (contact); fail after `max_travel`."""
    return AtomicSkillSpec(
        name=name or "guarded_cartesian", skill="guarded_cartesian", inputs=["wrench", "joint_position"],
        parameters={"speed": speed, "force_threshold": force_threshold, "max_travel": max_travel},
        constraints=[{"name": "approach", "kind": "velocity_equality", "target": [0.0, 0.0, "$speed", 0.0, 0.0, 0.0],
                      "output": {"type": "task_twist", "frame": frame}},
                     # a zero-gain admittance row binds the F/T input to this frame; its target is the motion
                     ],
        monitors=[
            {"event": "contact", "outcome": "success", "type": "force_above", "frame": frame,
             "threshold": "$force_threshold"},
            {"event": "too_far", "outcome": "failure", "type": "travel_above", "frame": frame, "threshold": "$max_travel"},
        ],
        outputs=["t", "q", "wrench"], max_duration=max_travel / speed * 2 + 1.0,
    )


def cylinder_insert(frame: str, insertion_force: float, dither_amplitude: float, depth: float,
                    dither_frequency: float = 2.0, gains: list[float] | None = None, depth_tolerance: float = 0.002,
                    stall_time: float = 1.5, stall_progress: float = 5e-4, safety_force: float = 150.0,
                    safety_torque: float = 15.0, timeout: float = 20.0, name: str | None = None) -> AtomicSkillSpec:
    """Force setpoint `insertion_force` along the task frame's z (paper sign: negative = pushing in),
    zero force and torque on the other axes, dither about x and y; success at `depth`."""
    return AtomicSkillSpec(
        name=name or "cylinder_insert", skill="cylinder_insert", inputs=["wrench", "time", "joint_position"],
        parameters={"insertion_force": insertion_force, "dither_amplitude": dither_amplitude,
                    "dither_frequency": dither_frequency, "gains": list(gains or FORCE_GAINS),
                    "success_depth": depth - depth_tolerance, "stall_time": stall_time,
                    "stall_progress": stall_progress, "safety_force": safety_force, "safety_torque": safety_torque,
                    "timeout": timeout},
        constraints=[{"name": "admittance", "kind": "velocity_equality", "output": {"type": "task_twist", "frame": frame},
                      "admittance": {"gains": "$gains", "setpoint": [0.0, 0.0, "$insertion_force", 0.0, 0.0, 0.0],
                                     "dither": {"amplitude": "$dither_amplitude", "frequency": "$dither_frequency"}}}],
        monitors=[
            {"event": "inserted", "outcome": "success", "type": "depth_reached", "frame": frame, "threshold": "$success_depth"},
            {"event": "safety_wrench", "outcome": "failure", "type": "wrench_above", "frame": frame,
             "threshold": "$safety_force", "torque_threshold": "$safety_torque"},
            {"event": "stalled", "outcome": "failure", "type": "stalled", "frame": frame, "threshold": "$stall_progress",
             "duration": "$stall_time", "depth": "$success_depth"},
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
