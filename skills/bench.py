"""`arbench bench control`: one cylinder_insert control step on the iiwa, beside a casadi.conic baseline.

A step is everything the 1 kHz loop does: kinematics, the F/T input, the admittance targets, the
monitors, the QP, and the simulator (integration, held part, the contact query, the sensor).
The baseline runs the same loop in the same process with the same QP solved through casadi.conic
(qpOASES). The big rotor is grasped, brought to its bore, and the steps of its insertion are timed.
The contact query is timed in a second run (its timing wrapper would otherwise add to the step's figures);
`step_without_contact_us` is that run's step minus its query, step by step (the wrapper's own cost included).
The 10 s real-time factor is measured twice: with the compiled PegInHole contact kernel (the default) and
with the pure-Python contact model it replaced (`realtime_factor_python_contact`, the baseline).
The machine is shared, so each run is cut into WINDOWS consecutive windows and the quietest one's
median and p99 are reported (the median over all steps is there too).
"""
from __future__ import annotations

import contextlib
import gc
import os
import sys
import time
from typing import Any, Callable

import numpy as np

from skills.atomic import library as L
from skills.atomic.sequence import grasp_specs, insert_specs, run_chain
from skills.sim.cell import TABLE_II, compressor_cell, make_cell_sim

PART = "big_rotor"
STEPS = 4500
RTF_SECONDS = 10.0  # the simulated length of the real-time-factor runs
BASELINE = "casadi:qpoases"
MIN_TRAVEL = 1e-4  # m: every timed run must insert (the part approaches at ~10 mm/s; a loop that solves a wrong QP stands still)


class _TimedContact:
    """Wraps the contact model to time its queries (the rest of the step is ours)."""

    def __init__(self, model) -> None:
        self.model, self.ns = model, []

    def set_held(self, part):
        self.model.set_held(part)

    def step(self, T, twist, dt):
        t0 = time.perf_counter_ns()
        res = self.model.step(T, twist, dt)
        self.ns.append(time.perf_counter_ns() - t0)
        return res

    def __getattr__(self, name):
        return getattr(self.model, name)


def _at_the_bore(cell, qp_backend: str, compiled_contact: bool | None = None):
    cs = make_cell_sim(cell, compiled_contact=compiled_contact)
    cs.runner.qp_backend = "daqp"
    task = cell.insert_for(PART)
    tab = TABLE_II[PART]
    chain = run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame)
                      + insert_specs(task.task_frame, task.hole_frame, task.seat_depth, tab["insertion_force"],
                                     tab["dither_amplitude"])[:2])
    if not chain[-1].ok:
        raise RuntimeError(f"benchmark set-up failed at {chain[-1].skill}: {chain[-1].event}")
    cs.runner.qp_backend = qp_backend
    spec = L.cylinder_insert(task.task_frame, tab["insertion_force"], tab["dither_amplitude"], depth=task.seat_depth,
                             hole_frame=task.hole_frame)
    return cs, spec


@contextlib.contextmanager
def _stdout_to_stderr():
    """qpOASES prints its licence banner on stdout from C++; keep stdout clean for `--json`."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


WINDOWS = 3  # the run is cut into windows; the quietest one is reported (others share the 2 cores)


def _stats(ns: np.ndarray) -> dict[str, float]:
    """Median and p99 of the quietest of WINDOWS consecutive windows, and the median of all steps."""
    us = ns / 1e3
    windows = np.array_split(us, WINDOWS)
    best = min(windows, key=np.median)
    return {"median": round(float(np.median(best)), 2), "p99": round(float(np.percentile(best, 99)), 2),
            "median_all_steps": round(float(np.median(us)), 2)}


def _measure(cell, qp_backend: str, steps: int, clock=time.perf_counter_ns,
             time_contact: bool = False) -> tuple[dict, dict | None, float]:
    """Per-step times, and how far the held part travelled (m); with `time_contact` the contact queries are
    timed too (their wrapper's own overhead then lands in the step, so the step figures come from a run without it)."""
    cs, spec = _at_the_bore(cell, qp_backend)
    start = cs.sim.held_pose()[:3, 3].copy()
    timed = None
    if time_contact:
        timed = _TimedContact(cs.sim.contact)
        cs.sim.contact = timed
    ns = np.zeros(steps, dtype=np.int64)
    gc.collect()
    res = cs.runner.compile(spec).run(stop_on_event=False, duration=(steps - 1) * cs.sim.cfg.dt, step_ns=ns,
                                      clock=clock)
    if res.event != "max_duration" and not res.ok:
        raise RuntimeError(f"benchmark insertion failed ({qp_backend}): {res.event}")
    travel = float(np.linalg.norm(cs.sim.held_pose()[:3, 3] - start))
    if travel < MIN_TRAVEL:  # a loop that commands no motion is not the loop being timed
        raise RuntimeError(f"benchmark insertion with {qp_backend} moved the part {travel:.2e} m in {res.t:.2f} s")
    if timed is None:
        return _stats(ns), None, travel
    contact = np.array(timed.ns, dtype=np.int64)
    n = min(len(contact), len(ns))
    rest = _stats(ns[:n] - contact[:n])  # the step minus its own contact query, step by step
    return rest, _stats(contact), travel


def _realtime_factor(cell, seconds: float = RTF_SECONDS, compiled_contact: bool | None = None) -> tuple[float, float, str, bool]:
    """Simulated seconds per wall second, and per CPU second of this thread (immune to other load); the first
    event, and whether the C kernel stepped the contact pairs."""
    cs, spec = _at_the_bore(cell, "daqp", compiled_contact)
    compiled = cs.runner.compile(spec)
    gc.collect()  # start from a clean heap: the cyclic garbage of earlier runs would otherwise be collected in this one
    t0, c0 = time.perf_counter(), time.thread_time()
    res = compiled.run(stop_on_event=False, duration=seconds)
    wall, cpu = time.perf_counter() - t0, time.thread_time() - c0
    return seconds / wall, seconds / cpu, res.event, bool(cs.contact.compiled_pairs)


def _solvers(cell, n: int = 3000) -> dict[str, float]:
    """One captured cylinder_insert QP (7 variables, box bounds) through each candidate dense solver, µs."""
    import casadi
    import daqp
    import proxsuite
    import quadprog

    cs, spec = _at_the_bore(cell, "daqp")
    compiled = cs.runner.compile(spec)
    compiled.run(stop_on_event=False, duration=0.2)
    qp = compiled.clik.qp
    (H, f), A, nz = qp.dense(), qp.A.copy(), qp.n
    lo, hi, sense = qp.bl.copy(), qp.bu.copy(), qp.sense.copy()
    C = np.vstack([np.eye(nz), -np.eye(nz)]).T.copy()
    b = np.concatenate([lo[:nz], -hi[:nz]])
    px = proxsuite.proxqp.dense.QP(nz, 0, 0, True)
    px.init(H, f, None, None, None, None, None, lo[:nz], hi[:nz])
    conic = casadi.conic("b", "qpoases", {"h": casadi.Sparsity.dense(nz, nz), "a": casadi.Sparsity.dense(0, nz)},
                         {"printLevel": "none"})

    def proxsuite_solve():
        px.update(H=H, g=f, l_box=lo[:nz], u_box=hi[:nz])
        px.solve()

    from scipy.linalg.lapack import dposv

    cases = {"cholesky_interior": lambda: dposv(H, f),  # the controller's shortcut when no q̇ bound binds
             "daqp": lambda: daqp.solve(H, f, A, hi, lo, sense),
             "proxsuite_dense_warm": proxsuite_solve,
             "quadprog": lambda: quadprog.solve_qp(H, -f, C, b, 0),
             "casadi_conic_qpoases": lambda: conic(h=H, g=f, lbx=lo[:nz], ubx=hi[:nz])}
    out = {}
    for name, fn in cases.items():
        fn()
        t0 = time.perf_counter_ns()
        for _ in range(n):
            fn()
        out[name] = round((time.perf_counter_ns() - t0) / n / 1e3, 2)
    return out


def run(log: Callable[[str], None]) -> dict[str, Any]:
    log("control: building the compressor cell")
    cell = compressor_cell()
    log(f"control: a {RTF_SECONDS:g} s cylinder_insert at 1 kHz")
    rtf, rtf_cpu, event, kernel = _realtime_factor(cell, RTF_SECONDS)
    log(f"control:   {rtf:.1f}x real time by the wall clock, {rtf_cpu:.1f}x by CPU time (first event: {event})")
    log(f"control: the same {RTF_SECONDS:g} s with the pure-Python contact model (the previous approach, the baseline)")
    rtf_py, rtf_py_cpu, event_py, _ = _realtime_factor(cell, RTF_SECONDS, compiled_contact=False)
    log(f"control:   {rtf_py:.1f}x by the wall clock, {rtf_py_cpu:.1f}x by CPU time (first event: {event_py})")
    log(f"control: {STEPS} cylinder_insert steps with DAQP (condensed QP)")
    ours, _, travel = _measure(cell, "daqp", STEPS)
    rest, ours_contact, _ = _measure(cell, "daqp", STEPS, time_contact=True)
    log(f"control:   step median {ours['median']} µs, p99 {ours['p99']} µs (another run, the contact query "
        f"timed: query median {ours_contact['median']} µs, the rest of the step {rest['median']} µs)")
    cpu, _, _ = _measure(cell, "daqp", STEPS, clock=time.thread_time_ns)
    log(f"control:   the same in CPU time of this thread: median {cpu['median']} µs, p99 {cpu['p99']} µs")
    log(f"control: {STEPS // 3} steps with the same QP through casadi.conic ({BASELINE.split(':')[1]})")
    with _stdout_to_stderr():
        base, _, base_travel = _measure(cell, BASELINE, STEPS // 3)
    log(f"control:   step median {base['median']} µs, p99 {base['p99']} µs (the part moved {base_travel * 1e3:.1f} mm, "
        f"DAQP's run {travel * 1e3:.1f} mm in {STEPS} steps)")
    with _stdout_to_stderr():
        base_cpu, _, _ = _measure(cell, BASELINE, STEPS // 3, clock=time.thread_time_ns)
    log(f"control:   in CPU time: median {base_cpu['median']} µs, p99 {base_cpu['p99']} µs")
    with _stdout_to_stderr():
        solvers = _solvers(cell)
    log("control: the same QP per solver (µs per solve): " + ", ".join(f"{k} {v}" for k, v in solvers.items()))
    load = os.getloadavg()[0]
    log(f"control: load average during the run {load:.2f} on {os.cpu_count()} cores")
    return {
        "cylinder_insert_step_us": ours,
        "baseline_step_us": base,
        "travel_mm": {"cylinder_insert": round(travel * 1e3, 2), "baseline": round(base_travel * 1e3, 2)},
        "realtime_factor": round(rtf, 2),
        "cylinder_insert_step_cpu_us": cpu,
        "baseline_step_cpu_us": base_cpu,
        "realtime_factor_cpu": round(rtf_cpu, 2),
        "realtime_factor_python_contact": round(rtf_py, 2),
        "contact_kernel": "compiled" if kernel else "pure Python",
        "contact_query_us": ours_contact,
        "step_without_contact_us": rest,
        "qp_solve_us": solvers,
        "load_average": round(load, 2),
        "baseline": f"casadi.conic {BASELINE.split(':')[1]}, same loop, same process",
    }
