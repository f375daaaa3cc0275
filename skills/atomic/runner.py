"""Run one atomic skill in the simulator: compile its spec against the world, then loop at the control rate.

Per step: kinematics → inputs (F/T into the task frame) → constraints → QP → monitors → simulator.
The hot loop touches only preallocated arrays; the spec is validated and resolved once, at compile.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Callable, Literal

import numpy as np
import pinocchio as pin

from skills.atomic.belief import Belief
from skills.atomic.exceptions import SkillError
from skills.atomic.gain_bound import gain_bound
from skills.atomic.spec import AtomicSkillSpec, ConstraintSpec, FrameRef, MonitorSpec
from skills.control import (Clik, Constraint, FrameAxis, FrameOrientation, FramePosition, FrameTwist, Kind,
                            MovedFrame, Task, WorldTwist)
from skills.robot import urdf as U
from skills.robot.model import RobotModel
from skills.sim.grasp import GraspModel
from skills.sim.simulator import Simulator
from skills.world import WorldModel

GAIN_BOUND_TARGET = 0.5  # K·k·dt after a rescale, as a share of the bound (without delay: 0.5, well damped)
ROBOT_FRAMES = {U.TCP_FRAME: "tcp", U.FLANGE_FRAME: "flange", U.FT_SENSOR_FRAME: "ft_sensor"}
LOG_COLUMNS = (["t"] + [f"q{i}" for i in range(1, 8)] + ["fx", "fy", "fz", "tx", "ty", "tz"]
               + ["vx", "vy", "vz", "wx", "wy", "wz"] + ["fx_des", "fy_des", "fz_des", "tx_des", "ty_des", "tz_des"]
               + ["depth"])


@dataclass
class SkillResult:
    skill: str
    event: str
    outcome: Literal["success", "failure"]
    t: float
    steps: int
    log: np.ndarray = field(repr=False)   # rows of LOG_COLUMNS (time relative to the skill start)
    fell_back: int = 0                    # steps where hard constraints had to be softened
    adjustments: list[dict] = field(default_factory=list)  # changes made at start (gains rescaled), for the trace

    @property
    def ok(self) -> bool:
        return self.outcome == "success"

    def column(self, name: str) -> np.ndarray:
        return self.log[:, LOG_COLUMNS.index(name)]


def _pose(ref_pose) -> np.ndarray:
    return np.eye(4) if ref_pose is None else ref_pose.matrix()


def _vec(v, dim: int, what: str) -> np.ndarray:
    a = np.asarray(v, dtype=float).reshape(-1)
    if a.size == 1:
        return np.full(dim, float(a[0]))
    if a.size != dim:
        raise SkillError(f"{what}: expected {dim} values, got {a.size}")
    return a


def _progress(advance: Callable[[], float], window: int) -> Callable[[], tuple[float, float | None]]:
    """Per call (one a step): the advance now and `window` calls ago (None until that many were made),
    from a ring of the last `window` advances."""
    hist = [0.0] * window
    count = [0]

    def step() -> tuple[float, float | None]:
        a = advance()
        i = count[0]
        count[0] = i + 1
        j = i % window
        old = hist[j]
        hist[j] = a
        return a, (old if i >= window else None)
    return step


class _Ctx:
    """What monitors and inputs read each step (all base-frame, controller's belief)."""

    def __init__(self) -> None:
        self.t = 0.0
        self.w_task = np.zeros(6)
        self.v_task = np.zeros(6)
        self.f2 = self.t2 = self.tz = 0.0  # |f|², |τ|², τ_z of w_task
        self.fz = self.fxy2 = self.txy2 = 0.0  # f_z, f_x² + f_y², τ_x² + τ_y² of w_task


class SkillRunner:
    """Compiles and runs atomic skills on one simulator.

    The controller shares the simulator's RobotModel (FACTS: one model for both, as clearances are
    0.1 mm); the kinematics the simulator computed at the new q are reused, not recomputed."""

    def __init__(self, sim: Simulator, robot: RobotModel, solver: Literal["qp", "nullspace"] = "qp",
                 qp_backend: str = "daqp", *, world: WorldModel, contact_stiffness: float | None = None,
                 grasp: GraspModel | None = None, gain_policy: Literal["rescale", "refuse"] = "rescale") -> None:
        """`world` is the robot's belief (CAD poses, the cell); the simulator holds the truth, and the runner
        reads it only through sensors: encoders (`sim.q`), the F/T sensor (`sim.ft`), the gripper and the camera.
        `contact_stiffness` (N/m, the configured one) and the step bound the admittance gains at skill start
        (K·k·dt < 1): `gain_policy` rescales them (recorded in `SkillResult.adjustments`) or refuses the skill.
        `grasp` is the gripper's model: its rotational stiffness is the default insertion compliance."""
        self.sim = sim
        if robot.model != sim.robot.model:
            raise SkillError("the controller and the simulator must use the same robot model")
        self.robot = sim.robot
        self.solver = solver
        self.qp_backend = qp_backend
        self.belief = Belief(world)
        self.T_bw = np.linalg.inv(world.robot_base.matrix())
        self.contact_stiffness = contact_stiffness
        self.grasp = grasp or GraspModel()
        self.gain_policy = gain_policy

    @property
    def world(self) -> WorldModel:
        return self.belief.world

    @property
    def grasp_frame(self) -> str | None:
        """The grasp the robot believes it executed (set before closing to name the intended one)."""
        return self.belief.grasp_frame

    @grasp_frame.setter
    def grasp_frame(self, name: str | None) -> None:
        self.belief.grasp_frame = name

    # -- belief from sensors ---------------------------------------------------------------------
    def T_world_tcp(self) -> np.ndarray:
        """The TCP's world pose from the joint encoders and the believed robot base."""
        self.robot.update(self.sim.q)
        return np.linalg.inv(self.T_bw) @ self.robot.pose(self.robot.tcp)

    def locate(self, part: str) -> np.ndarray:
        """Localise `part` with the cell's modelled camera (its own noise): the estimate becomes the belief
        that goals on the part's frames resolve against (of a part on its support only its in-plane pose, see
        `Belief.locate`). Returns the believed world pose after the estimate."""
        self.belief.locate(part, self.sim.camera.observe(part))
        return self.belief.part_pose[part].copy()

    def _gripper_finished(self, spec: AtomicSkillSpec, result: "SkillResult") -> None:
        """Update the belief after a gripper skill, from what the gripper reported."""
        if not result.ok or spec.gripper is None:
            return
        T = self.T_world_tcp()
        if spec.gripper == "open":
            self.belief.released(T)
            return
        found = self.belief.nearest_grasp(T, self.sim.cfg.grasp_position_tolerance)
        if found is None:
            raise SkillError("the gripper closed on a part, but no believed grasp frame is near the TCP")
        intended = self.belief.grasp_frame
        part, frame = found
        if intended is not None and intended in {f.name for f in self.world.part(part).frames}:
            frame = intended
        self.belief.grasped(part, frame, T)

    # -- frame resolution ------------------------------------------------------------------------
    def _held_offset(self, name: str) -> np.ndarray | None:
        """TCP → frame of the held part, as the robot believes it grasped (where it believed the part was,
        relative to where its encoders put the TCP when the gripper closed)."""
        held = self.belief.held
        if held is None:
            return None
        part = self.world.part(held)
        frames = {f.name: f for f in part.frames}
        if name != held and name not in frames:
            return None
        T_part_frame = np.eye(4) if name == held else frames[name].pose.matrix()
        return self.belief.held_offset() @ T_part_frame

    def moved_frame(self, name: str) -> MovedFrame:
        if name in ROBOT_FRAMES:
            return MovedFrame(self.robot, self.robot.frame_id(name))
        off = self._held_offset(name)
        if off is None:
            raise SkillError(f"moved frame '{name}' is neither a robot frame ({', '.join(ROBOT_FRAMES)}) "
                             f"nor a frame of the held part ({self.belief.held or 'nothing held'})")
        return MovedFrame(self.robot, self.robot.tcp, off)

    def goal_matrix(self, ref: FrameRef, moved: MovedFrame) -> np.ndarray:
        """A goal frame in the robot base frame, from the believed part poses (never the simulator's)."""
        if ref.frame == "@start":
            return moved.T @ _pose(ref.offset)
        try:
            part, local = self.world.frame_owner(ref.frame)
        except KeyError as exc:
            raise SkillError(f"goal frame '{ref.frame}' is not in the world") from exc
        return self.T_bw @ self.belief.part_pose[part.name] @ local.matrix() @ _pose(ref.offset)

    # -- compile ---------------------------------------------------------------------------------
    def compile(self, spec: AtomicSkillSpec) -> "CompiledSkill":
        return CompiledSkill(self, spec.resolved())

    def run(self, spec: AtomicSkillSpec, stop_on_event: bool = True, duration: float | None = None) -> SkillResult:
        return self.compile(spec).run(stop_on_event=stop_on_event, duration=duration)



class CompiledSkill:
    def __init__(self, runner: SkillRunner, spec: AtomicSkillSpec) -> None:
        self.runner, self.spec = runner, spec
        self.sim, self.robot = runner.sim, runner.robot
        self.ctx = _Ctx()
        self.robot.update(self.sim.q)
        self.frames: dict[str, MovedFrame] = {}
        self.start_poses: dict[str, np.ndarray] = {}
        # (constraint, gains, w_des, its dither's setpoints about x and y, amplitude, ω, feedforward,
        #  rotational pull-back or None)
        self.admittance: list[tuple] = []
        self.adjustments: list[dict] = []  # what the runner changed at start (e.g. gains rescaled), for the trace
        self.w_des = np.zeros(6)
        self.task_frame: MovedFrame | None = None
        phases = spec.phases or []
        # phases run in order ("next" events advance); the skill's own monitors watch every phase,
        # built once so that their clocks and histories run from the skill's start
        self.phase_defs = ([(p.name, p.constraints, p.monitors) for p in phases]
                           or [(spec.name, spec.constraints, spec.monitors)])
        self.phase = 0
        self._skill_monitors: list = []
        self._build_phase()
        if phases:
            self._skill_monitors = [(m, self._monitor(m)) for m in spec.monitors]
            self.monitors += self._skill_monitors
        if self.task_frame is None and "wrench" in spec.inputs:
            first = (spec.phases[0].constraints if spec.phases else spec.constraints)[0]
            self._bind_wrench(self._frame(first.output.frame))
        self.clik.set_frames(list(self.frames.values()))

    def _frame(self, name: str) -> MovedFrame:
        if name not in self.frames:
            f = self.runner.moved_frame(name)
            self.robot.update(self.sim.q)  # attaching a new frame rebuilds the Pinocchio data
            f.update()
            self.frames[name] = f
            self.start_poses[name] = f.T.copy()  # depth and travel count from the skill's start
        return self.frames[name]

    def _build_phase(self) -> None:
        _, cspecs, mspecs = self.phase_defs[self.phase]
        self.admittance = []
        tasks = [self._constraint(c) for c in cspecs]
        self.clik = Clik(self.robot, tasks, list(self.frames.values()), solver=self.runner.solver,
                         qp_backend=self.runner.qp_backend)
        self.monitors = [(m, self._monitor(m)) for m in mspecs] + self._skill_monitors
        self.clik.set_frames(list(self.frames.values()))  # monitors may read frames no constraint has
        self.phase_start = self.ctx.t

    def _constraint(self, c: ConstraintSpec) -> Task:
        o = c.output
        frame = self._frame(o.frame)
        axes = list(range(6)) if o.axes is None else o.axes
        if o.type in ("frame_position", "frame_orientation", "frame_axis"):
            dim = 3
            goal = self.runner.goal_matrix(o.goal, frame)
            out = {"frame_position": FramePosition, "frame_orientation": FrameOrientation,
                   "frame_axis": FrameAxis}[o.type](frame, goal)
        elif o.type == "task_twist":
            dim = len(axes)
            out = FrameTwist(frame, axes)
        else:
            axes = list(range(3)) if o.axes is None else o.axes
            dim = len(axes)
            out = WorldTwist(frame, axes)
        k = Constraint(c.name, Kind(c.kind), dim, self.robot.nq, gain=float(c.gain), hard=c.hard, weight=float(c.weight))
        if c.lower is not None:
            k.lower[:] = _vec(c.lower, dim, f"constraint '{c.name}'.lower")
        if c.upper is not None:
            k.upper[:] = _vec(c.upper, dim, f"constraint '{c.name}'.upper")
        if c.target is not None:
            k.target[:] = _vec(c.target, dim, f"constraint '{c.name}'.target")
        if c.admittance is not None:
            if o.type != "task_twist" or dim != 6:
                raise SkillError(f"constraint '{c.name}': admittance needs a full task_twist output")
            a = c.admittance
            gains = self._bounded_gains(_vec(a.gains, 6, f"constraint '{c.name}'.admittance.gains"), c.name)
            setpoint = _vec(a.setpoint, 6, f"constraint '{c.name}'.admittance.setpoint")
            amp = float(a.dither.amplitude) if a.dither else 0.0
            freq = float(a.dither.frequency) if a.dither else 0.0
            ff = None if a.feedforward is None else _vec(a.feedforward, 6, f"constraint '{c.name}'.feedforward")
            ff = None if ff is not None and not ff.any() else ff
            # its own w_des: the constant setpoint written once, the dither entries per step
            k_rot = (self.runner.grasp.rotational_stiffness if a.rotational_stiffness == "grasp"
                     else float(a.rotational_stiffness))
            # the rotational pull-back: (frame, R_startᵀ, K_τ·K_θ per axis), or None (the default)
            rot = (frame, self.start_poses[o.frame][:3, :3].T.copy(), gains[3:] * k_rot) if k_rot else None
            self.admittance.append((k, gains, setpoint.copy(), float(setpoint[3]), float(setpoint[4]), amp,
                                    2 * math.pi * freq, ff, rot))
            if len(self.admittance) == 1:
                self.twist_output = out  # its Jacobian gives the logged task-frame twist
            self._bind_wrench(frame)
        return Task(k, out)

    def _bounded_gains(self, gains: np.ndarray, name: str) -> np.ndarray:
        """Check the damping loop's bound on the force axes, K_f·k·dt below `gain_bound` (1 without the
        controller's transport delay and lag, less with them; the configured contact stiffness and step);
        rescale the force gains to GAIN_BOUND_TARGET of it, or refuse, naming the three values."""
        k, cfg = self.runner.contact_stiffness, self.sim.cfg
        if k is None:
            return gains
        dt, delay, tau = float(cfg.dt), int(cfg.delay_cycles), float(cfg.lag_time_constant)
        limit = gain_bound(delay, dt / (tau + dt) if tau > 0 else 1.0)
        K = float(np.max(np.abs(gains[:3])))
        bound = K * k * dt
        if bound < limit:
            return gains
        late = f" (the bound with a {delay}-cycle delay and a {tau:.3g} s lag)" if delay or tau > 0 else ""
        if self.runner.gain_policy == "refuse":
            raise SkillError(f"constraint '{name}': the admittance loop is unstable, K·k·dt = {bound:.3g} >= "
                             f"{limit:.3g}{late} with force gain K = {K:.3g} m/(N s), contact stiffness "
                             f"k = {k:.3g} N/m, step dt = {dt:.3g} s")
        scale = GAIN_BOUND_TARGET * limit / bound
        scaled = gains.copy()
        scaled[:3] *= scale
        self.adjustments.append({"kind": "gains_rescaled", "constraint": name, "bound": bound, "limit": limit,
                                 "scale": scale, "force_gain": K, "contact_stiffness": k, "dt": dt,
                                 "delay_cycles": delay, "lag_time_constant": tau,
                                 "gains_before": gains.tolist(), "gains_after": scaled.tolist()})
        return scaled

    def _bind_wrench(self, frame: MovedFrame) -> None:
        """The constant map from the sensor reading (sensor axes/origin) to the task frame wrench."""
        r = self.robot
        T_st = np.linalg.inv(r.pose(r.ft_sensor)) @ frame.T
        R, p = T_st[:3, :3], T_st[:3, 3]
        S = np.array([[0, -p[2], p[1]], [p[2], 0, -p[0]], [-p[1], p[0], 0]])
        M = np.zeros((6, 6))
        M[:3, :3] = R.T
        M[3:, 3:] = R.T
        M[3:, :3] = -R.T @ S
        self.M_wrench = M
        self.task_frame = frame

    # -- monitors --------------------------------------------------------------------------------
    def _monitor(self, m: MonitorSpec) -> Callable[[], bool]:
        ctx, sim = self.ctx, self.sim
        after = float(m.after)
        thr = None if m.threshold is None else float(m.threshold)
        t0 = ctx.t

        def armed() -> bool:
            return ctx.t - t0 >= after

        # monitors of the wrench, the gripper and the clock read no frame (none is created for them)
        if m.type == "force_above":
            thr2 = thr * thr
            return lambda: ctx.f2 > thr2 and armed()
        if m.type == "wrench_above":
            thr2, tt = thr * thr, float(m.torque_threshold or math.inf)
            tt2 = tt * tt
            return lambda: (ctx.f2 > thr2 or ctx.t2 > tt2) and armed()
        if m.type == "torque_above":
            return lambda: abs(ctx.tz) > thr and armed()
        if m.type == "gripper_done":
            n0 = len(sim.gripper_signals)
            want = "gripper_closed" if self.spec.gripper == "close" else "gripper_opened"
            return lambda: want in sim.gripper_signals[n0:] and sim.gripper.state in ("open", "closed")
        if m.type == "grasp_missed":
            n0 = len(sim.gripper_signals)
            return lambda: "grasp_missed" in sim.gripper_signals[n0:]
        if m.type == "timeout":
            dur = float(m.duration)
            return lambda: ctx.t - t0 >= dur
        frame = self._frame(m.frame)
        start = self.start_poses[m.frame]

        zx, zy, zz = start[:3, 2].tolist()
        s0 = float(start[:3, 3] @ start[:3, 2])

        def advance() -> float:  # along the start z, from the start (plain floats: run every step)
            px, py, pz = frame.p
            return px * zx + py * zy + pz * zz - s0

        if m.goal is not None and m.type in ("depth_reached", "torque_above_before_depth", "torque_above_at_depth",
                                             "stalled", "seated", "tipped", "jammed", "off_axis"):
            G = self.runner.goal_matrix(m.goal, frame)  # a hole frame, z out of the hole
            gx, gy, gz = G[:3, 2].tolist()
            g0 = float(G[:3, 3] @ G[:3, 2])

            def depth() -> float:  # below the goal's origin, along −z_goal
                px, py, pz = frame.p
                return g0 - (px * gx + py * gy + pz * gz)
        else:
            depth = advance

        if m.type == "pose_reached":
            goal = self.runner.goal_matrix(m.goal, frame)
            ang_tol = float(m.angle_tolerance or 0.01)

            def check() -> bool:
                d = frame.T[:3, 3] - goal[:3, 3]
                if d @ d > thr * thr:
                    return False
                if m.symmetric:
                    c = frame.T[:3, 2] @ goal[:3, 2]
                else:
                    R = frame.T[:3, :3] @ goal[:3, :3].T
                    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
                return c >= math.cos(ang_tol)
            return check
        if m.type == "travel_above":
            p0 = start[:3, 3].tolist()
            return lambda: math.dist(frame.p, p0) > thr
        if m.type == "depth_reached":
            return lambda: depth() >= thr
        if m.type == "stalled":
            progress = _progress(advance, max(1, int(round(float(m.duration) / sim.cfg.dt))))
            depth = math.inf if m.depth is None else float(m.depth)

            def check() -> bool:
                a, old = progress()
                return old is not None and ctx.t - t0 >= after and a < depth and a - old < thr
            return check
        if m.type == "seated":
            return self._seated(m, depth)
        if m.type == "tipped":
            return self._tipped(m, frame, G)
        if m.type == "jammed":
            return self._jammed(m, depth)
        if m.type == "torque_above_before_depth":
            expected = float(m.depth)
            return lambda: abs(ctx.tz) > thr and armed() and depth() < expected
        if m.type == "torque_above_at_depth":
            home = float(m.depth)
            return lambda: abs(ctx.tz) > thr and armed() and depth() >= home
        if m.type == "off_axis":
            if m.goal is None:
                raise SkillError(f"monitor '{m.event}': off_axis needs a goal (the hole frame)")
            return self._off_axis(frame, G, thr)
        if m.type == "drop_detected":
            progress = _progress(advance, max(1, int(round(float(m.duration) / sim.cfg.dt))))

            def check() -> bool:
                a, old = progress()
                return old is not None and ctx.t - t0 >= after and a - old >= thr
            return check
        raise SkillError(f"monitor '{m.event}': unknown type {m.type}")  # pragma: no cover - Literal-checked

    def _seated(self, m: MonitorSpec, depth: Callable[[], float]) -> Callable[[], bool]:
        """At the seat depth (no more than `tolerance` short of it; deeper is the contact's and the arm's
        compliance, the part cannot pass its seat), the axial force in its band around the set-point, for `hold` s."""
        ctx = self.ctx
        seat, tol, hold = float(m.depth), float(m.tolerance), float(m.hold)
        f_des = float(m.setpoint)
        band = float(m.threshold) * abs(f_des)
        since: list[float | None] = [None]

        def check() -> bool:
            if depth() >= seat - tol and abs(ctx.fz - f_des) <= band:
                if since[0] is None:
                    since[0] = ctx.t
                return ctx.t - since[0] >= hold
            since[0] = None
            return False
        return check

    def _off_axis(self, frame: MovedFrame, G: np.ndarray, limit: float) -> Callable[[], bool]:
        """The moved frame's origin (believed, from the encoders) radially further than `limit` from the goal's axis."""
        ox, oy, oz = G[:3, 3].tolist()
        ax, ay, az = G[:3, 2].tolist()
        limit2 = limit * limit

        def check() -> bool:
            px, py, pz = frame.p
            dx, dy, dz = px - ox, py - oy, pz - oz
            along = dx * ax + dy * ay + dz * az
            return dx * dx + dy * dy + dz * dz - along * along > limit2
        return check

    def _tipped(self, m: MonitorSpec, frame: MovedFrame, G: np.ndarray) -> Callable[[], bool]:
        """The moved frame's z (the part's axis, pointing in) more than the tolerance from the hole's axis (−z_goal)."""
        gx, gy, gz = (-G[:3, 2]).tolist()
        cos_tip = math.cos(float(m.angle_tolerance))

        def check() -> bool:
            zx, zy, zz = frame.T[:3, 2].tolist()  # frame.T is rebound at every update
            return zx * gx + zy * gy + zz * gz < cos_tip
        return check

    def _jammed(self, m: MonitorSpec, depth: Callable[[], float]) -> Callable[[], bool]:
        """No progress along the hole's axis over `duration` s, short of the seat, under a lateral force or torque."""
        ctx, t0, after = self.ctx, self.ctx.t, float(m.after)
        progress = _progress(depth, max(1, int(round(float(m.duration) / self.sim.cfg.dt))))
        short_of = float(m.depth) - float(m.tolerance or 0.0)
        thr = float(m.threshold)
        f2, t2 = float(m.force_threshold) ** 2, float(m.torque_threshold) ** 2

        def check() -> bool:
            a, old = progress()
            return (old is not None and a < short_of and a - old < thr and (ctx.fxy2 > f2 or ctx.txy2 > t2)
                    and ctx.t - t0 >= after)
        return check

    # -- loop ------------------------------------------------------------------------------------
    def run(self, stop_on_event: bool = True, duration: float | None = None,
            step_ns: np.ndarray | None = None, clock=time.perf_counter_ns,
            on_step: Callable[["CompiledSkill"], bool] | None = None) -> SkillResult:
        """Loop until an event (or `duration`); `step_ns`, if given, receives each step's time in ns
        by `clock` (wall time by default; time.thread_time_ns gives CPU time). `on_step(self)` runs after
        each simulator step (an executor's records, pause and pace); True from it stops the skill: `aborted`."""
        sim, robot, ctx, spec = self.sim, self.robot, self.ctx, self.spec
        dt = sim.cfg.dt
        T_max = float(spec.max_duration) if duration is None else duration
        n_max = int(math.ceil(T_max / dt))
        log = np.zeros((n_max + 1, len(LOG_COLUMNS)))
        if spec.gripper == "close":
            sim.close_gripper()
        elif spec.gripper == "open":
            sim.open_gripper()
        event, outcome, fell_back = "max_duration", "failure", 0
        first: tuple[str, str, float] | None = None
        tf = self.task_frame
        if tf is not None:
            p0x, p0y, p0z = tf.T[:3, 3].tolist()
            ax, ay, az = tf.T[:3, 2].tolist()
        w_task, M_wrench = ctx.w_task, getattr(self, "M_wrench", None)
        clik, admittance, monitors = self.clik, self.admittance, self.monitors
        n = 0
        for n in range(n_max + 1):
            t_start = clock()
            t = ctx.t = n * dt
            clik.update_kinematics(sim.q)
            row = log[n]
            if tf is not None:  # the task-frame wrench is written straight into the log row
                w_task = ctx.w_task = row[8:14]
                np.dot(M_wrench, sim.ft, out=w_task)
                fx, fy, fz, tx, ty, tz = w_task.tolist()  # monitors read these floats
                fxy2, txy2 = fx * fx + fy * fy, tx * tx + ty * ty
                ctx.f2, ctx.t2, ctx.tz, ctx.fz, ctx.fxy2, ctx.txy2 = fxy2 + fz * fz, txy2 + tz * tz, tz, fz, fxy2, txy2
            for k, gains, w_des, s3, s4, amp, omega, ff, rot in admittance:
                if amp:  # dither: torque setpoints about task x and y, in quadrature (the rest is constant)
                    w_des[3] = s3 + amp * math.sin(omega * t)
                    w_des[4] = s4 + amp * math.cos(omega * t)
                np.subtract(w_task, w_des, out=k.target)
                np.multiply(k.target, gains, out=k.target)
                if ff is not None:
                    k.target += ff
                if rot is not None:  # ω_d −= K_τ K_θ log(R_startᵀ R) (the same vector in both frames' axes)
                    f_rot, R0t, kk = rot
                    k.target[3:] -= kk * pin.log3(R0t @ f_rot.T[:3, :3])
                self.w_des = w_des
            hit = None
            for m, check in monitors:
                if check():
                    hit = m
                    break
            if hit is not None and first is None:
                if self.phase < len(self.phase_defs) - 1 and hit.event == "next":
                    self.phase += 1
                    self._build_phase()
                    clik, admittance, monitors = self.clik, self.admittance, self.monitors
                else:
                    first = (hit.event, hit.outcome, t)
                    if stop_on_event:
                        break
            qd = clik.step(sim.q)
            if clik.qp is not None and clik.qp.fell_back:
                fell_back += 1
            row[0] = t
            row[1:8] = sim.q
            if tf is not None:
                if admittance:  # its Jacobian is the task-frame twist Jacobian already
                    np.dot(self.twist_output.J, qd, out=row[14:20])
                else:
                    np.dot(tf.J, qd, out=ctx.v_task)
                    R = tf.T[:3, :3]
                    row[14:17] = ctx.v_task[:3] @ R
                    row[17:20] = ctx.v_task[3:] @ R
                row[20:26] = self.w_des
                px, py, pz = tf.p
                row[26] = (px - p0x) * ax + (py - p0y) * ay + (pz - p0z) * az
            sim.step(qd)
            if on_step is not None and on_step(self):
                first = ("aborted", "failure", ctx.t)
                break
            if step_ns is not None and n < len(step_ns):
                step_ns[n] = clock() - t_start
        if first is not None:
            event, outcome, t_ev = first
        else:
            t_ev = ctx.t
        rows = n if (first is not None and stop_on_event) else n + 1  # a stopping step logs no command
        result = SkillResult(spec.name, event, outcome, t_ev, n, log[:rows], fell_back, list(self.adjustments))
        self.runner._gripper_finished(spec, result)
        return result
