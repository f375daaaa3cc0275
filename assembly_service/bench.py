"""`arbench bench planner`: the planner's figures, each beside a baseline from the same run.

- compressor_cold_ms: upload + precedence graph + plan through the service's ASGI app, on a fresh
  app and data directory each time, with the planner's caches cleared (median of COLD_RUNS; the
  app's start-up is reported apart); baseline: the same work in-process, without HTTP or the
  database (compressor_direct_ms).
- compressor_warm_ms: the same requests again on the same app (the upload is then a duplicate, the
  graph is stored), median of WARM_RUNS.
- belt_drive_cold_ms: the same cold round for the 15-part belt drive (14 tasks, support edges, holes
  on moving parts); baseline: belt_drive_direct_ms, in-process (median of COLD_RUNS each).
- precedence_30_s / precedence_100_s: the generated plate-and-pin stack, with the AABB broad phase;
  baselines: the same sweep on all pairs, no broad phase (precedence_*_all_pairs_s).
- collision_queries_100 (and _all_pairs): narrow-phase python-fcl queries for the 100-part stack.
- precedence_30_sampled_s: the textbook way, for contrast: every pair, the eroded part stepped along
  its path in SAMPLE_STEP increments with one fcl query per step (30 parts only: it is slow).
"""
from __future__ import annotations

import asyncio
import io
import statistics
import tempfile
import time
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import httpx

from assembly_service.planning import generated_stack, load_package_dir, make_plan, precedence_graph
from assembly_service.planning.geometry import Scene, bvh
from assembly_service.planning.precedence import SWEEP_MARGIN, sweep_tolerance

REPO_ROOT = Path(__file__).resolve().parent.parent
COMPRESSOR = REPO_ROOT / "cad_samples" / "compressor" / "package"
BELT_DRIVE = REPO_ROOT / "cad_samples" / "belt_drive" / "package"
SAMPLE_STEP = 1e-3  # m
COLD_RUNS = 3
WARM_RUNS = 10


def _zip_dir(folder: Path) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for path in sorted(folder.rglob("*")):
            if path.is_file():
                zf.write(path, path.relative_to(folder).as_posix())
    return buf.getvalue()


async def _service_round(client: Any, body: bytes) -> float:
    """Upload, precedence graph, plan; returns the elapsed ms. Fails loudly on any non-2xx answer."""
    t0 = time.perf_counter()
    r = await client.post("/v1/assemblies", content=body, headers={"content-type": "application/zip"})
    if r.status_code not in (200, 201):
        raise RuntimeError(f"upload answered {r.status_code}: {r.text[:500]}")
    assembly = r.json()["id"]
    r = await client.get(f"/v1/assemblies/{assembly}/precedence-graph")
    if r.status_code != 200:
        raise RuntimeError(f"precedence-graph answered {r.status_code}: {r.text[:500]}")
    r = await client.post(f"/v1/assemblies/{assembly}/plans", json={})
    if r.status_code != 201:
        raise RuntimeError(f"plans answered {r.status_code}: {r.text[:500]}")
    return (time.perf_counter() - t0) * 1e3


async def _service_runs(app: Any, body: bytes, warm_runs: int) -> tuple[float, list[float]]:
    """One cold round on a fresh app, then `warm_runs` rounds of the same requests, over the ASGI interface."""
    transport = httpx.ASGITransport(app=app)
    async with httpx.AsyncClient(transport=transport, base_url="http://127.0.0.1") as client:
        cold = await _service_round(client, body)
        warm = [await _service_round(client, body) for _ in range(warm_runs)]
    return cold, warm


def compressor_figures(log: Callable[[str], None], *, cold_runs: int = COLD_RUNS,
                       warm_runs: int = WARM_RUNS) -> dict[str, Any]:
    return sample_figures("compressor", COMPRESSOR, log, cold_runs=cold_runs, warm_runs=warm_runs,
                          direct_runs=warm_runs)


def belt_drive_figures(log: Callable[[str], None], *, cold_runs: int = COLD_RUNS) -> dict[str, Any]:
    out = sample_figures("belt_drive", BELT_DRIVE, log, cold_runs=cold_runs, warm_runs=0, direct_runs=cold_runs)
    return {k: v for k, v in out.items() if k != "service_start_ms"}


def sample_figures(name: str, folder: Path, log: Callable[[str], None], *, cold_runs: int, warm_runs: int,
                   direct_runs: int) -> dict[str, Any]:
    """`<name>_cold_ms` (+ runs), `<name>_warm_ms` (with warm_runs), `<name>_direct_ms`, `service_start_ms`."""
    from assembly_service.app import create_app  # noqa: PLC0415
    from assembly_service.settings import Settings  # noqa: PLC0415

    body = _zip_dir(folder)
    direct = []
    for _ in range(direct_runs):
        t0 = time.perf_counter()
        pkg, meshes = load_package_dir(folder)
        make_plan(pkg, meshes, precedence_graph(pkg, meshes))
        direct.append((time.perf_counter() - t0) * 1e3)
    log(f"{name} in-process load+precedence+plan: median {statistics.median(direct):.1f} ms")
    cold, warm, start = [], [], []
    for i in range(cold_runs):
        _clear_planner_caches()
        with tempfile.TemporaryDirectory(prefix="arbench-bench-") as tmp:
            t0 = time.perf_counter()
            app = create_app(Settings(data_dir=Path(tmp)))
            start.append((time.perf_counter() - t0) * 1e3)
            try:
                c, w = asyncio.run(_service_runs(app, body, warm_runs if i == 0 else 0))
            finally:
                app.state.services.close()
        cold.append(c)
        warm += w
        log(f"{name} cold run {i + 1}: {c:.1f} ms (app start {start[-1]:.0f} ms, not counted)")
    out = {f"{name}_cold_ms": round(statistics.median(cold), 2)}
    if warm:
        log(f"{name} warm: median {statistics.median(warm):.1f} ms over {len(warm)}")
        out[f"{name}_warm_ms"] = round(statistics.median(warm), 2)
    return {**out, f"{name}_direct_ms": round(statistics.median(direct), 2),
            f"{name}_cold_runs_ms": [round(c, 2) for c in cold], "service_start_ms": round(statistics.median(start), 1)}


def _clear_planner_caches() -> None:
    """Forget the parsed default cell and the compiled rule base, so a cold run pays for them."""
    from assembly_service.planning import cell, process  # noqa: PLC0415

    cell._default_cell.cache_clear()
    process._rulebase.cache_clear()


def precedence_figures(n_parts: int, log: Callable[[str], None]) -> dict[str, Any]:
    pkg, meshes, truth = generated_stack(n_parts)
    out: dict[str, Any] = {}
    for label, broad in (("", True), ("_all_pairs", False)):
        t0 = time.perf_counter()
        g = precedence_graph(pkg, meshes, broad_phase=broad)
        dt = time.perf_counter() - t0
        if g.pairs() != truth:
            raise RuntimeError(f"{n_parts}-part stack: the precedence graph differs from its ground truth")
        out[f"precedence_{n_parts}{label}_s"] = round(dt, 4)
        out[f"collision_queries_{n_parts}{label}"] = g.collision_queries
        log(f"{n_parts}-part stack{' (all pairs, no broad phase)' if not broad else ''}: {dt:.3f} s, "
            f"{g.collision_queries} collision queries, {len(g.edges)} edges = ground truth")
    out[f"feasible_sequences_{n_parts}"] = g.feasible_sequences
    return out


def sampled_precedence(pkg: Any, meshes: Any, step: float = SAMPLE_STEP) -> tuple[set[tuple[str, str]], int]:
    """(before, after) pairs and query count by the sampled, all-pairs sweep (the benchmark's naive baseline)."""
    import fcl  # noqa: PLC0415
    import numpy as np  # noqa: PLC0415

    scene = Scene.build(pkg, meshes)
    tol = sweep_tolerance(pkg)
    movers = {t.moving_part: t.name for t in pkg.tasks}
    pairs, queries = set(), 0
    for t in pkg.tasks:
        g = scene.parts[t.moving_part]
        d = -np.asarray(t.assembly_direction, dtype=float)
        length = scene.sweep_length(t.moving_part, d, SWEEP_MARGIN)
        model = bvh(g.eroded(tol), g.mesh.faces)
        for other, o in scene.parts.items():
            if other == t.moving_part:
                continue
            for s in np.arange(0.0, length + step, step):
                queries += 1
                obj = fcl.CollisionObject(model, fcl.Transform(np.eye(3), d * s))
                if fcl.collide(obj, o.obj, fcl.CollisionRequest(), fcl.CollisionResult()):
                    if other in movers:
                        pairs.add((t.name, movers[other]))
                    break
    pairs |= {(movers[t.fixed_part], t.name) for t in pkg.tasks if t.fixed_part in movers}  # support, as the planner
    return pairs, queries


def sampled_figures(n_parts: int, log: Callable[[str], None]) -> dict[str, Any]:
    pkg, meshes, truth = generated_stack(n_parts)
    t0 = time.perf_counter()
    pairs, queries = sampled_precedence(pkg, meshes)
    dt = time.perf_counter() - t0
    log(f"{n_parts}-part stack, sampled sweep ({SAMPLE_STEP * 1e3:g} mm steps, all pairs): {dt:.3f} s, "
        f"{queries} collision queries, {'= ground truth' if pairs == truth else 'DIFFERS from the ground truth'}")
    return {f"precedence_{n_parts}_sampled_s": round(dt, 4), f"collision_queries_{n_parts}_sampled": queries,
            f"precedence_{n_parts}_sampled_matches_truth": pairs == truth}


def run(log: Callable[[str], None]) -> dict[str, Any]:
    figures: dict[str, Any] = {}
    figures.update(precedence_figures(30, log))
    figures.update(sampled_figures(30, log))
    figures.update(precedence_figures(100, log))
    figures.update(compressor_figures(log))
    figures.update(belt_drive_figures(log))
    return figures
