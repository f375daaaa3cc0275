"""The compiled PegInHole kernel (skills/contact/_peg_hole_kernel.c) against the pure-Python path it mirrors.

The same randomized pose and twist sequences (fixed seeds) go through a ContactModel with compiled=False (the
reference: PegInHole.hits and the Python force law) and one with compiled=True; wrenches, contacts and the
friction anchors must agree to ~1e-9 relative at every step. The sequences cover free space, the mouth
chamfer, the top face, the tilted two-point wall, the seated bottom face, a through hole on a held plate,
a mesh contact in the same step, stick then slip, and contacts that vanish for a step and come back (the
anchor is forgotten). Also: the stale-build fallback, input checks, and that the cell uses the kernel.
"""
from __future__ import annotations

import gc
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh

from skills.contact import ContactError, ContactModel, ContactParams, PegInHole, ScrewThread
from skills.contact import compiled
from skills.contact import testbed as tb
from skills.world import FramedPose, WorldModel, WorldPart

from ..conftest import strict
from .conftest import AWAY

RTOL = 1e-9
STRICT = strict()  # read once, before any test's monkeypatch removes ARBENCH_STRICT


def skip_without_kernel() -> None:
    """Skip a test that needs the built kernel, or fail it under ARBENCH_STRICT (where it must be built)."""
    if compiled.module() is None:
        if STRICT:
            pytest.fail(f"ARBENCH_STRICT is set but {compiled.unavailable_reason()}", pytrace=False)
        pytest.skip(str(compiled.unavailable_reason()))

needs_kernel = pytest.mark.skipif(compiled.module() is None and not STRICT,
                                  reason=f"compiled kernel unavailable: {compiled.unavailable_reason()}")


# --- comparing the two paths ---------------------------------------------------------------------------
def _close(a, b, what: str, scale: float = 1.0) -> None:
    np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=RTOL,
                               atol=RTOL * scale, err_msg=what)


class Twins:
    """A pure-Python and a compiled ContactModel of the same world, held part and pairs, stepped together."""

    def __init__(self, world, make_pairs, held: str, params: ContactParams, away=()) -> None:
        self.py = ContactModel(world, params, make_pairs(), compiled=False)
        self.c = ContactModel(world, params, make_pairs(), compiled=True)
        assert not self.py.compiled and self.c.compiled
        for m in (self.py, self.c):
            for i, part in enumerate(away):
                T = AWAY.copy()
                T[0, 3] = 0.4 * i
                m.set_part_pose(part, T)
            m.set_held(held)
        self.kept: list[tuple] = []  # (python result, compiled result), contacts read at the end
        self.seen: list = []         # python contacts per step

    def step(self, T, twist, dt: float = 1e-3, keep: bool = False):
        a, b = self.py.step(T, twist, dt), self.c.step(T, twist, dt)
        scale = 1.0 + float(np.abs(a.wrench).max())
        _close(b.wrench, a.wrench, "wrench", scale)
        if keep:  # read later, after the kernel has reused its record buffers many times
            self.kept.append((a, b))
        else:
            same_contacts(a.contacts, b.contacts)
        self.seen.append(a.contacts)
        self.same_anchors()
        return a, b

    def same_anchors(self) -> None:
        """The kernel's anchors by key are the Python path's for the compiled pairs' keys (and no others)."""
        kernel_anchors = {}
        for pair in self.c.pairs:
            if pair.name in self.c.compiled_pairs:
                keys = pair.kernel_keys()
                kernel = self.c._kernels[pair.name][0]
                kernel_anchors.update({keys[slot]: a for slot, a in kernel.anchors().items()})
        python = {k: a for k, a in self.py._anchors.items() if k[0] in self.c.compiled_pairs}
        assert kernel_anchors.keys() == python.keys()
        for key, a in python.items():
            _close(kernel_anchors[key], a, f"anchor {key}", 1e-6)
        rest = {k: a for k, a in self.py._anchors.items() if k[0] not in self.c.compiled_pairs}
        assert self.c._anchors.keys() == rest.keys()  # mesh and other pairs' anchors stay in the dict

    def check_kept(self) -> None:
        for a, b in self.kept:
            same_contacts(a.contacts, b.contacts)


def same_contacts(a, b) -> None:
    assert [c.source for c in b] == [c.source for c in a]
    for ca, cb in zip(a, b):
        _close(cb.point, ca.point, "point", 1.0)
        _close(cb.normal, ca.normal, "normal", 1.0)
        _close(cb.depth, ca.depth, "depth", 1e-6)
        fscale = 1.0 + abs(ca.normal_force)
        _close(cb.normal_force, ca.normal_force, "normal force", fscale)
        _close(cb.friction, ca.friction, "friction", fscale)
        assert cb.sliding == ca.sliding
        for field in ("sliding", "normal_force", "depth", "source"):  # the same types as the Python path's
            assert type(getattr(cb, field)) is type(getattr(ca, field)), field


def _unit(rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def _twist(rng, speed: float) -> np.ndarray:
    return np.concatenate([speed * _unit(rng), 20.0 * speed * rng.uniform() * _unit(rng)])


# --- the package rotor in a chamfered blind bore ---------------------------------------------------------
def _rotor_phase(rng, name: str, pair: PegInHole) -> tuple:
    """(height, lateral, tilt) for a phase of an insertion, and their drift per step."""
    R, H, ch, r, cp = pair.hole_radius, pair.hole_depth, pair.hole_chamfer, pair.peg_radius, pair.peg_chamfer
    angle = rng.uniform(0, 2 * math.pi)
    direction = np.array([math.cos(angle), math.sin(angle)])
    tilt_dir = _unit(rng)[:2]
    if name == "free":
        h, e, t = rng.uniform(2e-3, 2e-2), rng.uniform(0, 1e-3), rng.uniform(0, 5e-3)
    elif name == "chamfer":
        # the two 45° chamfers are parallel: they meet once the offset closes the gap between them
        depth = rng.uniform(2e-4, 1.4e-3)
        h, e, t = -depth, (R - r) + ch + cp - depth + rng.uniform(-1e-4, 3e-4), rng.uniform(0, 5e-4)
    elif name == "top_face":
        h, e, t = -rng.uniform(1e-5, 1e-4), rng.uniform(3e-3, 1e-2), rng.uniform(0, 1e-3)
    elif name == "wall":
        h, e, t = -rng.uniform(0.01, 0.15), rng.uniform(0, 1e-4), rng.uniform(5e-4, 3e-3)
    else:  # bottom
        h, e, t = -(H + rng.uniform(1e-6, 8e-5)), rng.uniform(0, 4e-5), rng.uniform(0, 4e-4)
    pose = (h, e * direction, t * tilt_dir)
    drift = (rng.normal(0, 1e-6), rng.normal(0, 1e-7, 2), rng.normal(0, 1e-6, 2))
    return pose, drift


@needs_kernel
@pytest.mark.parametrize("part, face_points", [("big_rotor", 4), ("small_rotor", 8)])
def test_compiled_rotor_insertion_matches_python(package, part, face_points):
    world, inserts = package
    pair_kw = dict(hole_chamfer=1.5e-3, face_points=face_points)
    twins = Twins(world, lambda: [tb.package_pair(inserts[part], **pair_kw)], part, ContactParams(mu=0.3),
                  away=[p.name for p in world.parts if p.name not in (part, "housing")])
    pair = twins.c.pairs[0]
    assert twins.c.compiled_pairs == (pair.name,)
    rng = np.random.default_rng(7 + face_points)
    phases = ["free", "chamfer", "top_face", "wall", "bottom"]
    last_contact = None
    for seg in range(60):
        name = phases[seg % 5] if seg < 10 else str(rng.choice(phases))
        (h, e, t), (dh, de, dt_) = _rotor_phase(rng, name, pair)
        speed = 10 ** rng.uniform(-5, -1)  # from sticking for many steps to slipping at once
        twist = _twist(rng, speed)
        n = int(rng.integers(5, 40))
        for i in range(n):
            T = tb.pose_above(world, pair, h + i * dh, e + i * de, t + i * dt_)
            a, _ = twins.step(T, twist, keep=rng.uniform() < 0.3)
            if a.contacts:
                last_contact = T
        if last_contact is not None and rng.uniform() < 0.3:  # away for one step, then back where it was
            twins.step(tb.pose_above(world, pair, 0.01), twist)
            assert not twins.c._kernels[pair.name][0].anchors()  # the kernel forgot its anchors too
            twins.step(last_contact, twist)
        if seg == 30:  # the housing moves (a new hole frame for both): the kernel's cache must follow
            T_h = twins.py.part_pose("housing")
            T_h[:3, 3] += (1e-5, -2e-5, 3e-6)
            for m in (twins.py, twins.c):
                m.set_part_pose("housing", T_h)
    twins.check_kept()
    seen = [c for cs in twins.seen for c in cs]
    features = {c.source.rsplit("/", 1)[1] for c in seen}
    assert {"wall", "chamfer", "top_face", "bottom", "peg_side", "peg_chamfer"} <= features, features
    assert any(c.sliding for c in seen) and any(not c.sliding and c.normal_force > 0 for c in seen)
    assert sum(1 for cs in twins.seen if len(cs) >= 2 and {c.source for c in cs} >= {
        f"peg_in_hole:{pair.name}/wall", f"peg_in_hole:{pair.name}/peg_side"}) > 10  # two-point contact


# --- a held plate with a through hole over a pin (the lid over the shafts) ---------------------------------
@pytest.fixture(scope="module")
def pin_world(tmp_path_factory):
    return tb.pin_and_plate(tmp_path_factory.mktemp("pin_kernel"))


def plate_at(height: float, x: float = 0.0, y: float = 0.0, tilt=(0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = tb.rot_xy(*tilt)
    T[:3, 3] = (x, y, tb.PIN["length"] + height)
    return T


@needs_kernel
def test_compiled_held_hole_through_plate_matches_python(pin_world):
    twins = Twins(pin_world, lambda: [tb.pin_pair()], "plate", ContactParams(stiffness=1e5, mu=0.2))
    pair = twins.c.pairs[0]
    assert pair.through and twins.c.compiled_pairs == (pair.name,)
    rng = np.random.default_rng(11)
    c = tb.PIN["hole_radius"] - tb.PIN["radius"]
    for seg in range(50):
        kind = seg % 4
        if kind == 0:    # above the pin
            h, e = rng.uniform(1e-3, 1e-2), rng.uniform(0, 2e-3)
        elif kind == 1:  # the chamfers (parallel, 45°) meet once the offset closes the gap between them
            depth = rng.uniform(2e-4, 1.4e-3)
            h, e = -depth, c + 2 * tb.PIN["chamfer"] - depth + rng.uniform(-1e-4, 3e-4)
        elif kind == 2:  # down the pin, pressed on the hole wall, tilted
            h, e = -rng.uniform(2e-3, 0.03), rng.uniform(0, c + 1e-4)
        else:            # the plate's face on the pin's tip, beside the hole
            h, e = -rng.uniform(1e-6, 1e-4), rng.uniform(2.5e-3, 8e-3)
        angle = rng.uniform(0, 2 * math.pi)
        tilt = rng.normal(0, 1e-3, 2) if kind == 2 else rng.normal(0, 2e-4, 2)
        twist = _twist(rng, 10 ** rng.uniform(-5, -1.5))
        for i in range(int(rng.integers(5, 30))):
            x, y = (e + i * 1e-7) * math.cos(angle), (e + i * 1e-7) * math.sin(angle)
            twins.step(plate_at(h - i * 1e-6, x, y, tilt), twist, keep=rng.uniform() < 0.3)
    twins.check_kept()
    seen = [c for cs in twins.seen for c in cs]
    features = {c.source.rsplit("/", 1)[1] for c in seen}
    assert {"wall", "peg_side", "top_face"} <= features and features & {"chamfer", "peg_chamfer"}, features
    assert any(c.sliding for c in seen) and any(not c.sliding and c.normal_force > 0 for c in seen)


@needs_kernel
def test_compiled_pair_and_mesh_contacts_in_one_step_match_python(pin_world, tmp_path):
    """The plate on the pin pressed down on a fixed slab (FCL): analytic and mesh contacts add up as in Python."""
    slab = trimesh.creation.box(extents=(0.2, 0.2, 0.01),
                                transform=trimesh.transformations.translation_matrix((0.0, 0.0, -0.005)))
    slab.export(tmp_path / "slab.stl")
    for part in pin_world.parts:
        (tmp_path / part.mesh).write_bytes((Path(pin_world.mesh_root) / part.mesh).read_bytes())
    top = tb.PIN["length"] - 0.005  # the slab's top, 5 mm below the pin tip
    world = WorldModel(mesh_root=str(tmp_path), robot_base=pin_world.robot_base, parts=[*pin_world.parts, WorldPart(
        name="slab", mesh="slab.stl", fixed=True, material="steel",
        pose=FramedPose(xyz=[0.0, 0.0, top], wxyz=[1.0, 0.0, 0.0, 0.0], relative_to="world"))])
    twins = Twins(world, lambda: [tb.pin_pair()], "plate", ContactParams(stiffness=1e5, mu=0.2, max_contacts=200))
    rng = np.random.default_rng(5)
    c = tb.PIN["hole_radius"] - tb.PIN["radius"]
    mesh_anchored = False
    slow, fast = _twist(rng, 1e-4), _twist(rng, 3e-3)
    for i in range(40):
        x = c + 5e-5 + 1e-6 * i  # on the hole wall
        twist = slow if i < 20 else fast  # stick, then slip
        twins.step(plate_at(-0.005 - 2e-5, x, 0.0), twist)
        assert all(k[0] == "mesh" for k in twins.c._anchors)  # only the mesh contacts' anchors are in the dict
        mesh_anchored = mesh_anchored or bool(twins.c._anchors)
    both = [cs for cs in twins.seen if {c_.source.split(":")[0] for c_ in cs} == {"mesh", "peg_in_hole"}]
    assert len(both) > 30 and mesh_anchored
    assert any(c_.sliding for cs in both for c_ in cs) and any(not c_.sliding for cs in both for c_ in cs)


@needs_kernel
def test_a_pair_the_kernel_does_not_cover_keeps_the_python_path(tmp_path):
    world = tb.screw_world(tmp_path / "screw")

    def pairs():
        return [ScrewThread("screw", "screw_tip", "block", "block_thread", **tb.M8)]

    twins = Twins(world, pairs, "screw", ContactParams(stiffness=2e5, damping=50.0))
    assert twins.c.compiled and twins.c.compiled_pairs == ()
    for i in range(300):
        T = np.eye(4)  # the screw's tip frame looks down into the hole
        T[:3, :3] = tb.rot_xy(0.0, 1e-3)
        T[2, 3] = 0.002 - 2e-5 * i
        twins.step(T, np.array([0.0, 0.0, -0.02, 0.0, 0.0, -1.0]))
    assert any(twins.seen)


# --- interference: a peg wider than its bore (the ring samples and the press fit) ----------------------------
@needs_kernel
@pytest.mark.parametrize("oversize, hole_chamfer", [(1e-5, 0.0), (5e-4, 1e-3), (3e-3, 0.0)])
def test_compiled_oversize_insertion_matches_python(package, oversize, hole_chamfer):
    """Near the mouth and down the wall, coaxial, offset and tilted, sticking and slipping: ring samples on the
    chamfers, faces and cylinders, and the press fit's points with their own (undamped) friction."""
    world, inserts = package
    task = inserts["big_rotor"]
    pair_kw = dict(hole_diameter=task["parameters"]["peg_diameter"] - oversize, hole_chamfer=hole_chamfer)
    twins = Twins(world, lambda: [tb.package_pair(task, **pair_kw)], "big_rotor", ContactParams(stiffness=1e5),
                  away=[p.name for p in world.parts if p.name not in ("big_rotor", "housing")])
    pair = twins.c.pairs[0]
    rng = np.random.default_rng(int(oversize * 1e7))
    delta, cp = oversize / 2, pair.peg_chamfer
    for seg in range(16):
        # the mouth edge on the peg's chamfer (the tip cp − δ to cp in), the first 3 mm, or deeper down the wall
        h = (-(cp - delta + rng.uniform(0.0, min(delta, cp))), -rng.uniform(0.0, 3e-3), -rng.uniform(3e-3, 0.05),
             -rng.uniform(0.0, 3e-3))[seg % 4]
        e, angle = rng.uniform(0, 2e-4) * (seg % 3 != 0), rng.uniform(0, 2 * math.pi)
        tilt = rng.normal(0, 1e-3, 2) * (seg % 2)
        twist = _twist(rng, 10 ** rng.uniform(-5, -1))
        dh = rng.normal(0, 5e-6)
        for i in range(int(rng.integers(5, 25))):
            T = tb.pose_above(world, pair, h + i * dh, (e * math.cos(angle), e * math.sin(angle)), tilt)
            twins.step(T, twist, keep=rng.uniform() < 0.2)
    twins.check_kept()
    features = {c.source.rsplit("/", 1)[1] for cs in twins.seen for c in cs}
    lead_in = "peg_chamfer" if delta < cp else "top_face"  # wider than the chamfer: the tip face lands on the top
    assert {"press_fit", lead_in, "peg_side", "wall"} <= features, features
    press = [c for cs in twins.seen for c in cs if c.source.endswith("/press_fit")]
    assert any(not c.sliding for c in press) and (oversize > 1e-5 or any(c.sliding for c in press))


# --- geometry alone: the kernel's hits against PegInHole.hits over random poses -----------------------------
@needs_kernel
@pytest.mark.parametrize("through, oversize", [(False, 0.0), (True, 0.0), (False, 4e-4), (True, 3e-3)])
def test_kernel_hits_equal_peg_in_hole_hits_over_random_poses(package, through, oversize):
    world, inserts = package
    peg = inserts["big_rotor"]["parameters"]["peg_diameter"]
    clearance = {"hole_diameter": peg - oversize} if oversize else {}
    pair = tb.package_pair(inserts["big_rotor"], hole_chamfer=1e-3, through=through, hole_depth=0.05,
                           peg_length=0.12, face_points=5, **clearance)
    pair.bind(world)
    kernel = compiled.module().PegHoleKernel(**pair.kernel_args())
    keys, sources = pair.kernel_keys(), pair.kernel_sources()
    T_hole = np.array(world.part("housing").pose.matrix(), dtype=float)
    rng = np.random.default_rng((3 if through else 4) + int(oversize * 1e4))
    seen: set[str] = set()
    for _ in range(600 if oversize else 4000):
        h = rng.uniform(-pair.hole_depth - 0.02, 0.005) if not oversize or rng.uniform() < 0.3 else \
            rng.uniform(-4e-3, 5e-4)  # an oversize peg stays near the mouth
        e = rng.uniform(0, 2e-3) * (1 if rng.uniform() < 0.7 else 8)
        angle = rng.uniform(0, 2 * math.pi)
        T = tb.pose_above(world, pair, h, (e * math.cos(angle), e * math.sin(angle)), rng.normal(0, 3e-3, 2))
        ref, got = pair.hits(T, T_hole), kernel.hits(T, T_hole)
        assert len(got) == len(ref)
        for r, g in zip(ref, got):
            assert keys[g[7]] == r[7] and sources[g[8]] == r[8] and g[9:] == r[9:]
            _close(g[:6], r[:6], "point and normal", 1.0)
            _close(g[6], r[6], "depth", 1e-6)
            seen.add(r[8].rsplit("/", 1)[1])
    expected = {"wall", "chamfer", "top_face", "peg_side", "peg_chamfer"} | (set() if through else {"bottom"})
    if oversize:
        expected = {"wall", "chamfer", "top_face", "peg_side", "peg_chamfer", "press_fit"}
    assert expected <= seen, seen


# --- the records' lifetime --------------------------------------------------------------------------------
@needs_kernel
def test_results_read_late_or_after_the_model_is_gone_keep_their_contacts(package):
    world, inserts = package
    pair = tb.package_pair(inserts["big_rotor"])
    reference = ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], compiled=False)
    model = ContactModel(world, ContactParams(), [pair], compiled=True)  # binds the pair
    T = tb.pose_above(world, pair, -0.1, (6e-5, 0.0), (0.0, 0.003))
    twist = np.array([0.0, 0.0, -0.03, 0.0, 0.0, 0.0])
    for m in (reference, model):
        m.set_part_pose("lid", AWAY)
        m.set_held("big_rotor")
    poses = [tb.pose_above(world, pair, -0.1 - 1e-5 * i, (6e-5, 0.0), (0.0, 0.003 - 1e-4 * (i % 3)))
             for i in range(6)]
    kept = [(reference.step(P, twist, 1e-3), model.step(P, twist, 1e-3)) for P in poses]
    last = model.step(T, twist, 1e-3)
    expected = reference.step(T, twist, 1e-3).contacts
    del model
    gc.collect()
    for a, b in kept:
        same_contacts(a.contacts, b.contacts)
    same_contacts(expected, last.contacts)
    assert len(expected) == 2


# --- a stale or missing build ------------------------------------------------------------------------------
@pytest.fixture
def fresh_lookup(monkeypatch):
    """The kernel looked up afresh in the test, and again after it (its state restored)."""
    monkeypatch.delenv("ARBENCH_STRICT", raising=False)
    compiled.forget()
    yield monkeypatch
    monkeypatch.undo()
    compiled.forget()


def test_a_stale_kernel_warns_once_and_falls_back(package, fresh_lookup):
    skip_without_kernel()
    compiled.forget()
    fresh_lookup.setattr(compiled, "source_sha256", lambda: "0" * 64)  # as if the .c had been edited since
    world, inserts = package
    with pytest.warns(RuntimeWarning, match=r"stale.*pip install -e \."):
        model = ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], load_meshes=False)
    assert not model.compiled and model.compiled_pairs == ()
    model.set_held("big_rotor")
    pair = model.pairs[0]
    res = model.step(tb.pose_above(world, pair, -0.1, (6e-5, 0.0), (0.0, 0.003)), np.zeros(6), 1e-3)
    assert len(res.contacts) == 2  # the pure-Python path still works
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # once: a second model does not warn again
        ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], load_meshes=False)
    with pytest.raises(ContactError, match="compiled=True but the compiled contact kernel is stale"):
        ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], load_meshes=False,
                     compiled=True)
    fresh_lookup.setenv("ARBENCH_STRICT", "1")
    with pytest.raises(ContactError, match="ARBENCH_STRICT is set but the compiled contact kernel is stale"):
        ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], load_meshes=False)
    model = ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], load_meshes=False,
                         compiled=False)  # an explicit False is always allowed
    assert not model.compiled


def test_a_missing_kernel_is_reported_with_the_build_command(package, fresh_lookup):
    import sys

    fresh_lookup.setitem(sys.modules, "skills.contact._peg_hole_kernel", None)  # import fails as if never built
    world, inserts = package
    with pytest.warns(RuntimeWarning, match=r"not built.*pip install -e \."):
        assert compiled.module() is None
    with pytest.raises(ContactError, match="compiled=True but the compiled contact kernel is not built"):
        ContactModel(world, ContactParams(), [tb.package_pair(inserts["big_rotor"])], load_meshes=False,
                     compiled=True)


# --- input checks -----------------------------------------------------------------------------------------
@pytest.fixture
def kernel(package):
    skip_without_kernel()
    world, inserts = package
    pair = tb.package_pair(inserts["big_rotor"])
    pair.bind(world)
    k = compiled.module().PegHoleKernel(**pair.kernel_args())
    k.configure(True, 5e5, 200.0, 0.15, 1.25e5, 50.0)
    return k, pair, tb.pose_above(world, pair, -0.1, (6e-5, 0.0), (0.0, 0.003)), \
        np.array(world.part("housing").pose.matrix(), dtype=float)


def test_the_kernel_names_the_argument_it_refuses(kernel):
    k, pair, T, T_hole = kernel
    w = np.zeros(6)
    assert k.step(T, T_hole, [0.0] * 6, 1e-3, w) == 2 and np.abs(w).max() > 0
    cases = [
        ((T[:3], T_hole, [0.0] * 6, 1e-3, w), ValueError, r"T_world_peg_part must be a 4x4 .*shape \(3, 4\)"),
        ((T, T_hole.astype(np.float32), [0.0] * 6, 1e-3, w), TypeError, "T_world_hole_part must be float64"),
        ((np.asfortranarray(T), T_hole, [0.0] * 6, 1e-3, w), ValueError, "T_world_peg_part must be C-contiguous"),
        ((T.tolist(), T_hole, [0.0] * 6, 1e-3, w), TypeError, "T_world_peg_part must be a 4x4 float64 array"),
        ((T, T_hole, [0.0] * 5, 1e-3, w), ValueError, "twist must have 6 entries"),
        ((T, T_hole, [0.0] * 5 + ["x"], 1e-3, w), TypeError, r"twist\[5\] must be a float"),
        ((T, T_hole, np.zeros(7), 1e-3, w), ValueError, "twist must be a float64 array of 6"),
        ((T, T_hole, [0.0] * 6, "0.001", w), TypeError, "dt must be a float"),
        ((T, T_hole, [0.0] * 6, 1e-3, np.zeros(5)), ValueError, "wrench must be a float64 array of 6"),
        ((T, T_hole, [0.0] * 6, 1e-3, np.zeros(6, dtype=np.float32)), TypeError, "wrench must be float64"),
        ((T, T_hole, [0.0] * 6, 1e-3, np.zeros(12)[::2]), ValueError, "wrench must be C-contiguous"),
    ]
    readonly = np.zeros(6)
    readonly.flags.writeable = False
    cases.append(((T, T_hole, [0.0] * 6, 1e-3, readonly), TypeError, "wrench must be a writable"))
    for args, exc, match in cases:
        with pytest.raises(exc, match=match):
            k.step(*args)
    with pytest.raises(TypeError, match="takes 5 arguments"):
        k.step(T, T_hole)
    with pytest.raises(ValueError, match="T_world_hole_part must be a 4x4"):
        k.hits(T, np.eye(3))
    with pytest.raises(ValueError, match="stiffness must be > 0"):
        k.configure(True, 0.0, 200.0, 0.15, 1.25e5, 50.0)
    with pytest.raises(ValueError, match="mu must be >= 0"):
        k.configure(True, 5e5, 200.0, -0.1, 1.25e5, 50.0)
    args = pair.kernel_args()
    bad = [({"hole_labels": (0, 1, 2, 3, 4, 9)}, ValueError, r"hole_labels\[5\] must be a hole feature index"),
           ({"hole_segments": [(0.0, 0.0, 1.0, 0.0, 1.0)] * 9}, ValueError, "hole_segments: at most 8"),
           ({"peg_segments": [(0.0, 0.0)]}, ValueError, r"peg_segments\[0\] must be 5 floats"),
           ({"block": 3.0}, TypeError, "block must be a"),
           ({"hole_radius": -1.0}, ValueError, "hole_radius must be > 0"),
           ({"T_peg_part_frame": np.eye(4, dtype=np.float32)}, TypeError, "T_peg_part_frame must be float64"),
           ({"face_dirs": []}, ValueError, "face_dirs must be a sequence")]
    for change, exc, match in bad:
        with pytest.raises(exc, match=match):
            compiled.module().PegHoleKernel(**{**args, **change})
    unconfigured = compiled.module().PegHoleKernel(**args)
    with pytest.raises(RuntimeError, match="configure"):
        unconfigured.step(T, T_hole, [0.0] * 6, 1e-3, w)


def test_reset_forgets_the_kernel_anchors(kernel):
    k, pair, T, T_hole = kernel
    w1, w2 = np.zeros(6), np.zeros(6)
    k.step(T, T_hole, [1e-3, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-3, w1)
    anchored = k.anchors()
    assert anchored and set(anchored) <= set(range(k.n_keys))  # the two wall contacts stick
    k.reset()
    assert k.anchors() == {}
    k.step(T, T_hole, [1e-3, 0.0, 0.0, 0.0, 0.0, 0.0], 1e-3, w2)
    np.testing.assert_array_equal(w1, w2)  # a fresh start gives the same wrench as the first step


# --- the cell -----------------------------------------------------------------------------------------------
def test_the_compressor_cell_steps_its_pairs_through_the_kernel():
    """Under ARBENCH_STRICT (CI) the kernel must be built and in use: a missing build step fails here."""
    from skills.sim.cell import compressor_cell, make_cell_sim

    skip_without_kernel()
    cs = make_cell_sim(compressor_cell())
    model = cs.contact
    assert model.compiled
    assert set(model.compiled_pairs) == {p.name for p in model.pairs if type(p) is PegInHole} and model.compiled_pairs
