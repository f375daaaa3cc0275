"""`arbench bench fuzzy`: this engine beside scikit-fuzzy's ControlSystemSimulation, in one run."""
from __future__ import annotations

import time
import warnings
from collections.abc import Callable

import numpy as np

from fuzzy.io import insertion_rulebase
from fuzzy.reference import build_skfuzzy

BATCH = 10_000


def _best_per_call(fn: Callable[[], object], calls: int, repeats: int) -> float:
    """Best-of-`repeats` mean time per call, in seconds (the least disturbed by other load)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def run(log: Callable[[str], None]) -> dict:
    from skfuzzy import control as ctrl  # noqa: PLC0415

    rb = insertion_rulebase()
    point = {"length": 192.0, "diameter": 61.0, "clearance": 0.10}
    rng = np.random.default_rng(1)
    batch = {k: rng.uniform(*rb.ranges[k], BATCH) for k in rb.input_names}

    log("fuzzy: building the same rule base in skfuzzy.control ...")
    system = build_skfuzzy(rb.spec)
    sim = ctrl.ControlSystemSimulation(system, cache=False)

    def sk_once() -> None:
        for k, v in point.items():
            sim.input[k] = v
        sim.compute()

    with warnings.catch_warnings():  # skfuzzy 0.5 uses a numpy call form that numpy 2 deprecates
        warnings.simplefilter("ignore", DeprecationWarning)
        sk_once()
        sk = _best_per_call(sk_once, calls=20, repeats=3)
    log(f"fuzzy: skfuzzy ControlSystemSimulation  {sk * 1e6:10.1f} us per inference")
    rb.infer(point)
    single = _best_per_call(lambda: rb.infer(point), calls=2000, repeats=5)
    log(f"fuzzy: RuleBase.infer                    {single * 1e6:10.1f} us per inference")
    rb.infer_batch(batch)
    batch_t = _best_per_call(lambda: rb.infer_batch(batch), calls=3, repeats=3)
    log(f"fuzzy: RuleBase.infer_batch ({BATCH} rows) {batch_t * 1e3:8.2f} ms = {batch_t / BATCH * 1e6:.3f} us per inference")
    res = rb.infer(point)
    return {
        "single_us": single * 1e6,
        "batch_us_per_inference": batch_t / BATCH * 1e6,
        "skfuzzy_single_us": sk * 1e6,
        "single_speedup": sk / single,
        "batch_speedup": sk / (batch_t / BATCH),
        "batch_rows": BATCH,
        "rules": len(rb.parsed),
        "output_samples": rb.spec.resolution,
        "table2_small_rotor": res.outputs,
    }
