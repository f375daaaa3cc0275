"""Benchmark of the contact model's hot path, phase by phase, beside FCL on the same geometry in the same run.

    .venv/bin/python -m skills.contact.bench          # human-readable
    .venv/bin/python -m skills.contact.bench --json

`run(log)` follows `arbench bench`'s suite protocol. The big rotor of the committed compressor package
is stepped through every phase of an insertion, 64 poses each (depths along the bore): above the mouth,
clear inside the bore, one-point wall contact (the tip), two-point contact (tip on one wall, mouth edge
on the other side: the insertion's steady state), and resting on the bottom (the tip face on the bottom
and the tip ring on the wall); and `press_fit`: a peg 0.01 mm wider than its bore, 0.1-0.3 mm in (8 ring
samples of the mouth edge and of the chamfer-top ring, and the press fit's 4 points). The baseline is
python-fcl mesh-mesh collide on the package meshes for the two-point poses. `contact_step_us` is the two-point phase (the figure the older runs reported).

Each phase is timed through the compiled kernel (the default path, when it is built) and, in the same run,
through the pure-Python path (`compiled=False`), its baseline: `phases_us[phase]["python"]` and
`speedup_vs_python`. `kernel_step_us` is the kernel's own call (geometry and force law) on the two-point poses.
"""
from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import numpy as np

from . import compiled as _compiled
from . import testbed as tb
from .model import ContactModel
from .params import ContactParams


def _timed(fn: Callable[[], object], repeats: int) -> dict[str, float]:
    samples = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples[i] = time.perf_counter() - t0
    us = samples * 1e6
    return {"median": round(float(np.median(us)), 2), "p99": round(float(np.percentile(us, 99)), 2)}


def _phases(world, pair) -> dict[str, list[np.ndarray]]:
    """64 poses of the peg per phase: (height of the tip above the mouth, lateral offset, tilt) along the bore."""
    H = pair.hole_depth
    along = np.linspace(0.1, 0.102, 64)  # 2 mm: 64 steps of a 33 mm/s insertion at 1 kHz
    seat = np.linspace(2e-5, 8e-5, 64)  # how far the tip face is pressed into the bottom
    return {
        "free_space": [tb.pose_above(world, pair, h) for h in np.linspace(0.01, 0.012, 64)],
        "in_bore_clear": [tb.pose_above(world, pair, -d) for d in along],
        "one_point_wall": [tb.pose_above(world, pair, -d, (6e-5, 0.0), (0.0, -0.0005)) for d in along],
        "two_point_wall": [tb.pose_above(world, pair, -d, (6e-5, 0.0), (0.0, 0.003)) for d in along],
        "bottom": [tb.pose_above(world, pair, -H - s, (6e-5, 0.0), (0.0, 0.0003)) for s in seat],
    }


def _press_fit_poses(world, pair) -> list[np.ndarray]:
    """64 poses of a 0.01 mm oversize peg pressed 0.1-0.3 mm into its bore, slightly off the axis."""
    return [tb.pose_above(world, pair, -pair.peg_chamfer - d, (2e-6, 0.0)) for d in np.linspace(1e-4, 3e-4, 64)]


def run(log: Callable[[str], None] = print, repeats: int = 4000) -> dict:
    world, inserts = tb.package_world()
    task = inserts["big_rotor"]
    pair = tb.package_pair(task)
    oversize = dict(hole_diameter=task["parameters"]["peg_diameter"] - 1e-5)  # the press-fit phase's bore
    away = np.eye(4)
    away[:3, 3] = (0.0, 1.0, 0.5)
    analytic = ContactModel(world, ContactParams(), [pair])  # compiled when the kernel is built
    python = ContactModel(world, ContactParams(), [tb.package_pair(task)], compiled=False)
    meshes = ContactModel(world, ContactParams(max_contacts=64))
    press = {"compiled": ContactModel(world, ContactParams(), [tb.package_pair(task, **oversize)]),
             "python": ContactModel(world, ContactParams(), [tb.package_pair(task, **oversize)], compiled=False)}
    for m in (analytic, python, meshes, *press.values()):
        for i, part in enumerate(("lid", "small_rotor")):  # out of the way, as on the cell's shelf
            T_away = away.copy()
            T_away[0, 3] = 0.4 * i
            m.set_part_pose(part, T_away)
        m.set_held("big_rotor")
    twist = np.array([0.0, 0.0, -0.03, 0.0, 0.0, 0.0])
    T_hole = analytic.part_pose("housing")
    phases = {**_phases(world, pair), "press_fit": _press_fit_poses(world, pair)}
    path = "compiled kernel" if analytic.compiled else f"pure Python ({_compiled.unavailable_reason()})"
    figures: dict = {"compiled": analytic.compiled, "phases_us": {}}
    log(f"contact bench: the big rotor, {len(phases)} phases x 64 poses, {repeats} steps each, through the {path}, "
        f"beside the pure-Python path")
    for name, poses in phases.items():
        timed = {}
        models = press if name == "press_fit" else {"compiled": analytic, "python": python}
        for label, model in models.items():
            model.reset()
            n = float(np.mean([len(model.step(T, twist, 1e-3).contacts) for T in poses]))
            it = iter(range(10**9))
            timed[label] = _timed(lambda: model.step(poses[next(it) % 64], twist, 1e-3), repeats)
        stats, base = timed["compiled"], timed["python"]
        figures["phases_us"][name] = {**stats, "contacts": round(n, 2), "python": base,
                                      "speedup_vs_python": round(base["median"] / stats["median"], 1)}
        log(f"  ContactModel.step {name:15s} median {stats['median']:7.1f} us  p99 {stats['p99']:7.1f} us  "
            f"({n:.1f} contacts); pure Python median {base['median']:7.1f} us  p99 {base['p99']:7.1f} us")
    two_point = phases["two_point_wall"]
    it = iter(range(10**9))
    figures["peg_in_hole_query_us"] = _timed(lambda: pair.hits(two_point[next(it) % 64], T_hole), repeats)
    if analytic.compiled:
        kernel = analytic._kernels[pair.name][0]  # configured for the held big rotor by set_held
        w, tw = np.zeros(6), twist.tolist()
        figures["kernel_step_us"] = _timed(lambda: kernel.step(two_point[next(it) % 64], T_hole, tw, 1e-3, w),
                                           repeats)
        log(f"  the kernel's own call (two-point: geometry and force law) median "
            f"{figures['kernel_step_us']['median']:.2f} us")
    figures["contact_step_us"] = {k: figures["phases_us"]["two_point_wall"][k] for k in ("median", "p99")}
    figures["python_contact_step_us"] = figures["phases_us"]["two_point_wall"]["python"]
    figures["free_space_step_us"] = {k: figures["phases_us"]["free_space"][k] for k in ("median", "p99")}
    figures["fcl_mesh_step_us"] = _timed(lambda: meshes.step(two_point[next(it) % 64], twist, 1e-3),
                                         max(50, repeats // 40))
    query = figures["peg_in_hole_query_us"]["median"]
    log(f"  analytic PegInHole query in Python (two-point, geometry only) median {query:.1f} us")
    log(f"  baseline: FCL mesh step (two-point poses)          median {figures['fcl_mesh_step_us']['median']:.1f} us"
        f"  p99 {figures['fcl_mesh_step_us']['p99']:.1f} us")
    figures["speedup_vs_fcl"] = round(figures["fcl_mesh_step_us"]["median"] / figures["contact_step_us"]["median"], 1)
    return figures


if __name__ == "__main__":
    out = run(lambda s: print(s, file=sys.stderr))
    print(json.dumps(out, indent=2) if "--json" in sys.argv else "\n".join(f"{k:24s} {v}" for k, v in out.items()))
