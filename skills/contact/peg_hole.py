"""The analytic model of a coaxial peg in a chamfered blind bore.

Both parts are solids of revolution, so every contact lies in the meridian plane through the
direction in which the peg is displaced. The peg profile (tip face, 45° chamfer, cylinder, top)
and the hole profile (bottom, bore wall, 45° chamfer, top face) are polylines in that plane.
Between profile vertices the penetration is convex along the axis, so the deepest points are
at the vertices: each peg vertex ring is tested against the hole profile and each hole vertex
ring against the peg profile (the vertex of one against the surface of the other, as a mesh
collision would). Flat faces (peg tip on the bottom or on the top face) are sampled at
`face_points` points around the tip rim, each carrying 1/n of the stiffness, so a flat seat has
a rotational stiffness. The peg cross-section is taken exactly (the ring's extreme point in the
displacement direction), which keeps the result exact for tilts well below a radian.

Frames: the peg frame sits at the centre of the tip face with z along the axis, out of the tip
(the insertion direction); the hole frame sits at the centre of the mouth (the top face plane)
with z along the axis, out of the hole. `peg_z_out_of_tip=False` / `hole_z_out_of_hole=False`
take frames whose z points the other way.
"""
from __future__ import annotations

import math

import numpy as np

from skills.world import WorldModel

from .exceptions import ContactError
from .frames import FLIP_Z, frame_in_part, invert
from .raw import RawContact

_EPS = 1e-12
_BOTTOM, _WALL, _CHAMFER, _TOP = 0, 1, 2, 3          # hole profile segments
_TIP, _PEG_CHAMFER, _SIDE, _PEG_TOP = 0, 1, 2, 3     # peg profile segments
_HOLE_NAMES = ("bottom", "wall", "chamfer", "top_face")
_PEG_NAMES = ("tip_face", "peg_chamfer", "peg_side", "peg_top")


def _segment_distance(P: np.ndarray, A: np.ndarray, B: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Distances (m, s) from points P (m, 2) to segments A->B (s, 2), and the closest points (m, s, 2)."""
    AB = B - A
    t = np.einsum("msk,sk->ms", P[:, None, :] - A[None], AB) / np.einsum("sk,sk->s", AB, AB)
    np.clip(t, 0.0, 1.0, out=t)
    Q = A[None] + t[..., None] * AB[None]
    return np.linalg.norm(P[:, None, :] - Q, axis=2), Q


class PegInHole:
    """A coaxial peg/hole pair, described by two frames and the pair's dimensions (SI units)."""

    kind = "peg_in_hole"

    def __init__(self, peg_part: str, peg_frame: str, hole_part: str, hole_frame: str, *,
                 peg_radius: float, hole_radius: float, hole_depth: float,
                 peg_chamfer: float = 0.0, hole_chamfer: float = 0.0, peg_length: float | None = None,
                 peg_z_out_of_tip: bool = True, hole_z_out_of_hole: bool = True,
                 face_points: int = 8, top_face_width: float = 1.0, name: str | None = None) -> None:
        self.name = name or f"{peg_part}_in_{hole_part}"
        checks = {"peg_radius": peg_radius, "hole_radius": hole_radius, "hole_depth": hole_depth}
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
        self._build_profiles(face_points, top_face_width)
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
        # (rho, z) in the hole frame: bottom, wall, chamfer, top face.
        hv = np.array([[0.0, -H], [R, -H], [R, -ch], [R + ch, 0.0], [R + ch + top_face_width, 0.0]])
        self._hA, self._hB = hv[:-1].copy(), hv[1:].copy()
        # (rho', s) in the peg frame, s from the tip into the peg: tip face, chamfer, side, top.
        pv = np.array([[0.0, 0.0], [r - cp, 0.0], [r, cp], [r, L], [0.0, L]])
        self._pA, self._pB = pv[:-1].copy(), pv[1:].copy()
        if cp > 0:
            self._peg_s, self._peg_r = np.array([0.0, cp, L]), np.array([r - cp, r, r])
        else:
            self._peg_s, self._peg_r = np.array([0.0, L]), np.array([r, r])
        if ch > 0:
            self._hole_z, self._hole_r = np.array([-H, -ch, 0.0]), np.array([R, R, R + ch])
        else:
            self._hole_z, self._hole_r = np.array([-H, 0.0]), np.array([R, R])
        phi = np.arange(face_points) * (2 * math.pi / face_points)
        self._face_cos, self._face_sin = np.cos(phi), np.sin(phi)
        self._face_scale = 1.0 / face_points

    def bind(self, world: WorldModel) -> None:
        """Resolve the two frames against the world model."""
        for part in (self.peg_part, self.hole_part):
            try:
                world.part(part)
            except KeyError as exc:
                raise ContactError(f"{self.name}: no part named '{part}' in the world") from exc
        Tp = frame_in_part(world, self.peg_part, self.peg_frame, f"{self.name}.peg_frame")
        Th = frame_in_part(world, self.hole_part, self.hole_frame, f"{self.name}.hole_frame")
        self.T_peg_part_frame = Tp @ FLIP_Z if self._flip_peg else Tp
        self.T_hole_part_frame = Th @ FLIP_Z if self._flip_hole else Th

    # --- geometry -----------------------------------------------------------------------------
    def peg_in_hole_frame(self, T_world_peg_part: np.ndarray, T_world_hole_part: np.ndarray) -> np.ndarray:
        """The peg frame (z out of the tip) in the hole frame (z out of the hole), 4x4."""
        if self.T_peg_part_frame is None or self.T_hole_part_frame is None:
            raise ContactError(f"{self.name}: bind(world) was not called")
        return invert(T_world_hole_part @ self.T_hole_part_frame) @ (T_world_peg_part @ self.T_peg_part_frame)

    def insertion_depth(self, T_world_peg_part: np.ndarray, T_world_hole_part: np.ndarray) -> float:
        """How far the peg tip is below the mouth plane, along the hole axis (m; negative above it)."""
        return float(-self.peg_in_hole_frame(T_world_peg_part, T_world_hole_part)[2, 3])

    def _inside_hole(self, rho: np.ndarray, z: np.ndarray) -> np.ndarray:
        R, H, ch = self.hole_radius, self.hole_depth, self.hole_chamfer
        free_radius = np.where(z <= -ch, R, R + (z + ch))
        return (z < 0.0) & ((z < -H) | (rho > free_radius))

    def _inside_peg(self, rho: np.ndarray, s: np.ndarray) -> np.ndarray:
        radius = np.where(s < self.peg_chamfer, self.r_tip + s, self.peg_radius)
        return (s > 0.0) & (s < self.peg_length) & (rho < radius)

    @staticmethod
    def _directions(C: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Unit horizontal directions from the hole axis to points C (k, 3); ties take the tilt direction."""
        n = np.hypot(C[:, 0], C[:, 1])
        u = np.zeros((len(C), 3))
        ok = n > 1e-12
        u[ok, 0], u[ok, 1] = C[ok, 0] / n[ok], C[ok, 1] / n[ok]
        if not ok.all():
            tb = math.hypot(b[0], b[1])
            u[~ok, 0], u[~ok, 1] = ((-b[0] / tb, -b[1] / tb) if tb > 1e-12 else (1.0, 0.0))
        return u

    def _peg_points_in_hole(self, X: np.ndarray, horizontal: bool):
        """Peg points X (k, 3, hole frame) inside the hole solid: (index, depth, normal, segment)."""
        rho = np.hypot(X[:, 0], X[:, 1])
        inside = self._inside_hole(rho, X[:, 2])
        if not inside.any():
            return []
        idx = np.nonzero(inside)[0]
        P = np.stack([rho[idx], X[idx, 2]], axis=1)
        d, Q = _segment_distance(P, self._hA, self._hB)
        seg = np.argmin(d, axis=1)
        out = []
        for j, i in enumerate(idx):
            sg = int(seg[j])
            if (sg in (_BOTTOM, _TOP)) != horizontal:
                continue
            depth = float(d[j, sg])
            if depth <= _EPS:
                continue
            q = Q[j, sg]
            er = X[i, :2] / rho[i] if rho[i] > 1e-12 else np.array([1.0, 0.0])
            dr, dz = q[0] - P[j, 0], q[1] - P[j, 1]
            normal = np.array([dr * er[0], dr * er[1], dz]) / depth
            out.append((int(i), depth, normal, sg))
        return out

    def contacts(self, T_world_peg_part: np.ndarray, T_world_hole_part: np.ndarray) -> list[RawContact]:
        """Penetrations of the pair; normals push the PEG out, in world axes."""
        T_hole = T_world_hole_part @ self.T_hole_part_frame
        Rwh, pwh = T_hole[:3, :3], T_hole[:3, 3]
        T = invert(T_hole) @ (T_world_peg_part @ self.T_peg_part_frame)
        p0, Rhp = T[:3, 3], T[:3, :3]
        b = -Rhp[:, 2]  # from the tip into the peg body
        out: list[RawContact] = []

        def emit(x: np.ndarray, n: np.ndarray, depth: float, key: tuple, feature: str, scale: float = 1.0) -> None:
            out.append(RawContact(point=Rwh @ x + pwh, normal=Rwh @ n, depth=depth, key=(self.name, *key),
                                  source=f"{self.kind}:{self.name}/{feature}", scale=scale))

        # Early out: the whole peg is above the mouth plane.
        reach = self.peg_radius
        if p0[2] - reach > 0.0 and p0[2] + self.peg_length * b[2] - reach > 0.0:
            return out

        # 1) peg vertex rings against the hole's wall and chamfer.
        C = p0[None, :] + self._peg_s[:, None] * b[None, :]
        u = self._directions(C, b)
        w = u - (u @ b)[:, None] * b[None, :]
        w /= np.linalg.norm(w, axis=1)[:, None]
        X = C + self._peg_r[:, None] * w
        for i, depth, n, sg in self._peg_points_in_hole(X, horizontal=False):
            emit(X[i], n, depth, ("peg_vertex", i), _HOLE_NAMES[sg])

        # 2) hole vertex rings against the peg's chamfer and side.
        if abs(b[2]) > 1e-9:
            t = (self._hole_z - p0[2]) / b[2]
            ok = (t >= 0.0) & (t <= self.peg_length)
            if ok.any():
                Cv = p0[None, :] + t[ok, None] * b[None, :]
                uv = self._directions(Cv, b)
                V = uv * self._hole_r[ok, None]
                V[:, 2] = self._hole_z[ok]
                rel = V - p0[None, :]
                s = rel @ b
                radial = rel - s[:, None] * b[None, :]
                rho = np.linalg.norm(radial, axis=1)
                inside = self._inside_peg(rho, s)
                if inside.any():
                    P = np.stack([rho, s], axis=1)
                    d, Q = _segment_distance(P, self._pA, self._pB)
                    seg = np.argmin(d, axis=1)
                    vid = np.nonzero(ok)[0]
                    for j in np.nonzero(inside)[0]:
                        sg = int(seg[j])
                        if sg in (_TIP, _PEG_TOP) or d[j, sg] <= _EPS:
                            continue
                        er = radial[j] / rho[j] if rho[j] > 1e-12 else w[0]
                        q3 = p0 + Q[j, sg, 1] * b + Q[j, sg, 0] * er
                        n = (V[j] - q3) / d[j, sg]
                        emit(V[j], n, float(d[j, sg]), ("hole_vertex", int(vid[j])), _PEG_NAMES[sg])

        # 3) the tip face against the bottom or the top face, sampled around the tip rim.
        lowest = p0[2] - self.r_tip * math.sqrt(max(0.0, 1.0 - b[2] * b[2]))
        near_bottom = lowest < -self.hole_depth + 1e-3
        near_top = lowest < 1e-3 and math.hypot(p0[0], p0[1]) + self.r_tip > self.r_outer - 1e-3
        if near_bottom or near_top:
            F = (p0[None, :] + self.r_tip * (self._face_cos[:, None] * Rhp[:, 0][None, :]
                                             + self._face_sin[:, None] * Rhp[:, 1][None, :]))
            for i, depth, n, sg in self._peg_points_in_hole(F, horizontal=True):
                emit(F[i], n, depth, ("face", i), _HOLE_NAMES[sg], self._face_scale)
        return out
