"""Records (COMMON interface 3) from a real simulator run, for developing the viewer before the executor.

Runs the compressor cell's grasp-and-insert chain of atomic skills and samples the simulator at 50 Hz
of sim time. Temporary: the viewer's tests move to the executor's record stream once it is merged.
"""
from __future__ import annotations

from typing import Any, Iterator

import numpy as np

from skills.atomic.sequence import grasp_specs, insert_specs
from skills.sim.cell import TABLE_II, compressor_cell, make_cell_sim
from skills.world import matrix_to_wxyz

SAMPLE_EVERY = 20  # control steps (1 ms) per sample: 50 Hz


def simulated_records(task_name: str = "insert_littlerotor") -> Iterator[dict[str, Any]]:
    cell = compressor_cell()
    cs = make_cell_sim(cell)
    task = cell.inserts[task_name]
    prm = TABLE_II[task.part]
    specs = grasp_specs(cell.world, task.grasp_frame) + insert_specs(
        task.task_frame, task.hole_frame, task.depth, prm["insertion_force"], prm["dither_amplitude"])
    sim, runner = cs.sim, cs.runner
    seq = iter(range(10**9))
    out: list[dict[str, Any]] = []
    t0 = [0.0]
    state = [""]
    step = sim.step
    count = [0]

    def sample() -> dict[str, Any]:
        live = getattr(sampled_step, "skill", None)
        w = list(map(float, live.ctx.w_task)) if live is not None and live.task_frame is not None else [0.0] * 6
        sp = list(map(float, live.w_des)) if live is not None and getattr(live, "admittance", None) else None
        contacts = []
        res = sim.last_contact if sim.held else None
        for c in getattr(res, "contacts", None) or []:
            contacts.append({"point": [float(v) for v in c.point], "force": [float(v) for v in c.force]})
        return {"kind": "sample", "seq": next(seq), "t": round(t0[0] + sim.t, 6), "task": task_name, "state": state[0],
                "q": sim.q.tolist(), "gripper_width": float(sim.gripper.opening), "held": sim.held,
                "parts": {n: {"xyz": T[:3, 3].tolist(), "wxyz": matrix_to_wxyz(T[:3, :3])} for n, T in sim.part_pose.items()},
                "wrench_task": w, "setpoint": sp, "contacts": contacts}

    def sampled_step(qd: np.ndarray) -> None:
        step(qd)
        count[0] += 1
        if count[0] % SAMPLE_EVERY == 0:
            out.append(sample())

    sim.step = sampled_step
    yield {"kind": "status", "seq": next(seq), "status": "running"}
    for spec in specs:
        state[0] = spec.name
        yield {"kind": "event", "seq": next(seq), "t": sim.t, "task": task_name, "state": spec.name,
               "event": "state_entered", "values": {}}
        compiled = runner.compile(spec)
        sampled_step.skill = compiled
        result = compiled.run()
        yield from out
        out.clear()
        yield {"kind": "event", "seq": next(seq), "t": sim.t, "task": task_name, "state": spec.name,
               "event": result.event, "values": {"outcome": result.outcome}}
        if not result.ok:
            yield {"kind": "status", "seq": next(seq), "status": "failed"}
            return
    yield {"kind": "event", "seq": next(seq), "t": sim.t, "task": task_name, "state": None,
           "event": "task_succeeded", "values": {}}
    yield {"kind": "status", "seq": next(seq), "status": "succeeded"}
