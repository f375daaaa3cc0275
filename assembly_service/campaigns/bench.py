"""`arbench bench campaign`: trials per second serially and on the local process pool, and what Dask adds.

The same small insertion campaign (a 60 mm pin, about two seconds of sim time each) runs three ways in one process,
side by side: serially in this process (the baseline), on a local process pool of two workers, and on a Dask
LocalCluster of two single-threaded worker processes on 127.0.0.1. The pool should come close to 2x the
serial rate on two cores; Dask's overhead is its time per trial beyond the pool's. Both back ends are warmed
up first (a worker's first trial pays its imports), and each must give the serial run's records.
"""
from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

from assembly_service.campaigns.backends import open_executor
from assembly_service.campaigns.runner import run_campaign
from assembly_service.campaigns.spec import CampaignSpec, Geometry, Perturbation

WORKERS = 2
TRIALS = 16


def bench_spec(trials: int = TRIALS, name: str = "bench") -> CampaignSpec:
    return CampaignSpec(name=name, kind="insertion", trials=trials, seed=1, perturbation=Perturbation(mu_scale=0.3),
                        geometries=[Geometry(name="pin", length_mm=60, diameter_mm=10, clearance_mm=0.05)],
                        grid={"insertion_force": [-35.0], "dither_amplitude": [0.4]},
                        params={"hand_error_mm": 0.3, "hand_error_deg": 0.3, "timeout_s": 6.0})


def _timed(spec: CampaignSpec, executor, slots: int, directory: Path) -> tuple[float, list]:
    out = directory / f"{spec.name}-{time.monotonic_ns()}.jsonl"
    t0 = time.perf_counter()
    records = run_campaign(spec, out, executor, slots, progress=False)
    return time.perf_counter() - t0, records


def run(log: Callable[[str], None], trials: int = TRIALS) -> dict[str, Any]:
    from dask.distributed import LocalCluster

    spec, warm = bench_spec(trials), bench_spec(WORKERS, name="warm-up")
    dump = lambda records: [r.model_dump(mode="json") for r in records]  # noqa: E731
    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        with open_executor(workers=1) as (ex, n):
            _timed(warm, ex, n, d)
            t_serial, serial = _timed(spec, ex, n, d)
        log(f"campaign: {trials} insertion trials serially in {t_serial:.2f} s")
        with open_executor(workers=WORKERS) as (ex, n):
            _timed(warm, ex, n, d)
            t_pool, pooled = _timed(spec, ex, n, d)
        log(f"campaign: the same on a process pool of {WORKERS} in {t_pool:.2f} s ({t_serial / t_pool:.2f}x)")
        with LocalCluster(n_workers=WORKERS, threads_per_worker=1, processes=True, host="127.0.0.1",
                          scheduler_port=0, dashboard_address=None, silence_logs=40) as cluster:
            with open_executor(scheduler=cluster.scheduler_address) as (ex, n):
                _timed(warm, ex, n, d)
                t_dask, on_dask = _timed(spec, ex, n, d)
        log(f"campaign: the same on a Dask LocalCluster of {WORKERS} worker processes in {t_dask:.2f} s")
    same = dump(serial) == dump(pooled) == dump(on_dask)
    load = os.getloadavg()[0]
    log(f"campaign: records identical on all three back ends: {same}; load average {load:.2f}")
    return {"trials": trials, "workers": WORKERS,
            "trials_per_s_serial": round(trials / t_serial, 3), "trials_per_s_pool": round(trials / t_pool, 3),
            "pool_speedup": round(t_serial / t_pool, 3), "trials_per_s_dask": round(trials / t_dask, 3),
            "dask_overhead_ms_per_trial": round((t_dask - t_pool) / trials * 1000, 1),
            "same_records_on_every_backend": same, "load_average": round(load, 2)}
