"""The simulated cell: the iiwa at the joint-velocity level, the gripper, held parts, contact and F/T.

q̇ = q̇_des, integrated at the control period (CASCLIK's experiments), optionally through a transport
delay of N cycles and a first-order lag. Position and velocity limits are never exceeded: a command
that would is clipped and the violation recorded as an event. Deterministic for a seed.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Literal, Protocol

import numpy as np
import pinocchio as pin
from pydantic import BaseModel, ConfigDict, Field

from skills.robot.model import LWA, RobotModel
from skills.sim.camera import Camera, CameraConfig
from skills.sim.grasp import DEFAULT_GRASP, GraspModel
from skills.world import WorldModel


class SimConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    dt: float = Field(0.001, gt=0, description="control period, s")
    lag_time_constant: float = Field(0.0, ge=0, description="first-order lag of the joint velocity, s (0: none)")
    delay_cycles: int = Field(0, ge=0, description="transport delay of the velocity command, in cycles")
    gripper_time: float = Field(0.3, ge=0, description="time to open or close the gripper, s")
    grasp_position_tolerance: float = Field(0.01, gt=0, description="TCP to grasp-frame distance that still grasps, m")
    grasp_angle_tolerance: float = Field(0.2, gt=0, description="TCP z to grasp-frame z angle that still grasps, rad")
    seed: int = 0
    camera: CameraConfig = CameraConfig()


GRIPPER_SIGNALS = ("gripper_opened", "gripper_closed", "grasp_missed")  # what the gripper itself reports
# The grip's deflection follows the torque by this fraction a step (a grip damping, time constant dt/0.02 =
# 50 ms at 1 kHz): the contact in series with the grip is iterated explicitly, and a full step oscillates once
# the contact is stiffer than the grip; this is stable up to a contact 99x stiffer (a seated rotor is ~20x).
GRIP_RELAXATION = 0.02
GRIP_REARM = 0.8  # a slip has ended once the load falls below this share of τ_slip (no event chatter at the edge)
# A released part settles out of its penalty penetration: Newton steps on the contact stiffness until the contact
# wrench balances the load to within these (N, N m), at most SETTLE_ITERATIONS steps.
SETTLE_FORCE_TOLERANCE = 1e-3
SETTLE_TORQUE_TOLERANCE = 1e-5
SETTLE_ITERATIONS = 20
SETTLE_SPRING_BACK = 1.5  # a released part moves at most this times its deepest penetration at release
SETTLE_STICK = 0.25  # a contact's stick spring against its normal stiffness (the contact model's default, ContactParams)


@dataclass
class SimEvent:
    t: float
    kind: str   # position_limit | velocity_limit | grasped | grasp_missed | released | settled | gripper_opened
    #             | gripper_closed
    #             | grasp_slipped (the part began to turn in the fingers)
    detail: dict[str, Any] = field(default_factory=dict)


class ContactLike(Protocol):
    def set_held(self, part: str | None) -> None: ...
    def step(self, T_world_held: np.ndarray, twist_world: np.ndarray, dt: float) -> Any: ...


class SensorLike(Protocol):
    def measure(self, wrench: np.ndarray) -> np.ndarray: ...


class Gripper:
    """Open/close in a configurable time; the finger opening ramps linearly."""

    def __init__(self, stroke: float, duration: float) -> None:
        self.stroke, self.duration = stroke, duration
        self.state: Literal["open", "closed", "opening", "closing"] = "open"
        self.opening = 2 * stroke
        self.remaining = 0.0

    def command(self, close: bool) -> None:
        target = "closed" if close else "open"
        if self.state in (target, "closing" if close else "opening"):
            return
        self.state = "closing" if close else "opening"
        self.remaining = self.duration

    def step(self, dt: float) -> str | None:
        """Advance; returns 'closed' or 'opened' on the step the motion completes."""
        if self.state not in ("opening", "closing"):
            return None
        self.remaining -= dt
        frac = max(self.remaining, 0.0) / self.duration if self.duration > 0 else 0.0
        closing = self.state == "closing"
        self.opening = 2 * self.stroke * (frac if closing else 1.0 - frac)
        if self.remaining <= 1e-12:
            self.state = "closed" if closing else "open"
            return "closed" if closing else "opened"
        return None


_MOVING = ("opening", "closing")


def _outside_speed(v: list[float], v_max: list[float]) -> bool:
    """Any |v_i| > v_max_i (a plain loop: cheaper than numpy's reductions for 7 values)."""
    for x, m in zip(v, v_max):
        if x > m or -x > m:
            return True
    return False


def _settle_step(contacts, origin: np.ndarray, residual: np.ndarray) -> np.ndarray | None:
    """The twist displacement δ = [dp; dθ] (world axes, about `origin`) with K δ = residual, least squares; None
    without a contact that pushes. K has each pressed contact's normal stiffness k_i = F_n,i/δ_i along its normal
    and its stick spring (SETTLE_STICK k_i) across it: the contacts stick while the penetration springs back, so
    the part rises out of them rather than sliding or turning where nothing pushes it."""
    rows, ks = [], []
    for c in contacts:
        if c.normal_force <= 0.0 or c.depth <= 0.0:
            continue
        n = np.asarray(c.normal, dtype=float)
        r = np.asarray(c.point, dtype=float) - origin
        k = c.normal_force / c.depth
        t1 = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        t1 /= np.linalg.norm(t1)
        for d, kd in ((n, k), (t1, SETTLE_STICK * k), (np.cross(n, t1), SETTLE_STICK * k)):
            rows.append(np.concatenate([d, np.cross(r, d)]))
            ks.append(kd)
    if not rows:
        return None
    A = np.asarray(rows)
    K = A.T @ (np.asarray(ks)[:, None] * A)
    return np.linalg.lstsq(K, residual, rcond=1e-9)[0]


def _penetration_and_motion(contacts, origin: np.ndarray, delta: np.ndarray) -> tuple[float, float]:
    """(the deepest penetration, the largest motion of a contact point or the origin under the step δ). A step is
    cut to the penetration, and the whole settle to SETTLE_SPRING_BACK times the one it started with: a single
    off-centre mesh contact once made the least-squares steps turn the lid 14° and carry it 44 mm."""
    pressed = [c for c in contacts if c.normal_force > 0.0 and c.depth > 0.0]
    if not pressed:
        return 0.0, 0.0
    moves = [np.linalg.norm(delta[:3] + np.cross(delta[3:], np.asarray(c.point, dtype=float) - origin)) for c in pressed]
    return max(c.depth for c in pressed), max(max(moves), float(np.linalg.norm(delta[:3])))


def _displaced(T: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """T moved by the small twist displacement δ = [dp; dθ] about its origin, world axes."""
    out = T.copy()
    out[:3, :3] = pin.exp3(delta[3:]) @ T[:3, :3]
    out[:3, 3] = T[:3, 3] + delta[:3]
    return out


def _outside_range(q: list[float], limits: list[tuple[float, float]]) -> bool:
    for x, (lo, hi) in zip(q, limits):
        if x < lo or x > hi:
            return True
    return False


def _sensor_map(T_sh: np.ndarray) -> np.ndarray:
    """A wrench about a frame's origin in its axes -> about the sensor's origin in its axes, for the frame's pose
    T_sh in the sensor frame: [f; τ] -> [R f; R τ + r × R f] (constant while held: both ride on the TCP)."""
    rs, R_sh = T_sh[:3, 3], T_sh[:3, :3]
    shift = np.eye(6)
    shift[3:, :3] = [[0.0, -rs[2], rs[1]], [rs[2], 0.0, -rs[0]], [-rs[1], rs[0], 0.0]]
    rot = np.zeros((6, 6))
    rot[:3, :3] = rot[3:, 3:] = R_sh
    return shift @ rot


class Simulator:
    def __init__(self, robot: RobotModel, world: WorldModel, q0: np.ndarray, config: SimConfig | None = None,
                 contact: ContactLike | None = None, sensor: SensorLike | None = None,
                 finger_stroke: float = 0.045, grasp_slip: dict[str, list[float]] | None = None,
                 grasp: GraspModel | None = DEFAULT_GRASP, grip_elastic: bool = False) -> None:
        """`grasp`: the fingers' hold about their axis, slip past friction (None: a rigid hand, an explicit
        opt-out for tests); `grip_elastic`: the part also turns τ/K_θ below the slip torque (off by default: the
        runner's admittance is that compliance, with the same K_θ)."""
        self.cfg = config or SimConfig()
        self.grasp, self.grip_elastic = grasp, grip_elastic
        self.grasp_slip = {k: np.asarray(v, dtype=float) for k, v in (grasp_slip or {}).items()}  # TCP axes, m
        # The controller's RobotModel itself: its kinematics are a pure function of q, and `update` is a no-op
        # at the q it last saw, so the controller's update at sim.q reuses the sim's (one computation a step).
        # Every read here follows an update at self.q in the same call.
        self.robot = robot
        self.world = world
        self.T_wb = world.robot_base.matrix()
        self.R_wb = self.T_wb[:3, :3].copy()
        self.part_pose: dict[str, np.ndarray] = {p.name: p.pose.matrix() for p in world.parts}
        self.contact, self.sensor = contact, sensor
        self.gripper = Gripper(finger_stroke, self.cfg.gripper_time)
        self.held: str | None = None
        self.T_tcp_held = np.eye(4)
        self.q = np.array(q0, dtype=float)
        if np.any(self.q < self.robot.q_min) or np.any(self.q > self.robot.q_max):
            raise ValueError(f"initial joint position {self.q.tolist()} is outside the joint limits")
        self.qd = np.zeros(self.robot.nq)
        self.t = 0.0
        self.events: list[SimEvent] = []
        self.gripper_signals: list[str] = []  # the gripper's own reports (GRIPPER_SIGNALS), in order
        self.camera = Camera(lambda part: self.part_pose[part], self.cfg.camera)
        self._delay: deque[np.ndarray] = deque(np.zeros(self.robot.nq) for _ in range(self.cfg.delay_cycles))
        self.wrench_world = np.zeros(6)   # on the held part, about its origin, world axes
        self.wrench_sensor = np.zeros(6)  # true wrench at the sensor origin, sensor axes
        self.ft = np.zeros(6)             # the sensor's reading
        self._held_fid = -1              # a Pinocchio frame at the held part's origin, fixed to the TCP
        self._shift = np.eye(6)            # held-part axes and origin -> sensor axes and origin (while held)
        self._T_sh = np.eye(4)             # the held part (unturned) in the sensor frame
        self._ws_axes = np.zeros(6)        # the held part's wrench in its own axes
        self._rotated_base = not np.allclose(self.R_wb, np.eye(3))
        self._p_wb = self.T_wb[:3, 3].copy()
        self._tw = np.zeros(6)
        self._ww2 = self.wrench_world.reshape(2, 3)  # [f; τ] as rows, for one product with R
        self._wa2 = self._ws_axes.reshape(2, 3)
        self._tw2 = self._tw.reshape(2, 3)
        # plain floats for the per-step checks (pydantic attributes and tiny numpy reductions cost more)
        self._dt = float(self.cfg.dt)
        tau = float(self.cfg.lag_time_constant)
        self._lag = self._dt / (tau + self._dt) if tau > 0 else 0.0
        self._v_max = self.robot.v_max.tolist()
        self._q_lim = list(zip(self.robot.q_min.tolist(), self.robot.q_max.tolist()))
        self._qstep = np.zeros(self.robot.nq)
        self.last_contact: Any = None
        self._grip_reset()
        self._kinematics()

    # -- state ---------------------------------------------------------------------------------
    def held_pose(self) -> np.ndarray | None:
        return None if self.held is None else self.part_pose[self.held]

    @property
    def T_world_tcp(self) -> np.ndarray:
        self.robot.update(self.q)  # a no-op at the q of the last update
        return self.T_wb @ self.robot.pose(self.robot.tcp)

    @property
    def T_world_sensor(self) -> np.ndarray:
        """The F/T sensor's world pose (computed on demand: the step itself needs only the held part's)."""
        self.robot.update(self.q)
        return self._to_world(self.robot.pose(self.robot.ft_sensor))

    def _to_world(self, T_base: np.ndarray) -> np.ndarray:
        """A fresh base-frame pose moved into the world frame (in place when the base is not rotated)."""
        if self._rotated_base:
            return self.T_wb @ T_base
        T_base[:3, 3] += self._p_wb
        return T_base

    def _kinematics(self) -> None:
        r = self.robot
        r.update(self.q)
        if self.held is not None:  # r.pose, inlined (it runs every step)
            T = pin.updateFramePlacement(r.model, r.data, self._held_fid).homogeneous
            if self._rotated_base:
                T = self.T_wb @ T
            else:
                T[:3, 3] += self._p_wb
            if self.grip_angle != self._turn_angle:  # it changes only while slipping (or elastic)
                self._turn_angle, self._turn = self.grip_angle, self._grip_turn(self.grip_angle)
                self._shift = _sensor_map(self._T_sh @ self._turn)  # the turned part rides on the sensor
            if self.grip_angle:  # turned in the fingers about their axis through the TCP
                T = T @ self._turn
            self.part_pose[self.held] = T

    # -- the grip: compliance about the finger axis, then slip ---------------------------------------
    def _grip_reset(self) -> None:
        self.grip_angle = 0.0      # the part's rotation in the fingers about their axis, rad (elastic + slipped)
        self.grip_slipped = 0.0    # the part of it friction gave way to (stays when the load goes)
        self.grip_torque = 0.0     # the load's torque about the finger axis through the TCP, N m
        self._grip_elastic = 0.0
        self._grip_slipping = False
        self._turn_angle, self._turn = 0.0, np.eye(4)  # the last _grip_turn, kept while the angle holds

    def _grip_setup(self) -> None:
        """The finger axis (TCP x, the fingers' closing direction) and the TCP, in the held part's frame."""
        T_ht = np.linalg.inv(self.T_tcp_held)
        a, c = T_ht[:3, 0].copy(), T_ht[:3, 3].copy()
        self._grip_a, self._grip_c = a, c
        self._grip_av = np.vstack([a, np.cross(a, c)])  # rows: a, a × c (part axes)
        self._grip_uv = np.zeros((2, 3))
        self._grip_k = float(self.grasp.rotational_stiffness)
        self._grip_cap = float(self.grasp.slip_torque) / self._grip_k  # the largest elastic deflection

    def _grip_turn(self, angle: float) -> np.ndarray:
        """Rotation by `angle` about the finger axis through the TCP, in the part's frame (it fixes a and c)."""
        (x, y, z), c = self._grip_a.tolist(), self._grip_c
        s, k = math.sin(angle), 1.0 - math.cos(angle)
        R = np.array([[1 - k * (y * y + z * z), k * x * y - s * z, k * x * z + s * y],
                      [k * x * y + s * z, 1 - k * (x * x + z * z), k * y * z - s * x],
                      [k * x * z - s * y, k * y * z + s * x, 1 - k * (x * x + y * y)]])
        M = np.eye(4)
        M[:3, :3] = R
        M[:3, 3] = c - R @ c
        return M

    def _step_grip(self) -> None:
        """Elastic below τ_slip = μF·span/2 (θ = τ/K_θ); past it the excess turns the part for good."""
        np.dot(self._grip_av, self.part_pose[self.held][:3, :3].T, out=self._grip_uv)  # a, a×c in world axes
        (ux, uy, uz), (vx, vy, vz) = self._grip_uv.tolist()
        (fx, fy, fz), (tx, ty, tz) = self._ww2.tolist()
        tau = ux * tx + uy * ty + uz * tz - (vx * fx + vy * fy + vz * fz)  # about the axis through the TCP
        self.grip_torque = tau
        if self.grip_elastic:  # the applied deflection follows the load, relaxed
            e = self._grip_elastic + GRIP_RELAXATION * (tau / self._grip_k - self._grip_elastic)
        else:  # the deflection is the controller's: here it only tells whether friction holds
            e = tau / self._grip_k
        cap = self._grip_cap
        if e > cap or e < -cap:
            limited = cap if e > 0 else -cap
            self.grip_slipped += (e - limited) * (1.0 if self.grip_elastic else GRIP_RELAXATION)
            e = limited
            if not self._grip_slipping:  # one event a slip, not one per step of it
                self.events.append(SimEvent(self.t, "grasp_slipped", {"part": self.held, "torque": tau}))
            self._grip_slipping = True
        elif self._grip_slipping and -GRIP_REARM * cap < e < GRIP_REARM * cap:
            self._grip_slipping = False  # friction holds again: the next slip is a new one
        self._grip_elastic = e
        self.grip_angle = self.grip_slipped + e if self.grip_elastic else self.grip_slipped

    # -- commands ------------------------------------------------------------------------------
    def close_gripper(self) -> None:
        self.gripper.command(close=True)

    def open_gripper(self) -> None:
        self.gripper.command(close=False)

    def step(self, qd_des: np.ndarray) -> None:
        """Advance one control period with the commanded joint velocity."""
        dt, r = self._dt, self.robot
        cmd = qd_des if isinstance(qd_des, np.ndarray) else np.asarray(qd_des, dtype=float)
        if self._delay:
            self._delay.append(cmd.copy())
            cmd = self._delay.popleft()
        if self._lag:
            qd = self.qd + self._lag * (cmd - self.qd)
        else:
            qd = cmd.copy()
        if _outside_speed(qd.tolist(), self._v_max):
            over = np.abs(qd) > r.v_max
            for j in np.flatnonzero(over):
                self.events.append(SimEvent(self.t, "velocity_limit", {"joint": int(j), "commanded": float(qd[j])}))
            np.clip(qd, -r.v_max, r.v_max, out=qd)
        q_next = np.multiply(qd, dt, out=self._qstep)
        q_next = q_next + self.q
        if _outside_range(q_next.tolist(), self._q_lim):
            out = (q_next < r.q_min) | (q_next > r.q_max)
            for j in np.flatnonzero(out):
                self.events.append(SimEvent(self.t, "position_limit", {"joint": int(j), "would_reach": float(q_next[j])}))
            np.clip(q_next, r.q_min, r.q_max, out=q_next)
            qd = (q_next - self.q) / dt
        self.q = q_next
        self.qd = qd
        self.t += dt
        self._kinematics()
        if self.gripper.state in _MOVING:
            self._step_gripper(dt)
        self._step_contact(dt)

    def _step_gripper(self, dt: float) -> None:
        done = self.gripper.step(dt)
        if done == "closed":
            self._event("gripper_closed")
            self._attach()
        elif done == "opened":
            self._event("gripper_opened")
            if self.held is not None:
                part = self.held
                self.events.append(SimEvent(self.t, "released", {"part": part}))
                self.held = None
                self.T_tcp_held = np.eye(4)
                self._grip_reset()  # the part stays where it turned to
                self._shift = np.eye(6)
                if self.contact is not None:
                    self.settle(part)  # the fingers' push is gone: the part springs back out of its contacts

    def settle(self, part: str, load: np.ndarray | None = None) -> dict[str, Any]:
        """Move a part that nothing holds to its static equilibrium in its contacts: where the contact wrench
        balances `load` (about the part's origin, world axes; default none: the simulator applies no gravity
        to parts), not where the fingers last pressed it. Each step solves K δ = w + load for the twist
        displacement δ (`_settle_step`: the contacts' normal and stick stiffness), the contacts re-found at the
        new pose; a direction no contact constrains does not move. Leaves the contact model with nothing held
        and the part where it settled; records a "settled" event with the motion and the force left."""
        load = np.zeros(6) if load is None else np.asarray(load, dtype=float)
        T = self.part_pose[part].copy()
        start = T.copy()
        self.contact.set_held(part)
        residual, steps, budget = np.zeros(6), 0, None
        for steps in range(1, SETTLE_ITERATIONS + 1):
            res = self.contact.step(T, np.zeros(6), self._dt)
            residual = res.wrench + load
            if (np.linalg.norm(residual[:3]) <= SETTLE_FORCE_TOLERANCE
                    and np.linalg.norm(residual[3:]) <= SETTLE_TORQUE_TOLERANCE):
                break
            delta = _settle_step(res.contacts, T[:3, 3], residual)
            if delta is None:  # nothing to push against (a load and no contact): not a static state, stay
                break
            deepest, largest = _penetration_and_motion(res.contacts, T[:3, 3], delta)
            if budget is None:  # springing back undoes the penetration it was released with, no more
                budget = SETTLE_SPRING_BACK * deepest
            scale = min(1.0, deepest / largest, budget / largest) if largest > 0.0 else 1.0
            T = _displaced(T, delta * scale)
            budget -= scale * largest
            if budget <= 0.0:
                break
        self.part_pose[part] = T
        residual = self.contact.step(T, np.zeros(6), self._dt).wrench + load  # the model keeps this pose
        self.contact.set_held(None)
        detail = {"part": part, "moved_m": float(np.linalg.norm(T[:3, 3] - start[:3, 3])), "steps": steps,
                  "residual_force_n": float(np.linalg.norm(residual[:3]))}
        self.events.append(SimEvent(self.t, "settled", detail))
        return detail

    def _attach(self) -> None:
        """Grasp the part whose grasp frame is within tolerance of the TCP (its z along the frame's approach),
        keeping whatever pose error the grasp had."""
        tcp = self.T_world_tcp
        best: tuple[float, str, dict[str, float]] | None = None
        for part in self.world.parts:
            if part.fixed:
                continue
            for fr in part.frames:
                if fr.role != "grasp":
                    continue
                G = self.part_pose[part.name] @ fr.pose.matrix() @ fr.tcp_offset()
                dist = float(np.linalg.norm(G[:3, 3] - tcp[:3, 3]))
                angle = float(np.arccos(np.clip(G[:3, 2] @ tcp[:3, 2], -1.0, 1.0)))
                if dist <= self.cfg.grasp_position_tolerance and angle <= self.cfg.grasp_angle_tolerance:
                    if best is None or dist < best[0]:
                        best = (dist, part.name, {"position_error": dist, "angle_error": angle, "frame": fr.name})
        if best is None:
            self._event("grasp_missed")
            return
        _, name, detail = best
        self.held = name
        self.T_tcp_held = np.linalg.inv(tcp) @ self.part_pose[name]
        if name in self.grasp_slip:  # the part settles in the fingers off where it was closed on
            self.T_tcp_held[:3, 3] += self.grasp_slip[name]
            self.part_pose[name] = tcp @ self.T_tcp_held
        r = self.robot
        self._held_fid = r.attach_frame("sim_held_part", r.tcp, self.T_tcp_held)
        self._grip_reset()
        if self.grasp is not None:
            self._grip_setup()
        r.update(self.q)  # attaching may have rebuilt the Pinocchio data
        self._T_sh = np.linalg.inv(r.pose(r.ft_sensor)) @ r.pose(self._held_fid)  # the held part in the sensor
        self._shift = _sensor_map(self._T_sh)
        self.events.append(SimEvent(self.t, "grasped", {"part": name, **detail}))
        if self.contact is not None:
            self.contact.set_held(name)

    def _step_contact(self, dt: float) -> None:
        if self.held is None or self.contact is None:
            self.wrench_world[:] = 0.0
        else:
            r = self.robot
            T_h = self.part_pose[self.held]
            tw = self._tw  # [v of the part's origin; ω], base axes, then world axes
            np.dot(pin.getFrameJacobian(r.model, r.data, self._held_fid, LWA), self.qd, out=tw)  # r.jacobian
            if self._rotated_base:
                np.dot(self._tw2.copy(), self.R_wb.T, out=self._tw2)
            res = self.contact.step(T_h, tw, dt)
            self.last_contact = res
            self.wrench_world[:] = res.wrench
            if self.grasp is not None:
                self._step_grip()
        self._sense()

    def _sense(self) -> None:
        """Move the held part's wrench to the sensor origin and axes; add the sensor's noise and bias."""
        ws = self.wrench_sensor
        if self.held is None:
            ws[:] = 0.0  # no held part, no contact wrench
        else:
            # into the held part's axes (R_whᵀf, R_whᵀτ), then the constant map to the sensor
            np.dot(self._ww2, self.part_pose[self.held][:3, :3], out=self._wa2)
            np.dot(self._shift, self._ws_axes, out=ws)
        # rebound, not copied: readers take sim.ft afresh each step
        self.ft = ws.copy() if self.sensor is None else self.sensor.measure(ws)

    def _event(self, kind: str, **detail: Any) -> None:
        self.events.append(SimEvent(self.t, kind, detail))
        if kind in GRIPPER_SIGNALS:
            self.gripper_signals.append(kind)

    def violations(self) -> list[SimEvent]:
        return [e for e in self.events if e.kind in ("position_limit", "velocity_limit")]
