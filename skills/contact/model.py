"""The contact model the simulator calls every control step.

Geometry comes from the analytic pair models (PegInHole, ScrewThread) for the pairs they
describe and from FCL on the part meshes for everything else. The force law is the same for
all: a penalty normal force F_n = max(0, k δ + c δ̇) and Coulomb friction through a tangential
spring-damper anchor per contact that sticks while |F_t| < μ F_n and slips (the anchor is
dragged along) at μ F_n. Every part but the held one is static.

PegInHole pairs go through the compiled kernel (`_peg_hole_kernel.c`: their geometry and the force law,
one call per pair and step) when it is built and current, see `compiled.py`; `compiled=False` keeps
the pure-Python path, the reference the kernel is tested against.
"""
from __future__ import annotations

import math
import weakref
from collections.abc import Sequence

import numpy as np

from skills.world import WorldModel

from . import compiled as _compiled
from .exceptions import ContactError
from .mesh import MeshBody, mesh_contacts
from .params import ContactParams, PairCoefficients
from .peg_hole import PRESS_POINTS, PegInHole
from .raw import RawContact
from .result import CompiledRecords, ContactResult


class ContactModel:
    """Contact wrench on the held part against every other part of the world."""

    def __init__(self, world: WorldModel, params: ContactParams | None = None, pairs: Sequence = (),
                 *, load_meshes: bool = True, mesh_margin: float = 1e-3, compiled: bool | None = None) -> None:
        """`compiled`: step PegInHole pairs through the C kernel; None: when it is available (required under
        ARBENCH_STRICT), True: required (a ContactError says why it is not), False: the pure-Python path."""
        self.world = world
        self.params = params or ContactParams()
        self.pairs = list(pairs)
        self.mesh_margin = mesh_margin
        self._materials = {p.name: p.material for p in world.parts}
        self._poses = {p.name: np.array(p.pose.matrix(), dtype=float) for p in world.parts}  # C order, float64
        self._bodies: dict[str, MeshBody] = {}
        if load_meshes:
            for part in world.parts:
                body = MeshBody.load(part.name, world.mesh_path(part))
                body.set_pose(self._poses[part.name])
                self._bodies[part.name] = body
        names = {p.name for p in self.pairs}
        if len(names) != len(self.pairs):
            raise ContactError("pair names must be unique")
        for pair in self.pairs:
            pair.bind(world)
        self.compiled = _compiled.use_compiled(compiled)  # True: PegInHole pairs are stepped by the C kernel
        # per compiled pair: (kernel, its two record buffers as arrays, its sources by index); the kernels hold
        # this model's friction anchors of those pairs, so they are per model, not per pair object
        self._kernels: dict[str, tuple] = {}
        if self.compiled:
            mod = _compiled.module()
            for pair in self.pairs:
                if type(pair) is PegInHole:  # a subclass may change hits(): it keeps the Python path
                    kernel = mod.PegHoleKernel(**pair.kernel_args())
                    buffers = np.asarray(kernel)
                    self._kernels[pair.name] = (kernel, (buffers[0], buffers[1]), pair.kernel_sources())
        self.compiled_pairs: tuple[str, ...] = tuple(self._kernels)  # names of the pairs the kernel steps
        # weak references to the last two results whose records are in kernel buffers (see step)
        self._older: weakref.ref | None = None
        self._newer: weakref.ref | None = None
        self._coeffs: dict[tuple[str, str], PairCoefficients] = {}
        self.held: str | None = None
        self.broadphase_slab = 0.005  # m: how far the held part moves before its mesh neighbours are re-found
        self._broadphase: tuple | None = None
        self._pair_cache: tuple | None = None  # (held part, its pairs), see _held_pairs
        self._anchors: dict[tuple, tuple[float, float, float]] = {}  # stick-spring stretch per contact key

    # --- state --------------------------------------------------------------------------------
    def set_held(self, part: str | None) -> None:
        """The part that moves with the gripper (None: nothing held). Resets the friction state.

        A part let go stays where it was last stepped, as an obstacle for the next one; a screw let go
        and grasped again (a ratchet) keeps its thread state: it has not moved in its thread.
        """
        if part is not None and part not in self._poses:
            raise ContactError(f"set_held: no part named '{part}' in the world")
        if self.held is not None and self.held in self._bodies:
            self._bodies[self.held].set_pose(self._poses[self.held])
        self.held = part
        self._broadphase = None
        self._reset_friction()
        if part is not None:
            self._held_pairs(part)  # the pair rows and the kernels' force law, now rather than in the first step

    def _reset_friction(self) -> None:
        self._anchors.clear()
        for kernel, _, _ in self._kernels.values():
            kernel.reset()

    def set_part_pose(self, part: str, T_world_part: np.ndarray) -> None:
        """Move a part that is not held (e.g. where the gripper released it)."""
        if part not in self._poses:
            raise ContactError(f"set_part_pose: no part named '{part}' in the world")
        T = np.array(T_world_part, dtype=float)
        if T.shape != (4, 4):
            raise ContactError(f"set_part_pose: T_world_part must be a 4x4 transform (got shape {T.shape})")
        self._poses[part] = T
        if part in self._bodies:
            self._bodies[part].set_pose(self._poses[part])
        self._broadphase = None
        for pair in self.pairs:  # a part placed anew starts its thread afresh
            if hasattr(pair, "reset") and part in (getattr(pair, "peg_part", None), getattr(pair, "hole_part", None)):
                pair.reset()

    def part_pose(self, part: str) -> np.ndarray:
        return self._poses[part].copy()

    def reset(self) -> None:
        """Forget the friction anchors (every contact starts unstretched) and the pairs' state (thread turns)."""
        self._reset_friction()
        for pair in self.pairs:
            if hasattr(pair, "reset"):
                pair.reset()

    def coefficients(self, a: str, b: str) -> PairCoefficients:
        key = (a, b) if a <= b else (b, a)
        if key not in self._coeffs:
            self._coeffs[key] = self.params.resolve(self._materials.get(a), self._materials.get(b))
        return self._coeffs[key]

    # --- geometry -----------------------------------------------------------------------------
    def raw_contacts(self, T_world_held: np.ndarray) -> list[tuple[RawContact, str]]:
        """Penetrations of the held part at this pose, each with the name of the other part."""
        if self.held is None:
            return []
        held = self.held
        T_held = self._poses[held] = np.array(T_world_held, dtype=float)
        found: list[tuple[RawContact, str]] = []
        analytic: set[str] = set()
        for pair in self.pairs:
            if pair.peg_part == held:
                other, sign = pair.hole_part, 1.0
                cs = pair.contacts(T_world_held, self._poses[other])
            elif pair.hole_part == held:
                other, sign = pair.peg_part, -1.0
                cs = pair.contacts(self._poses[other], T_world_held)
            else:
                continue
            analytic.add(other)
            for c in cs:
                if sign < 0:
                    c.normal = (-c.normal[0], -c.normal[1], -c.normal[2])
                found.append((c, other))
        body = self._bodies.get(held)
        if body is not None:
            body.set_pose(T_held, lazy=True, copy=False)
            box = body.world_box()
            for name in self._mesh_candidates(held, body, analytic):
                other_body = self._bodies[name]
                if other_body.overlaps(box, self.mesh_margin):
                    found.extend((c, name) for c in mesh_contacts(body, other_body, self.params.max_contacts,
                                                                self.params.max_mesh_penetration))
        return found

    def _mesh_candidates(self, held: str, body: MeshBody, skip) -> list[str]:
        """Parts whose boxes come near the held part wherever it turns, re-found once it moves a slab away.

        The test box is the bounding sphere's box grown by the slab, around the centre where the list was
        made: the held part's box stays inside it, at any orientation, while its centre stays within the slab.
        """
        (a, b, c), (cx, cy, cz) = body._rows[:3], body._center
        x, y, z = (a[0] * cx + a[1] * cy + a[2] * cz + a[3], b[0] * cx + b[1] * cy + b[2] * cz + b[3],
                   c[0] * cx + c[1] * cy + c[2] * cz + c[3])
        cached, slab = self._broadphase, self.broadphase_slab
        if cached is not None and cached[0] == held:
            x0, y0, z0 = cached[1]
            if abs(x - x0) <= slab and abs(y - y0) <= slab and abs(z - z0) <= slab:
                return cached[2]
        h = body.radius + slab
        grown = ([x - h, y - h, z - h], [x + h, y + h, z + h])
        names = _near(self._bodies, held, skip, grown, self.mesh_margin)
        self._broadphase = (held, (x, y, z), names)
        return names

    # --- force law ----------------------------------------------------------------------------
    def _held_pairs(self, held: str) -> tuple:
        """The held part's pairs: (rows, the other parts), a row per pair in order, cached per held part.

        A row is (kernel step, other part, peg held, kernel, record buffers, sources) for a pair the kernel
        steps (configured here with the held part's role and coefficients), else (None, other part,
        coefficients, hits, press-fit coefficients or None) with hits(T_held, T_other) giving the Python path's
        flat tuples.
        """
        cached = self._pair_cache
        if cached is None or cached[0] != held:
            rows = []
            for pair in self.pairs:
                if held not in (pair.peg_part, pair.hole_part):
                    continue
                peg_held = pair.peg_part == held
                other = pair.hole_part if peg_held else pair.peg_part
                k = self.coefficients(held, other)
                if hasattr(pair, "contact_stiffness"):  # a press fit's or a clamp's contact depth is its force over k
                    pair.contact_stiffness = k.stiffness
                compiled = self._kernels.get(pair.name)
                if compiled is not None:
                    kernel, buffers, sources = compiled
                    kernel.configure(peg_held, k.stiffness, k.damping, k.mu, k.tangential_stiffness,
                                     k.tangential_damping)
                    rows.append((kernel.step, other, peg_held, kernel, buffers, sources))
                else:
                    hits = pair.hits if hasattr(pair, "hits") else _raw_hits(pair)
                    press = _press_coefficients(k) if getattr(pair, "interference", 0.0) > 0.0 else None
                    if getattr(pair, "clamps", False):
                        press = ("clamp", _clamp_coefficients(k))
                    rows.append((None, other, k, hits if peg_held else _held_hole(hits), press))
            cached = self._pair_cache = (held, (rows, [row[1] for row in rows]))
        return cached[1]

    def step(self, T_world_held: np.ndarray, twist_world, dt: float) -> ContactResult:
        """The contact wrench on the held part at pose T_world_held moving with twist (v, ω) over dt.

        The wrench is about the held part's origin, in world axes; v is the velocity of that origin.
        """
        if self.held is None:
            self._anchors.clear()
            for kernel, _, _ in self._kernels.values():
                kernel.reset()
            return ContactResult(wrench=np.zeros(6))
        T = np.array(T_world_held, dtype=float)
        if T.shape != (4, 4):
            raise ContactError(f"step: T_world_held must be a 4x4 transform (got shape {T.shape})")
        tw = twist_world.tolist() if isinstance(twist_world, np.ndarray) else [float(c) for c in twist_world]
        if len(tw) != 6:
            raise ContactError(f"step: twist_world must have 6 entries (v, ω), got {len(tw)}")
        if not self.compiled:
            return self._step_python(T, tw, dt)
        held = self.held
        poses = self._poses
        poses[held] = T
        # A kernel writes its records into one of its two buffers, in turn; the result of two steps ago reads
        # the buffer this step overwrites, so it copies its records out first if anyone still holds it.
        older = self._older
        if older is not None:
            res = older()
            if res is not None:
                res._detach()
        self._older, self._newer = self._newer, None
        pc = self._pair_cache
        rows, analytic = pc[1] if pc is not None and pc[0] == held else self._held_pairs(held)
        w = np.zeros(6)  # the kernels add their pairs' wrenches into it
        records: list = []
        rowsT = T.tolist()
        batches = []  # what the kernel does not cover (ScrewThread pairs, meshes): the Python force law
        for row in rows:
            kstep = row[0]
            if kstep is not None:
                _, other, peg_held, kernel, buffers, sources = row
                n = kstep(T, poses[other], tw, dt, w) if peg_held else kstep(poses[other], T, tw, dt, w)
                if n:
                    records.append(CompiledRecords(buffers[kernel.buffer_index], n, sources))
            else:
                hs = row[3](T, poses[row[1]])
                if hs:
                    _pair_batches(batches, hs, row[2], row[4])
        batches += self._mesh_batches(held, T, rowsT, analytic)
        anchors: dict = {}
        if batches:
            w += _force_law(batches, tw, rowsT, dt, self._anchors, anchors, records)
        self._anchors = anchors  # contacts that ended this step forget their anchors
        res = ContactResult(wrench=w, records=records)
        if records:
            self._newer = weakref.ref(res)
        return res

    def _mesh_batches(self, held: str, T: np.ndarray, rowsT: list, analytic) -> list[tuple]:
        """(hits, coefficients, keys unique = False) per part whose mesh the held part's touches (FCL) at T;
        rowsT is T as nested lists, `analytic` the parts its pair models already cover."""
        body = self._bodies.get(held)
        if body is None:
            return []
        body.T, body._rows, body._synced = T, rowsT, False  # the lazy set_pose: FCL only syncs on a query
        names = self._mesh_candidates(held, body, analytic)
        if not names:
            return []
        box = body.world_box()
        batches = []
        for name in names:
            other_body = self._bodies[name]
            if other_body.overlaps(box, self.mesh_margin):
                raws = mesh_contacts(body, other_body, self.params.max_contacts, self.params.max_mesh_penetration)
                if raws:  # two patches may round to the same key: the second then reads the first's anchor
                    batches.append(([_hit(c) for c in raws], self.coefficients(held, name), False))
        return batches

    def _step_python(self, T: np.ndarray, tw: list[float], dt: float) -> ContactResult:
        """The pure-Python step: the reference the compiled kernel is tested against."""
        held = self.held
        poses = self._poses
        poses[held] = T
        # the geometry: (hits, coefficients, keys unique) per other part, normals pushing the held part out
        batches = []
        pc = self._pair_cache
        rows, analytic = pc[1] if pc is not None and pc[0] == held else self._held_pairs(held)
        for row in rows:
            hs = row[3](T, poses[row[1]])
            if hs:
                _pair_batches(batches, hs, row[2], row[4])
        rowsT = T.tolist()
        batches += self._mesh_batches(held, T, rowsT, analytic)
        if not batches:
            self._anchors = {}
            return ContactResult(wrench=np.zeros(6))
        records: list = []
        anchors: dict = {}
        wrench = _force_law(batches, tw, rowsT, dt, self._anchors, anchors, records)
        self._anchors = anchors  # contacts that ended this step forget their anchors
        return ContactResult(wrench=np.array(wrench), records=records)


def _force_law(batches, tw, rows, dt: float, old: dict, anchors: dict, records: list) -> tuple[float, ...]:
    """The penalty normal force and the Coulomb friction of each hit of `batches`, and their wrench about the
    held part's origin (rows: T_world_held as nested lists), world axes.

    batches: (hits, coefficients, keys unique) each; old: the last step's anchors by contact key; this step's
    go into `anchors`; each contact appends its record (hit, normal force, friction xyz, sliding) to `records`.
    The compiled kernel (_peg_hole_kernel.c, force_law) is this loop in C.
    """
    ox, oy, oz = rows[0][3], rows[1][3], rows[2][3]
    vx, vy, vz, wx, wy, wz = tw
    fx = fy = fz = tx = ty = tz = 0.0
    record = records.append
    sqrt = math.sqrt
    for hs, k, unique in batches:
        K, C, mu = k.stiffness, k.damping, k.mu
        KT, CT = k.tangential_stiffness, k.tangential_damping
        prior = old.get if unique else _prior(anchors, old)
        for h in hs:
            px, py, pz, nx, ny, nz, depth, key, _, scale, mu_scale = h
            rx, ry, rz = px - ox, py - oy, pz - oz
            # velocity of the held part's material point at the contact
            ux, uy, uz = vx + wy * rz - wz * ry, vy + wz * rx - wx * rz, vz + wx * ry - wy * rx
            vn = ux * nx + uy * ny + uz * nz
            fn = scale * (K * depth - C * vn)
            if fn <= 0.0:
                record((h, 0.0, 0.0, 0.0, 0.0, False))
                continue
            ux, uy, uz = ux - vn * nx, uy - vn * ny, uz - vn * nz  # tangential velocity
            d = prior(key)
            if d is None:
                dx, dy, dz = ux * dt, uy * dt, uz * dt
            else:
                ax, ay, az = d
                dn = ax * nx + ay * ny + az * nz  # keep the anchor in the current tangent plane
                dx, dy, dz = ax - dn * nx + ux * dt, ay - dn * ny + uy * dt, az - dn * nz + uz * dt
            kt, ct = scale * KT, scale * CT
            gx, gy, gz = -kt * dx - ct * ux, -kt * dy - ct * uy, -kt * dz - ct * uz
            limit = mu * mu_scale * fn
            mag = sqrt(gx * gx + gy * gy + gz * gz)
            sliding = mag > limit
            if sliding:
                f = limit / mag
                gx, gy, gz = gx * f, gy * f, gz * f
                dx, dy, dz = -gx / kt, -gy / kt, -gz / kt  # the anchor is dragged along
            anchors[key] = (dx, dy, dz)
            Fx, Fy, Fz = fn * nx + gx, fn * ny + gy, fn * nz + gz
            fx, fy, fz = fx + Fx, fy + Fy, fz + Fz
            tx, ty, tz = tx + ry * Fz - rz * Fy, ty + rz * Fx - rx * Fz, tz + rx * Fy - ry * Fx
            record((h, fn, gx, gy, gz, sliding))
    return fx, fy, fz, tx, ty, tz


def _press_coefficients(k: PairCoefficients) -> PairCoefficients:
    """A press fit's contacts: the pair's coefficients without the tangential damper. With it, a press contact still
    sliding while its squeeze is small (the damper's share of the friction demand) would stop the peg shallower than
    one that sticks, so the depth reached would not fall monotonically with the interference (the kernel does the
    same, by source)."""
    return PairCoefficients(k.stiffness, k.damping, k.mu, k.tangential_stiffness, 0.0)


CLAMP_KEYS = (("clamp_seat",), ("clamp_flank",))  # a ScrewThread's clamp contacts, by their key's second entry


def _clamp_coefficients(k: PairCoefficients) -> PairCoefficients:
    """A screw joint's clamp contacts: their normal force is the clamp (a state of the turn, not a penetration), so no
    normal or tangential damper; their `scale` carries the force, so their stick springs stiffen with it."""
    return PairCoefficients(k.stiffness, 0.0, k.mu, k.tangential_stiffness, 0.0)


def _pair_batches(batches: list, hs: list, k: PairCoefficients, press) -> None:
    """A pair's hits as force-law batches: its press-fit contacts (the last PRESS_POINTS, see PegInHole.hits), or a
    thread's clamp contacts (press = ("clamp", coefficients)), with their own coefficients."""
    if type(press) is tuple:
        clamp = [h for h in hs if h[7][1:2] in CLAMP_KEYS]
        if clamp:
            batches.append(([h for h in hs if h[7][1:2] not in CLAMP_KEYS], k, True))
            batches.append((clamp, press[1], True))
        else:
            batches.append((hs, k, True))
    elif press is not None and hs[-1][7][1] == "press":
        batches.append((hs[:-PRESS_POINTS], k, True))
        batches.append((hs[-PRESS_POINTS:], press, True))
    else:
        batches.append((hs, k, True))


def _near(bodies: dict, held: str, skip, box, margin: float) -> list[str]:
    """Names of the bodies but `held` and `skip` whose boxes come within `margin` of `box`.

    Out of line: a comprehension in _mesh_candidates would make its hot locals cell variables."""
    return [n for n, other in bodies.items() if n != held and n not in skip and other.overlaps(box, margin)]


def _prior(anchors: dict, old: dict):
    """The anchor lookup for a batch whose keys may repeat: this step's anchor first, then the last step's."""
    def prior(key):
        return anchors.get(key) or old.get(key)
    return prior


def _held_hole(hits):
    """`hits` for a pair whose hole is held: the peg is the other part, and the normals push the hole out."""
    def held_hits(T_hole: np.ndarray, T_peg: np.ndarray) -> list[tuple]:
        return [(h[0], h[1], h[2], -h[3], -h[4], -h[5], *h[6:]) for h in hits(T_peg, T_hole)]
    return held_hits


def _hit(c: RawContact) -> tuple:
    """A RawContact as the flat tuple of PegInHole.hits."""
    return (*c.point, *c.normal, c.depth, c.key, c.source, c.scale, c.mu_scale)


def _raw_hits(pair):
    """`hits` for a pair model that only has `contacts` (RawContact lists), e.g. ScrewThread."""
    return lambda T_peg, T_hole: [_hit(c) for c in pair.contacts(T_peg, T_hole)]
