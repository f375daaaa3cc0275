"""The analytic model of a coaxial peg in a chamfered bore (blind, or through a plate).

Both parts are solids of revolution, so every contact lies in the meridian plane through the
direction in which the peg is displaced. The peg profile (tip face, 45° chamfer, cylinder, top)
and the hole profile (bottom, bore wall, 45° chamfer, top face) are polylines in that plane.
Between profile vertices the penetration is convex along the axis, so the deepest points are
at the vertices: each peg vertex ring is tested against the hole profile and each hole vertex
ring against the peg profile (the vertex of one against the surface of the other, as a mesh
collision would). The ring's extreme point in the displacement direction is taken exactly, so
tilts are exact too. The tip face on the bottom is sampled at `face_points` points around the
tip rim, each carrying 1/n of the stiffness, so a flat seat has a rotational stiffness (for any
n >= 3 a fully seated face gets the same k·δ and k·r²/2 tilt stiffness: 4 is the default); the tip
face resting on the top face (a lens of overlap near the rim) is carried by the tip ring's
extreme point.

Frames: the peg frame sits at the centre of the tip face with z along the axis, out of the tip
(the insertion direction); a frame elsewhere on the axis gives `tip_offset`, the distance from
its origin to the tip face along that z (peg_chamfer for a frame at the top of the tip chamfer).
The hole frame sits at the centre of the mouth (the top face plane) with z along the axis, out
of the hole; `through=True` makes it a through hole in a plate `hole_depth` thick. The material
around the bore is a ring block `top_face_width` wide (default: the hole radius) reaching as far
below the bottom, so parts beside it are not inside it. `peg_z_out_of_tip=False` and
`hole_z_out_of_hole=False` take frames whose z points the other way.
"""
from __future__ import annotations

import math

import numpy as np

from skills.world import WorldModel

from .exceptions import ContactError
from .frames import FLIP_Z, frame_in_part, invert
from .raw import RawContact

_EPS = 1e-12
_BOTTOM, _WALL, _CHAMFER, _TOP, _OUTER, _BASE, _UNDERSIDE = range(7)  # hole profile features
_TIP, _PEG_CHAMFER, _SIDE, _PEG_TOP = 0, 1, 2, 3                       # peg profile segments
_HOLE_NAMES = ("bottom", "wall", "chamfer", "top_face", "outer_wall", "base", "underside")
_HOLE_FACES = (_BOTTOM, _TOP, _BASE, _UNDERSIDE)
_PEG_NAMES = ("tip_face", "peg_chamfer", "peg_side", "peg_top")
RING_POINTS = 8   # samples of a ring that overlaps a chamfer or face all round
PRESS_POINTS = 4  # radial contacts of the press fit round the circumference
# A steel shaft in an aluminium hub twice its radius (E 210/70 GPa, ν 0.3/0.33): Lamé's radial squeeze per unit
# engaged length and unit radial interference, 2π / ((1/E_h)((Ro²+R²)/(Ro²−R²) + ν_h) + (1 − ν_s)/E_s)
FIT_STIFFNESS = 2.0e11  # N/m²
DEFAULT_CONTACT_STIFFNESS = 5.0e5  # N/m, ContactParams' default: the press fit's force is expressed in it


class PegInHole:
    """A coaxial peg/hole pair, described by two frames and the pair's dimensions (SI units)."""

    kind = "peg_in_hole"

    def __init__(self, peg_part: str, peg_frame: str, hole_part: str, hole_frame: str, *,
                 peg_radius: float, hole_radius: float, hole_depth: float,
                 peg_chamfer: float = 0.0, hole_chamfer: float = 0.0, peg_length: float | None = None,
                 peg_z_out_of_tip: bool = True, hole_z_out_of_hole: bool = True,
                 tip_offset: float = 0.0, through: bool = False, face_points: int = 4,
                 top_face_width: float | None = None, fit_stiffness: float = FIT_STIFFNESS,
                 name: str | None = None) -> None:
        self.name = name or f"{peg_part}_in_{hole_part}"
        checks = {"peg_radius": peg_radius, "hole_radius": hole_radius, "hole_depth": hole_depth,
                  "fit_stiffness": fit_stiffness}
        for field, value in checks.items():
            if not value > 0:
                raise ContactError(f"{self.name}: {field} must be > 0 (got {value})")
        if peg_chamfer < 0 or peg_chamfer >= peg_radius:
            raise ContactError(f"{self.name}: peg_chamfer must be in [0, peg_radius) (got {peg_chamfer})")
        if hole_chamfer < 0 or hole_chamfer >= hole_depth:
            raise ContactError(f"{self.name}: hole_chamfer must be in [0, hole_depth) (got {hole_chamfer})")
        if face_points < 3:
            raise ContactError(f"{self.name}: face_points must be >= 3 (got {face_points})")
        self.peg_part, self.peg_frame, self.hole_part, self.hole_frame = peg_part, peg_frame, hole_part, hole_frame
        self.peg_radius, self.hole_radius, self.hole_depth = float(peg_radius), float(hole_radius), float(hole_depth)
        self.peg_chamfer, self.hole_chamfer = float(peg_chamfer), float(hole_chamfer)
        self.peg_length = float(peg_length) if peg_length is not None else 2.0 * (hole_depth + hole_chamfer)
        if self.peg_length <= self.peg_chamfer:
            raise ContactError(f"{self.name}: peg_length must exceed peg_chamfer")
        self.peg_z_out_of_tip, self.hole_z_out_of_hole = peg_z_out_of_tip, hole_z_out_of_hole
        self._flip_peg, self._flip_hole = not peg_z_out_of_tip, not hole_z_out_of_hole
        self.tip_offset = float(tip_offset)
        self.through = bool(through)
        width = self.hole_radius if top_face_width is None else float(top_face_width)
        if not width > 0:
            raise ContactError(f"{self.name}: top_face_width must be > 0 (got {top_face_width})")
        self.top_face_width = width
        self.fit_stiffness = float(fit_stiffness)
        # the normal stiffness k of the force law: a press contact's depth is its force / k (ContactModel sets it)
        self.contact_stiffness = DEFAULT_CONTACT_STIFFNESS
        self._build_profiles(face_points, width)
        self.T_peg_part_frame: np.ndarray | None = None
        self.T_hole_part_frame: np.ndarray | None = None

    @classmethod
    def from_diameters(cls, peg_part: str, peg_frame: str, hole_part: str, hole_frame: str, *,
                       peg_diameter: float, hole_diameter: float, hole_depth: float, **kw) -> "PegInHole":
        """The same from diameters, as the planner's insert parameters give them."""
        return cls(peg_part, peg_frame, hole_part, hole_frame, peg_radius=peg_diameter / 2,
                   hole_radius=hole_diameter / 2, hole_depth=hole_depth, **kw)

    # --- set-up -------------------------------------------------------------------------------
    def _build_profiles(self, face_points: int, top_face_width: float) -> None:
        R, H, ch = self.hole_radius, self.hole_depth, self.hole_chamfer
        r, cp, L = self.peg_radius, self.peg_chamfer, self.peg_length
        self.r_tip = r - cp
        self.r_outer = R + ch
        # (rho, z) in the hole frame: bottom, wall, chamfer, top face, then the block's outer wall and base
        # (the block around the bore is a ring top_face_width wide and as deep again below the bottom).
        Ro, W = R + ch, top_face_width
        if self.through:  # a plate H thick: wall, chamfer, top face, outer wall, underside
            self._hole_segments = _segments([(R, -H), (R, -ch), (Ro, 0.0), (Ro + W, 0.0), (Ro + W, -H), (R, -H)])
            self._hole_labels = (_WALL, _CHAMFER, _TOP, _OUTER, _UNDERSIDE)
            self._block = (Ro + W, -H)
        else:
            self._hole_segments = _segments([(0.0, -H), (R, -H), (R, -ch), (Ro, 0.0), (Ro + W, 0.0),
                                             (Ro + W, -H - W), (0.0, -H - W)])
            self._hole_labels = (_BOTTOM, _WALL, _CHAMFER, _TOP, _OUTER, _BASE)
            self._block = (Ro + W, -H - W)
        # (rho', s) in the peg frame, s from the tip into the peg: tip face, chamfer, side, top.
        self._peg_segments = _segments([(0.0, 0.0), (r - cp, 0.0), (r, cp), (r, L), (0.0, L)])
        self._peg_stations = [(0.0, r - cp), (cp, r), (L, r)] if cp > 0 else [(0.0, r), (L, r)]
        self._hole_stations = [(-H, R), (-ch, R), (0.0, R + ch)] if ch > 0 else [(-H, R), (0.0, R)]
        self._face_dirs = [(math.cos(2 * math.pi * i / face_points), math.sin(2 * math.pi * i / face_points))
                           for i in range(face_points)]
        self._face_scale = 1.0 / face_points
        self._keys_peg = [(self.name, "peg_vertex", i) for i in range(len(self._peg_stations))]
        self._keys_hole = [(self.name, "hole_vertex", i) for i in range(len(self._hole_stations))]
        self._keys_face = [(self.name, "face", i) for i in range(face_points)]
        self._ring_dirs = [(math.cos(2 * math.pi * j / RING_POINTS), math.sin(2 * math.pi * j / RING_POINTS))
                           for j in range(RING_POINTS)]
        self._ring_scale = 1.0 / RING_POINTS
        self._press_dirs = [(math.cos(2 * math.pi * j / PRESS_POINTS), math.sin(2 * math.pi * j / PRESS_POINTS))
                            for j in range(PRESS_POINTS)]
        # how much wider than the bore each peg ring is, and how much narrower than the peg each hole edge (> 0:
        # interference, whose uniform part is the press fit's); 0.0 for a clearance fit
        self._peg_squeeze = [max(0.0, rs - R) for _, rs in self._peg_stations]
        self._hole_squeeze = [max(0.0, r - rv) for _, rv in self._hole_stations]
        self.interference = max(0.0, r - R)  # radial, m
        self._keys_peg_ring = [[(self.name, "peg_ring", i, j) for j in range(RING_POINTS)]
                               for i in range(len(self._peg_stations))]
        self._keys_hole_ring = [[(self.name, "hole_ring", i, j) for j in range(RING_POINTS)]
                                for i in range(len(self._hole_stations))]
        self._keys_press = [(self.name, "press", j) for j in range(PRESS_POINTS)]
        self._hole_sources = [f"{self.kind}:{self.name}/{n}" for n in _HOLE_NAMES]
        self._peg_sources = [f"{self.kind}:{self.name}/{n}" for n in _PEG_NAMES]
        self._press_source = f"{self.kind}:{self.name}/press_fit"
        # below the bore wall, the nearest solid surface other than the wall is this far under -H
        self._under_wall = 0.0 if self.through else top_face_width
        self._hole_cache_key: bytes | None = None
        self._hole_cache = None

    def bind(self, world: WorldModel) -> None:
        """Resolve the two frames against the world model."""
        for part in (self.peg_part, self.hole_part):
            try:
                world.part(part)
            except KeyError as exc:
                raise ContactError(f"{self.name}: no part named '{part}' in the world") from exc
        Tp = frame_in_part(world, self.peg_part, self.peg_frame, f"{self.name}.peg_frame")
        Th = frame_in_part(world, self.hole_part, self.hole_frame, f"{self.name}.hole_frame")
        Tp = Tp @ FLIP_Z if self._flip_peg else Tp
        shift = np.eye(4)
        shift[2, 3] = self.tip_offset  # from the frame origin to the tip face, along z out of the tip
        self.T_peg_part_frame = Tp @ shift
        self.T_hole_part_frame = Th @ FLIP_Z if self._flip_hole else Th

    def kernel_args(self) -> dict:
        """The constant geometry and the bound frames, as the compiled kernel (`_peg_hole_kernel.c`) takes them."""
        if self.T_peg_part_frame is None or self.T_hole_part_frame is None:
            raise ContactError(f"{self.name}: bind(world) was not called")
        return dict(hole_radius=self.hole_radius, hole_depth=self.hole_depth, hole_chamfer=self.hole_chamfer,
                    peg_radius=self.peg_radius, peg_chamfer=self.peg_chamfer, peg_length=self.peg_length,
                    r_tip=self.r_tip, top_face_width=self.top_face_width, under_wall=self._under_wall,
                    block=tuple(self._block), through=self.through, hole_segments=self._hole_segments,
                    hole_labels=self._hole_labels, peg_segments=self._peg_segments, peg_stations=self._peg_stations,
                    hole_stations=self._hole_stations, face_dirs=self._face_dirs, face_scale=self._face_scale,
                    ring_dirs=self._ring_dirs, ring_scale=self._ring_scale, press_dirs=self._press_dirs,
                    fit_stiffness=self.fit_stiffness, contact_stiffness=self.contact_stiffness,
                    T_peg_part_frame=np.ascontiguousarray(self.T_peg_part_frame, dtype=float),
                    T_hole_part_frame=np.ascontiguousarray(self.T_hole_part_frame, dtype=float))

    def kernel_keys(self) -> tuple[tuple, ...]:
        """The contact keys by the kernel's key slot: peg vertices, hole vertices, face samples, peg ring samples,
        hole ring samples, press-fit points."""
        return (*self._keys_peg, *self._keys_hole, *self._keys_face, *(k for ks in self._keys_peg_ring for k in ks),
                *(k for ks in self._keys_hole_ring for k in ks), *self._keys_press)

    def kernel_sources(self) -> tuple[str, ...]:
        """The contact sources by the kernel's source index: the hole's features, the peg's, then the press fit."""
        return (*self._hole_sources, *self._peg_sources, self._press_source)

    # --- geometry -----------------------------------------------------------------------------
    def peg_in_hole_frame(self, T_world_peg_part: np.ndarray, T_world_hole_part: np.ndarray) -> np.ndarray:
        """The peg frame (z out of the tip) in the hole frame (z out of the hole), 4x4."""
        if self.T_peg_part_frame is None or self.T_hole_part_frame is None:
            raise ContactError(f"{self.name}: bind(world) was not called")
        return invert(T_world_hole_part @ self.T_hole_part_frame) @ (T_world_peg_part @ self.T_peg_part_frame)

    def insertion_depth(self, T_world_peg_part: np.ndarray, T_world_hole_part: np.ndarray) -> float:
        """How far the peg tip is below the mouth plane, along the hole axis (m; negative above it)."""
        return float(-self.peg_in_hole_frame(T_world_peg_part, T_world_hole_part)[2, 3])

    def _hole_frame(self, T_world_hole_part: np.ndarray) -> tuple[np.ndarray, list[list[float]]]:
        """(T_hole_world, T_world_hole as nested lists), cached while the hole part does not move."""
        key = T_world_hole_part.tobytes()
        if self._hole_cache_key != key:
            T_wh = T_world_hole_part @ self.T_hole_part_frame
            self._hole_cache = (invert(T_wh), T_wh.tolist())
            self._hole_cache_key = key
        return self._hole_cache

    def _hole_sdf(self, rho: float, z: float) -> tuple[int, float, float, float] | None:
        """For a point (rho, z) inside the hole's solid: (segment, depth, closest rho, closest z)."""
        R, H, ch = self.hole_radius, self.hole_depth, self.hole_chamfer
        if z >= 0.0 or rho >= self._block[0] or z <= self._block[1]:
            return None
        if z >= -H:
            free = R if z <= -ch else R + (z + ch)
            if rho <= free:
                return None
            d = rho - R
            if z <= -ch - d and d <= z + H + self._under_wall and d <= self._block[0] - rho:
                return _WALL, d, R, z  # inside the wall, nearer it than the chamfer, the bottom or the block
        elif self.through:
            return None
        else:  # below the bottom plane: under the bore (the bottom) or under the wall (the corner)
            d = -H - z if rho < R else math.hypot(rho - R, z + H)
            if d <= z + H + self.top_face_width and d <= self._block[0] - rho:
                return _BOTTOM, d, (rho if rho < R else R), -H
        sg, d, qx, qy = _nearest(self._hole_segments, rho, z)
        return self._hole_labels[sg], d, qx, qy

    def _peg_sdf(self, rho: float, s: float) -> tuple[int, float, float, float] | None:
        """For a point (rho, s) inside the peg (peg frame): (segment, depth, closest rho, closest s)."""
        if s <= 0.0 or s >= self.peg_length:
            return None
        radius = self.r_tip + s if s < self.peg_chamfer else self.peg_radius
        if rho >= radius:
            return None
        d = radius - rho
        if s - self.peg_chamfer > d and d <= self.peg_length - s:
            return _SIDE, d, radius, s  # inside the side, nearer it than the chamfer, the tip face or the top
        return _nearest(self._peg_segments, rho, s)

    def contacts(self, T_world_peg_part: np.ndarray, T_world_hole_part: np.ndarray) -> list[RawContact]:
        """Penetrations of the pair; normals push the PEG out, in world axes."""
        return [RawContact((h[0], h[1], h[2]), (h[3], h[4], h[5]), h[6], h[7], h[8], h[9], h[10])
                for h in self.hits(T_world_peg_part, T_world_hole_part)]

    def hits(self, T_world_peg_part: np.ndarray, T_world_hole_part: np.ndarray) -> list[tuple]:
        """`contacts()` as flat tuples (x, y, z, nx, ny, nz, depth, key, source, scale, mu_scale), world axes.

        What the contact model's hot path reads: no objects per contact.
        """
        if self.T_peg_part_frame is None:
            raise ContactError(f"{self.name}: bind(world) was not called")
        T_hw, Wh = self._hole_frame(T_world_hole_part)
        M = T_hw.dot(T_world_peg_part).dot(self.T_peg_part_frame).tolist()  # .dot: half the call overhead of @
        px, py, pz = M[0][3], M[1][3], M[2][3]
        bx, by, bz = -M[0][2], -M[1][2], -M[2][2]  # from the tip into the peg body
        out: list[tuple] = []
        L, r = self.peg_length, self.peg_radius
        if bz > 0.0:  # tip first into the hole: the bounding cylinder's lowest point is on the tip rim
            reach = r * math.sqrt(max(0.0, 1.0 - bz * bz))
            lowest = pz - reach
            if lowest > 0.0:
                return out  # the whole peg is above the mouth plane
            # Clear inside the bore: every ring below the mouth plane is within the bore radius (|axis offset| + r
            # bounds a ring, and the offset is convex along the axis) and the tip is above the bottom.
            t = min(L, (reach - pz) / bz)  # past this the rings are wholly above the mouth plane
            if ((self.through or lowest > -self.hole_depth)
                    and max(math.hypot(px, py), math.hypot(px + t * bx, py + t * by)) + r <= self.hole_radius):
                return out
        elif pz - r > 0.0 and pz + L * bz - r > 0.0:
            return out  # the whole peg is above the mouth plane
        (r00, r01, r02, tx), (r10, r11, r12, ty), (r20, r21, r22, tz) = Wh[0], Wh[1], Wh[2]
        hole_names, peg_names = self._hole_sources, self._peg_sources

        R = self.hole_radius
        tb = math.hypot(bx, by)
        fallback = (-bx / tb, -by / tb) if tb > 1e-12 else (1.0, 0.0)

        # 1) peg vertex rings against the hole's wall and chamfer.
        H, ch = self.hole_depth, self.hole_chamfer
        under, outer, wall = self._under_wall, self._block[0], hole_names[_WALL]
        squeeze = self._peg_squeeze
        for i, (s, rs) in enumerate(self._peg_stations):
            cx, cy, cz = px + s * bx, py + s * by, pz + s * bz
            if cz - rs > 0.0:
                continue
            n = math.hypot(cx, cy)
            if n + rs <= R:
                continue  # the ring is within the bore radius: at most on the bottom, which the face samples carry
            ux, uy = (cx / n, cy / n) if n > 1e-12 else fallback
            ub = ux * bx + uy * by
            wx, wy, wz = ux - ub * bx, uy - ub * by, -ub * bz
            wn = math.sqrt(wx * wx + wy * wy + wz * wz)
            X, Y, Z = cx + rs * wx / wn, cy + rs * wy / wn, cz + rs * wz / wn
            if squeeze[i] > 0.0:  # wider than the bore: if its opposite point is inside the hole's solid too,
                wx, wy, wz = wx / wn, wy / wn, wz / wn  # it overlaps all round and is sampled round its circumference
                if self._peg_ring_point(i, cx - rs * wx, cy - rs * wy, cz - rs * wz) is not None:
                    self._peg_ring_samples(out, Wh, i, cx, cy, cz, rs, wx, wy, wz, bx, by, bz)
                    continue
            rho = math.hypot(X, Y)
            d = rho - R
            if d > _EPS and -H < Z <= -ch - d and d <= Z + H + under and d <= outer - rho:
                # in the wall, nearer it than the chamfer, the bottom or the block (_hole_sdf's first case, inline)
                nx, ny = -X / rho, -Y / rho
                out.append((r00 * X + r01 * Y + r02 * Z + tx, r10 * X + r11 * Y + r12 * Z + ty,
                            r20 * X + r21 * Y + r22 * Z + tz,
                            r00 * nx + r01 * ny, r10 * nx + r11 * ny, r20 * nx + r21 * ny,
                            d, self._keys_peg[i], wall, 1.0, 1.0))
                continue
            hit = self._hole_sdf(rho, Z)
            # The tip ring's extreme point also carries a tip face resting on the top face (a lens of
            # overlap near the rim, which the fixed face samples would miss); the bottom is sampled.
            if hit is None or hit[1] <= _EPS or (hit[0] in _HOLE_FACES and not (i == 0 and hit[0] == _TOP)):
                continue
            _emit_hole_hit(out, Wh, X, Y, Z, rho, hit, self._keys_peg[i], hole_names[hit[0]])

        # 2) hole vertex rings against the peg's chamfer and side.
        if abs(bz) > 1e-9:
            r_cut, cp, hole_squeeze = r / abs(bz), self.peg_chamfer, self._hole_squeeze
            for i, (zv, rv) in enumerate(self._hole_stations):
                t = (zv - pz) / bz
                if t < 0.0 or t > L:
                    continue
                cx, cy = px + t * bx, py + t * by
                n = math.hypot(cx, cy)
                if rv - n >= r_cut:
                    continue  # the edge is outside the peg's section at its height (an ellipse, r to r/|bz| wide)
                ux, uy = (cx / n, cy / n) if n > 1e-12 else fallback
                vx, vy = rv * ux, rv * uy
                if hole_squeeze[i] > 0.0 and self._hole_ring_point(-vx, -vy, zv, px, py, pz, bx, by, bz,
                                                                   -ux, -uy) is not None:
                    # narrower than the peg and inside it all round (its opposite point too): sampled round the edge
                    self._hole_ring_samples(out, Wh, i, ux, uy, zv, px, py, pz, bx, by, bz)
                    continue
                ax, ay, az = vx - px, vy - py, zv - pz
                s = ax * bx + ay * by + az * bz
                qx, qy, qz = ax - s * bx, ay - s * by, az - s * bz
                rho = math.sqrt(qx * qx + qy * qy + qz * qz)
                depth = r - rho
                if depth > _EPS and s - cp > depth and depth <= L - s:
                    sg, cr, cs = _SIDE, r, s  # in the peg's side, nearer it than its chamfer or ends (_peg_sdf, inline)
                else:
                    hit = self._peg_sdf(rho, s)
                    if hit is None or hit[0] in (_TIP, _PEG_TOP) or hit[1] <= _EPS:
                        continue
                    sg, depth, cr, cs = hit
                if rho > 1e-12:
                    ex, ey, ez = qx / rho, qy / rho, qz / rho
                else:
                    ex, ey, ez = ux, uy, 0.0
                # the closest peg surface point; the peg moves so that it reaches the vertex
                sx, sy, sz = px + cs * bx + cr * ex, py + cs * by + cr * ey, pz + cs * bz + cr * ez
                _emit(out, Wh, vx, vy, zv, (vx - sx) / depth, (vy - sy) / depth, (zv - sz) / depth, depth,
                      self._keys_hole[i], peg_names[sg])

        # 3) the tip face against the bottom, sampled around the tip rim.
        rt = self.r_tip
        lowest = pz - rt * math.sqrt(max(0.0, 1.0 - bz * bz))
        if not self.through and lowest < -H + 1e-3:
            e1x, e1y, e1z, e2x, e2y, e2z = M[0][0], M[1][0], M[2][0], M[0][1], M[1][1], M[2][1]
            scale, R, floor = self._face_scale, self.hole_radius, -H - 0.5 * self.top_face_width
            bottom, keys, append = hole_names[_BOTTOM], self._keys_face, out.append
            # the rim samples in world axes straight from the tip frame: world tip centre + rt (c e1 + s e2)
            Pw = (r00 * px + r01 * py + r02 * pz + tx, r10 * px + r11 * py + r12 * pz + ty,
                  r20 * px + r21 * py + r22 * pz + tz)
            E1 = (r00 * e1x + r01 * e1y + r02 * e1z, r10 * e1x + r11 * e1y + r12 * e1z,
                  r20 * e1x + r21 * e1y + r22 * e1z)
            E2 = (r00 * e2x + r01 * e2y + r02 * e2z, r10 * e2x + r11 * e2y + r12 * e2z,
                  r20 * e2x + r21 * e2y + r22 * e2z)
            for i, (c, s_) in enumerate(self._face_dirs):
                cr, sr = rt * c, rt * s_
                Z = pz + cr * e1z + sr * e2z
                if Z >= -H:
                    continue  # this rim point is above the bottom: no face contact there
                X, Y = px + cr * e1x + sr * e2x, py + cr * e1y + sr * e2y
                rho = math.hypot(X, Y)
                if rho < R and Z > floor:  # in the bore's footprint, nearer the bottom than the base
                    depth = -H - Z
                    if depth > _EPS:
                        append((Pw[0] + cr * E1[0] + sr * E2[0], Pw[1] + cr * E1[1] + sr * E2[1],
                                Pw[2] + cr * E1[2] + sr * E2[2], r02, r12, r22, depth, keys[i], bottom, scale, 1.0))
                    continue
                hit = self._hole_sdf(rho, Z)
                if hit is None or hit[0] not in (_BOTTOM, _BASE) or hit[1] <= _EPS:
                    continue
                _emit_hole_hit(out, Wh, X, Y, Z, rho, hit, self._keys_face[i], hole_names[hit[0]], scale)

        # 4) the press fit: the peg's side engaged in the bore wall, squeezed by its interference all round
        if self.interference > 0.0 and bz > 0.0:
            self._press_fit(out, Wh, px, py, pz, bx, by, bz)
        return out

    def _press_fit(self, out: list, Wh, px, py, pz, bx, by, bz) -> None:
        """PRESS_POINTS radial contacts round the bore at the middle of the engaged side, each carrying 1/n of
        the squeeze fit_stiffness · interference · engaged length (their depth: that force over k)."""
        cp, L, R = self.peg_chamfer, self.peg_length, self.hole_radius
        s_lo, s_hi = (-self.hole_depth - pz) / bz, (-self.hole_chamfer - pz) / bz  # the wall's span along the peg
        s_lo = cp if s_lo < cp else s_lo
        s_hi = L if s_hi > L else s_hi
        if s_hi <= s_lo:
            return
        sm = 0.5 * (s_lo + s_hi)
        cx, cy, cz = px + sm * bx, py + sm * by, pz + sm * bz
        if math.hypot(cx, cy) >= R:
            return  # the peg's axis is not inside the bore there
        depth = self.fit_stiffness * self.interference * (s_hi - s_lo) / (PRESS_POINTS * self.contact_stiffness)
        src = self._press_source
        for j, (c, s_) in enumerate(self._press_dirs):
            _emit(out, Wh, cx + R * c, cy + R * s_, cz, -c, -s_, 0.0, depth, self._keys_press[j], src)

    def _peg_ring_point(self, i: int, X: float, Y: float, Z: float) -> tuple | None:
        """A point of peg ring i (hole frame) inside the hole's solid, as `hits` takes a ring's extreme point:
        (hit, rho), or None."""
        rho = math.hypot(X, Y)
        hit = self._hole_sdf(rho, Z)
        if hit is None or hit[1] <= _EPS or (hit[0] in _HOLE_FACES and not (i == 0 and hit[0] == _TOP)):
            return None
        return hit, rho

    def _peg_ring_samples(self, out: list, Wh, i, cx, cy, cz, rs, wx, wy, wz, bx, by, bz) -> None:
        """Peg ring i (centre c, radius rs, in the plane normal to b; w its unit extreme direction) sampled at
        RING_POINTS points from w round b, each carrying 1/n of the stiffness."""
        vx, vy, vz = by * wz - bz * wy, bz * wx - bx * wz, bx * wy - by * wx  # b × w
        keys, scale = self._keys_peg_ring[i], self._ring_scale
        for j, (c, s_) in enumerate(self._ring_dirs):
            X, Y, Z = cx + rs * (c * wx + s_ * vx), cy + rs * (c * wy + s_ * vy), cz + rs * (c * wz + s_ * vz)
            found = self._peg_ring_point(i, X, Y, Z)
            if found is None:
                continue
            hit, rho = found
            _emit_hole_hit(out, Wh, X, Y, Z, rho, hit, keys[j], self._hole_sources[hit[0]], scale)

    def _hole_ring_point(self, vx, vy, zv, px, py, pz, bx, by, bz, ux, uy) -> tuple | None:
        """A point (vx, vy, zv) of a hole edge (hole frame) inside the peg: (feature, depth, normal x, y, z), or None
        (u: the direction to take when the point is on the peg axis)."""
        r, cp, L = self.peg_radius, self.peg_chamfer, self.peg_length
        ax, ay, az = vx - px, vy - py, zv - pz
        s = ax * bx + ay * by + az * bz
        qx, qy, qz = ax - s * bx, ay - s * by, az - s * bz
        rho = math.sqrt(qx * qx + qy * qy + qz * qz)
        depth = r - rho
        if depth > _EPS and s - cp > depth and depth <= L - s:
            sg, cr, cs = _SIDE, r, s
        else:
            hit = self._peg_sdf(rho, s)
            if hit is None or hit[0] in (_TIP, _PEG_TOP) or hit[1] <= _EPS:
                return None
            sg, depth, cr, cs = hit
        ex, ey, ez = (qx / rho, qy / rho, qz / rho) if rho > 1e-12 else (ux, uy, 0.0)
        sx, sy, sz = px + cs * bx + cr * ex, py + cs * by + cr * ey, pz + cs * bz + cr * ez
        return sg, depth, (vx - sx) / depth, (vy - sy) / depth, (zv - sz) / depth

    def _hole_ring_samples(self, out: list, Wh, i, ux, uy, zv, px, py, pz, bx, by, bz) -> None:
        """Hole edge i (radius rv at height zv) sampled at RING_POINTS points from u round the hole axis, each
        carrying 1/n of the stiffness."""
        rv = self._hole_stations[i][1]
        keys, scale = self._keys_hole_ring[i], self._ring_scale
        for j, (c, s_) in enumerate(self._ring_dirs):
            dx, dy = c * ux - s_ * uy, s_ * ux + c * uy
            vx, vy = rv * dx, rv * dy
            found = self._hole_ring_point(vx, vy, zv, px, py, pz, bx, by, bz, dx, dy)
            if found is None:
                continue
            sg, depth, nx, ny, nz = found
            _emit(out, Wh, vx, vy, zv, nx, ny, nz, depth, keys[j], self._peg_sources[sg], scale)


def _emit(out: list, Wh, x, y, z, nx, ny, nz, depth, key, source, scale=1.0) -> None:
    """Append a hit given in the hole frame, moved into world axes by Wh (T_world_hole as nested lists).

    A module function, not a closure in `hits`: a closure would turn hits' hot locals into cell variables."""
    (r00, r01, r02, tx), (r10, r11, r12, ty), (r20, r21, r22, tz) = Wh[0], Wh[1], Wh[2]
    out.append((r00 * x + r01 * y + r02 * z + tx, r10 * x + r11 * y + r12 * z + ty,
                r20 * x + r21 * y + r22 * z + tz,
                r00 * nx + r01 * ny + r02 * nz, r10 * nx + r11 * ny + r12 * nz, r20 * nx + r21 * ny + r22 * nz,
                depth, key, source, scale, 1.0))


def _emit_hole_hit(out: list, Wh, X, Y, Z, rho, hit, key, source, scale=1.0) -> None:
    """A point (X, Y, Z) of the peg inside the hole's solid, pushed out to the surface point `hit`
    (_hole_sdf's) found: the normal points from the point to it, in the meridian plane (x when on the axis)."""
    _, depth, qr, qz = hit
    dr = (qr - rho) / depth
    ex, ey = (X / rho, Y / rho) if rho > 1e-12 else (1.0, 0.0)
    _emit(out, Wh, X, Y, Z, dr * ex, dr * ey, (qz - Z) / depth, depth, key, source, scale)


def _segments(vertices: list[tuple[float, float]]) -> list[tuple[float, float, float, float, float]]:
    out = []
    for (ax, ay), (bx, by) in zip(vertices[:-1], vertices[1:]):
        dx, dy = bx - ax, by - ay
        n2 = dx * dx + dy * dy
        out.append((ax, ay, dx, dy, 1.0 / n2 if n2 > 0.0 else 0.0))  # a zero-length segment acts as a point
    return out


def _nearest(segments, x: float, y: float) -> tuple[int, float, float, float]:
    """The nearest of the 2D segments to (x, y): (index, distance, closest x, closest y)."""
    best_i, best_d2, best_x, best_y = -1, math.inf, 0.0, 0.0
    i = 0
    for ax, ay, dx, dy, inv in segments:
        t = ((x - ax) * dx + (y - ay) * dy) * inv
        t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
        qx, qy = ax + t * dx, ay + t * dy
        ex, ey = x - qx, y - qy
        d2 = ex * ex + ey * ey
        if d2 < best_d2:
            best_i, best_d2, best_x, best_y = i, d2, qx, qy
        i += 1
    return best_i, math.sqrt(best_d2), best_x, best_y
