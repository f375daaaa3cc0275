"""The helix model of a screw in a threaded hole.

The screw's thread flank rests on the hole's flank along a helix of pitch P: with x the
screw's tightening angle relative to the thread start in turns, the flank allows the screw tip
down to depth h_flank = P (x − m). Before engagement m = floor(x) + 1, so the flank is the top
turn of the hole thread, a ramp: a reverse turn rides the screw up the ramp and drops it by a
pitch as its start passes the hole's start (the engagement drop a thread-finding skill looks
for). Tightening past x = m keeps m: the screw is engaged and follows the helix down.

The flank force acts at three points on the pitch radius of each engaged ring (the tip, and the top
engaged turn once more than a pitch is in) along the V flank's normal: the helix normal (axial cos λ,
tangential sin λ, lead angle λ) tipped by the flank half angle β towards the axis. So an axial load
F needs F / cos β of normal force (the V-thread's friction μ / cos β comes out of the geometry), and
a screw moved off the thread's axis by δ presses its flanks in on that side by δ sin β: the flanks push
it back with k sin²β / 2 · δ while the preload keeps every point pressed, at most F tan β beyond
(a tilted screw: its two rings move opposite ways, a restoring moment). Farther off the axis than the
thread overlap (H1 = 0.54 P) no flank meets. A bore (a PegInHole with the thread's fit clearance)
holds a screw that is not engaged in the clearance.
Once engaged, the flanks have an axial play (`backlash`); turning further than the screw follows
brings the other flank to bear and pulls it in. At the engagement length the head seats on the
top face, and tightening on clamps it: the torque rises steeply.

Clamping: once the head seats, each further turn stretches the screw and squeezes the joint by a pitch, so
the clamp force grows as F = joint_stiffness · P · (turns past snug). It is internal (the head's reaction on
the plate and the hole thread's pull on the screw cancel axially): it loads the head seat and the upper flank
with F each, and their friction and the helix give the tightening torque, the standard screw torque relation
T = F (P/2π + μ r2/cos β + μ r_h) ≈ F (0.16 P + 0.58 μ d2 + μ r_h).

Cross-thread: if, when the thread engages, the screw axis is tilted from the hole axis by more
than `cross_thread_tolerance`, the threads bind: a radial squeeze that grows with the depth
turned since engagement adds friction, so torque rises long before the engagement length.
"""
from __future__ import annotations

import math

import numpy as np

from skills.world import WorldModel

from .exceptions import ContactError
from .frames import FLIP_Z, frame_in_part, invert
from .peg_hole import PegInHole
from .raw import RawContact


CLEAR_OF_HOLE = 5.0  # nominal diameters off the hole's axis beyond which no flank is computed (a screw on a feeder)
THREAD_HEIGHT = 0.5413  # ISO basic thread overlap H1 = 5H/8 (H = 0.866 P), in pitches: farther off axis no flank meets
# N/m: the default bolted joint reaches an M8's 3 N·m 30° past snug, a "hard joint" (ISO 5393); a steel M8 alone is
# ~10x stiffer, which the 1 ms step would not resolve
JOINT_STIFFNESS = 1.6e7
CLAMP_DEPTH = 1e-4  # m: the clamp contacts' nominal depth (their scale makes the force; see _clamp_contacts)


class ScrewThread:
    """A screw/threaded-hole pair: frames as for PegInHole (screw tip z out of the tip, hole mouth z out)."""

    kind = "screw_thread"

    def __init__(self, screw_part: str, screw_frame: str, hole_part: str, hole_frame: str, *,
                 nominal_diameter: float, pitch: float, engagement_length: float,
                 thread_start: float = 0.0, fit_clearance: float = 2e-4, hole_depth: float | None = None,
                 backlash: float | None = None,
                 head_radius: float | None = None, joint_stiffness: float = JOINT_STIFFNESS, flank_half_angle: float = math.radians(30.0),
                 cross_thread_tolerance: float = math.radians(3.0), cross_thread_stiffness_ratio: float = 1.0,
                 screw_z_out_of_tip: bool = True, hole_z_out_of_hole: bool = True, name: str | None = None) -> None:
        self.name = name or f"{screw_part}_in_{hole_part}"
        for field, value in {"nominal_diameter": nominal_diameter, "pitch": pitch,
                             "engagement_length": engagement_length}.items():
            if not value > 0:
                raise ContactError(f"{self.name}: {field} must be > 0 (got {value})")
        if pitch >= nominal_diameter:
            raise ContactError(f"{self.name}: pitch must be smaller than nominal_diameter")
        if not 0 <= fit_clearance < nominal_diameter / 4:
            raise ContactError(f"{self.name}: fit_clearance must be in [0, nominal_diameter/4)")
        self.peg_part, self.hole_part = screw_part, hole_part
        self.screw_frame, self.hole_frame = screw_frame, hole_frame
        self.d, self.pitch, self.engagement_length = float(nominal_diameter), float(pitch), float(engagement_length)
        self.thread_start = float(thread_start)  # tightening angle (rad) at which the two thread starts meet
        self.r_pitch = (self.d - 0.6495 * self.pitch) / 2.0  # ISO pitch diameter d2 = d − 0.6495 P
        self.lead_angle = math.atan(self.pitch / (2.0 * math.pi * self.r_pitch))
        self.flank_half_angle = float(flank_half_angle)
        self.cross_thread_tolerance = float(cross_thread_tolerance)
        self.cross_thread_stiffness_ratio = float(cross_thread_stiffness_ratio)
        # the head's friction radius (d_w + d_h)/4, a hex head's bearing face d_w = 1.5 d on a d clearance hole
        self.head_radius = float(head_radius) if head_radius is not None else 0.625 * self.d
        self.joint_stiffness = float(joint_stiffness)
        self.contact_stiffness = 1.0e5  # N/m, the pair's k (the contact model sets it)
        self.clamps = True  # the contact model gives the clamp contacts their own coefficients (no dampers)
        self.backlash = float(backlash) if backlash is not None else 0.1 * self.pitch  # axial play of the flanks
        depth = float(hole_depth) if hole_depth is not None else self.engagement_length + 3.0 * self.pitch
        self._flip_screw, self._flip_hole = not screw_z_out_of_tip, not hole_z_out_of_hole
        self.bore = PegInHole(screw_part, screw_frame, hole_part, hole_frame, peg_radius=self.d / 2 - fit_clearance / 2,
                              hole_radius=self.d / 2, hole_depth=depth, hole_chamfer=min(self.pitch / 2, depth / 4),
                              peg_chamfer=min(self.pitch / 2, self.d / 8), peg_length=2.0 * depth,
                              peg_z_out_of_tip=screw_z_out_of_tip, hole_z_out_of_hole=hole_z_out_of_hole,
                              name=f"{self.name}.bore")
        ang = np.array([0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0])
        self._cos, self._sin = np.cos(ang), np.sin(ang)
        self.T_screw_part_frame: np.ndarray | None = None
        self.T_hole_part_frame: np.ndarray | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the turn count and the engagement (a fresh placement)."""
        self._turns: float | None = None     # unwrapped tightening angle, turns
        self._m: int | None = None
        self._engaged_at: float | None = None  # tip depth at engagement
        self._snug_turns: float | None = None  # turn count when the head first touched its seat, engaged
        self.cross_threaded = False

    def bind(self, world: WorldModel) -> None:
        self.bore.bind(world)
        Ts = frame_in_part(world, self.peg_part, self.screw_frame, f"{self.name}.screw_frame")
        Th = frame_in_part(world, self.hole_part, self.hole_frame, f"{self.name}.hole_frame")
        self.T_screw_part_frame = Ts @ FLIP_Z if self._flip_screw else Ts
        self.T_hole_part_frame = Th @ FLIP_Z if self._flip_hole else Th

    # --- state --------------------------------------------------------------------------------
    @property
    def engaged(self) -> bool:
        return self._engaged_at is not None

    def clamp_force(self) -> float:
        """The joint's clamp force (N): joint_stiffness · P · turns past snug (0 before the head seats)."""
        if self._snug_turns is None or self._turns is None:
            return 0.0
        return self.joint_stiffness * self.pitch * max(0.0, self._turns - self._snug_turns)

    def tightening_torque(self, mu: float) -> float:
        """The standard screw torque relation at the current clamp force, T = F (0.16 P + 0.58 μ d2 + μ r_h)."""
        return self.clamp_force() * (0.16 * self.pitch + 0.58 * mu * 2.0 * self.r_pitch + mu * self.head_radius)

    def flank_depth(self) -> float | None:
        """Depth of the flank under the screw tip at the current turn (m), once a pose was seen."""
        return None if self._turns is None or self._m is None else self.pitch * (self._turns - self._m)

    def _update_turns(self, R: np.ndarray) -> float:
        # Tightening (right hand) is a negative rotation about the hole's z (out of the hole).
        raw = -math.atan2(R[1, 0], R[0, 0]) / (2.0 * math.pi) - self.thread_start / (2.0 * math.pi)
        if self._turns is None:
            self._turns = raw
        else:
            delta = raw - self._turns
            self._turns += delta - round(delta)
        return self._turns

    def _clamp_contacts(self, clamp: float, Rwh, pwh, z: float, cz: float, sz: float, mu_scale: float) -> list:
        """Three head-seat and three upper-flank contacts carrying the clamp force F each (axially), at a nominal
        depth CLAMP_DEPTH: their `scale` carries the force, so their stick springs stiffen with it and they slide."""
        out = []
        for i in range(3):
            c, s = self._cos[i], self._sin[i]
            head = np.array([self.head_radius * c, self.head_radius * s, 0.0])
            out.append(RawContact(tuple((Rwh @ head + pwh).tolist()), tuple((Rwh @ np.array([0.0, 0.0, 1.0])).tolist()),
                                  CLAMP_DEPTH, (self.name, "clamp_seat", i), f"{self.kind}:{self.name}/clamp_seat",
                                  clamp / (3.0 * self.contact_stiffness * CLAMP_DEPTH)))
            flank = np.array([self.r_pitch * c, self.r_pitch * s, z])
            normal = -(np.array([0.0, 0.0, cz]) + sz * np.array([s, -c, 0.0]))  # pulls in along the helix normal
            out.append(RawContact(tuple((Rwh @ flank + pwh).tolist()), tuple((Rwh @ normal).tolist()), CLAMP_DEPTH,
                                  (self.name, "clamp_flank", i), f"{self.kind}:{self.name}/clamp_flank",
                                  clamp / (3.0 * cz * self.contact_stiffness * CLAMP_DEPTH), mu_scale))
        return out

    def _flank_rings(self, T: np.ndarray, h: float) -> list[tuple[float, float, float]]:
        """(x, y, z) in the hole frame of the screw's axis at its engaged thread rings: at the tip, and, once more
        than a pitch is in, at its top engaged turn (a tilted screw's flanks press in at both ends)."""
        top = min(h, self.engagement_length) - self.pitch / 2
        rings = [(T[0, 3], T[1, 3], T[2, 3])]
        if top > self.pitch:
            p = T[:3, 3] - T[:3, 2] * top  # up the screw's axis (its z points into the hole)
            rings.append((p[0], p[1], p[2]))
        return rings

    def contacts(self, T_world_screw_part: np.ndarray, T_world_hole_part: np.ndarray) -> list[RawContact]:
        out = list(self.bore.contacts(T_world_screw_part, T_world_hole_part))
        T_hole = T_world_hole_part @ self.T_hole_part_frame
        Rwh, pwh = T_hole[:3, :3], T_hole[:3, 3]
        T = invert(T_hole) @ (T_world_screw_part @ self.T_screw_part_frame)
        off_axis = math.hypot(T[0, 3], T[1, 3])
        if off_axis > CLEAR_OF_HOLE * self.d:
            return out  # the screw is nowhere near the hole: its threads cannot touch (the bore says the rest)
        h = -T[2, 3]  # tip depth below the mouth
        x = self._update_turns(T[:3, :3])
        P = self.pitch
        if self._m is None:
            self._m = math.floor(x) + 1
        flank = P * (x - self._m)
        resting = h > flank - P / 4
        if x < self._m - 1 or not resting and self._engaged_at is None:
            self._m = math.floor(x) + 1  # on the top ramp: a reverse turn past the start drops a pitch
            flank = P * (x - self._m)
        if self._engaged_at is None and x >= self._m and resting:
            self._engaged_at = h
            tilt = math.acos(max(-1.0, min(1.0, -T[2, 2])))
            self.cross_threaded = tilt > self.cross_thread_tolerance
        if self._engaged_at is not None and flank < -P / 2:
            self._engaged_at, self.cross_threaded, self._snug_turns = None, False, None  # backed out of the thread
        seat = h - self.engagement_length
        if self._engaged_at is not None and self._snug_turns is None and seat > 0:
            self._snug_turns = x  # the head touches its seat: from here each turn clamps
        clamp = self.clamp_force()
        if off_axis > THREAD_HEIGHT * P and clamp == 0.0:
            return out  # the threads no longer overlap radially: no flank carries the screw (the bore says the rest)

        lam, cz, sz = self.lead_angle, math.cos(self.lead_angle), math.sin(self.lead_angle)
        scale, mu_scale = 1.0 / 3.0, 1.0 / math.cos(self.flank_half_angle)
        z = T[2, 3]

        def world(v: np.ndarray) -> tuple[float, float, float]:
            return tuple((Rwh @ v).tolist())

        cb, sb = math.cos(self.flank_half_angle), math.sin(self.flank_half_angle)
        rings = self._flank_rings(T, h)

        def flank_contacts(depth: float, up: float, feature: str) -> None:
            # three points of the pitch circle per engaged ring (hole frame), pushed along the V flank's normal: the
            # helix normal tipped by β towards the axis; a screw off the axis presses its flanks in on that side
            ring_scale = scale / len(rings)
            for j, (ox, oy, zj) in enumerate(rings):
                for i in range(3):
                    er = np.array([self._cos[i], self._sin[i], 0.0])
                    tighten = np.array([self._sin[i], -self._cos[i], 0.0])  # −z × e_r
                    pen = depth * cz * cb + (ox * er[0] + oy * er[1]) * sb
                    if pen <= 0.0:
                        continue
                    point = np.array([ox + self.r_pitch * er[0], oy + self.r_pitch * er[1], zj])
                    normal = cb * up * (np.array([0.0, 0.0, cz]) + sz * tighten) - sb * er
                    out.append(RawContact(tuple((Rwh @ point + pwh).tolist()), world(normal), pen,
                                          (self.name, feature, 3 * j + i), f"{self.kind}:{self.name}/{feature}",
                                          ring_scale))

        if clamp > 0.0:  # the clamp: the hole's thread pulls the screw in, its head pushes on the seat, F each
            out.extend(self._clamp_contacts(clamp, Rwh, pwh, z, cz, sz, mu_scale))
        if h > flank:  # the screw's lower flank on the hole's: pushes it up and along the helix
            flank_contacts(h - flank, 1.0, "flank")
        elif self._engaged_at is not None and flank - h > self.backlash:  # the other flank pulls it in
            flank_contacts(flank - h - self.backlash, -1.0, "upper_flank")
        if self.cross_threaded and self._engaged_at is not None and h > self._engaged_at:
            squeeze = (h - self._engaged_at) * math.tan(self.cross_thread_tolerance) * self.cross_thread_stiffness_ratio
            for i in range(3):
                er = np.array([self._cos[i], self._sin[i], 0.0])
                point = np.array([self.r_pitch * er[0], self.r_pitch * er[1], z])
                out.append(RawContact(tuple((Rwh @ point + pwh).tolist()), world(-er), squeeze, (self.name, "cross", i),
                                      f"{self.kind}:{self.name}/cross_thread", scale, mu_scale))
        if seat > 0:
            for i in range(3):
                point = np.array([self.head_radius * self._cos[i], self.head_radius * self._sin[i], 0.0])
                out.append(RawContact(tuple((Rwh @ point + pwh).tolist()), world(np.array([0.0, 0.0, 1.0])), seat,
                                      (self.name, "seat", i), f"{self.kind}:{self.name}/head_seat", scale))
        return out
