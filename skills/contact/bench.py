"""Benchmark of the contact model's hot path, beside FCL on the same geometry in the same run.

    .venv/bin/python -m skills.contact.bench          # human-readable
    .venv/bin/python -m skills.contact.bench --json

`run(log)` follows `arbench bench`'s suite protocol. The poses walk the big rotor of the committed
compressor package down its bore with a 3 mrad tilt in two-point contact (the insertion's steady
state); the baseline is python-fcl mesh-mesh collide on the package meshes for the same poses.
"""
from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable

import numpy as np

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


def run(log: Callable[[str], None] = print, repeats: int = 4000) -> dict:
    world, inserts = tb.package_world()
    pair = tb.package_pair(inserts["big_rotor"])
    away = np.eye(4)
    away[:3, 3] = (0.0, 1.0, 0.5)
    analytic = ContactModel(world, ContactParams(), [pair])
    meshes = ContactModel(world, ContactParams(max_contacts=64))
    for m in (analytic, meshes):
        m.set_part_pose("lid", away)
        m.set_held("big_rotor")
    depths = np.linspace(0.02, 0.18, 64)
    poses = [tb.pose_above(world, pair, -d, (6e-5, 0.0), (0.0, 0.003)) for d in depths]
    free = tb.pose_above(world, pair, 0.05)
    twist = np.array([0.0, 0.0, -0.03, 0.0, 0.0, 0.0])
    T_hole = analytic.part_pose("housing")
    n_contacts = np.mean([len(analytic.step(T, twist, 1e-3).contacts) for T in poses])
    log(f"contact bench: {len(poses)} poses of the big rotor in two-point contact, {n_contacts:.1f} contacts each")

    it = iter(range(10**9))
    figures = {
        "peg_in_hole_query_us": _timed(lambda: pair.contacts(poses[next(it) % 64], T_hole), repeats),
        "contact_step_us": _timed(lambda: analytic.step(poses[next(it) % 64], twist, 1e-3), repeats),
        "free_space_step_us": _timed(lambda: analytic.step(free, twist, 1e-3), repeats),
        "fcl_mesh_step_us": _timed(lambda: meshes.step(poses[next(it) % 64], twist, 1e-3), max(50, repeats // 40)),
    }
    log(f"  analytic PegInHole query   median {figures['peg_in_hole_query_us']['median']:8.1f} us")
    log(f"  ContactModel.step          median {figures['contact_step_us']['median']:8.1f} us  "
        f"p99 {figures['contact_step_us']['p99']:8.1f} us")
    log(f"  free space step            median {figures['free_space_step_us']['median']:8.1f} us")
    log(f"  baseline: FCL mesh step    median {figures['fcl_mesh_step_us']['median']:8.1f} us")
    figures["speedup_vs_fcl"] = round(figures["fcl_mesh_step_us"]["median"] / figures["contact_step_us"]["median"], 1)
    return figures


if __name__ == "__main__":
    out = run(lambda s: print(s, file=sys.stderr))
    print(json.dumps(out, indent=2) if "--json" in sys.argv else "\n".join(f"{k:24s} {v}" for k, v in out.items()))
