"""Record the big-rotor insertion like paper 4's Fig. 7: guarded approach, cylinder_insert, rest at the bottom.

    .venv/bin/python -m skills.atomic.trace docs/     # writes insertion_bigrotor.csv and .png

Table II parameters (−33.5 N, 1.33 N m), the compressor package's geometry, F/T noise on a fixed seed.
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path
from typing import Callable

import numpy as np

from skills.atomic import library as L
from skills.atomic.runner import LOG_COLUMNS
from skills.atomic.sequence import grasp_specs, insert_specs, run_chain
from skills.sim.cell import TABLE_II, compressor_cell, make_cell_sim

PART = "big_rotor"
SETTLE = 2.5  # s at the bottom, as the paper stayed in cylinder_insert "to verify the dithering"
CSV_COLUMNS = ["t", "skill", "fx", "fy", "fz", "tx", "ty", "tz", "vz", "fz_des", "depth"]


def record(seed: int = 7) -> tuple[list[str], np.ndarray, dict[str, float]]:
    """Rows (skill name, numbers) of the guarded approach and the insertion, and the event times."""
    from skills.sim.simulator import SimConfig

    cell = compressor_cell()
    cs = make_cell_sim(cell, SimConfig(seed=seed), sensor_noise=(0.3, 0.01))
    task = cell.insert_for(PART)
    tab = TABLE_II[PART]
    pre, guarded, _ = insert_specs(task.task_frame, task.hole_frame, task.seat_depth, tab["insertion_force"],
                                   tab["dither_amplitude"])
    chain = run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame) + [pre])
    if not chain[-1].ok:
        raise RuntimeError(f"set-up failed at {chain[-1].skill}: {chain[-1].event}")
    g = cs.runner.run(guarded)
    insert = L.cylinder_insert(task.task_frame, tab["insertion_force"], tab["dither_amplitude"], depth=task.seat_depth,
                               hole_frame=task.hole_frame)
    # how long the insertion takes is what we measure; run it with a generous bound and cut SETTLE after
    ins = cs.runner.run(insert, stop_on_event=False, duration=20.0)
    t_in = ins.t
    keep = ins.column("t") <= t_in + SETTLE
    logs = [("guarded_cartesian", g.log), ("cylinder_insert", ins.log[keep])]
    names, rows, t0 = [], [], 0.0
    idx = [LOG_COLUMNS.index(c) for c in ("fx", "fy", "fz", "tx", "ty", "tz", "vz", "fz_des", "depth")]
    for name, log in logs:
        for r in log:
            names.append(name)
            rows.append([t0 + r[0], *r[idx]])
        t0 += log[-1, 0] + cs.sim.cfg.dt
    events = {"contact": g.t, "inserted": g.t + cs.sim.cfg.dt + t_in, "guarded_event": g.event, "insert_event": ins.event}
    return names, np.array(rows), events


def write(out_dir: Path) -> tuple[Path, Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names, data, ev = record()
    out_dir = Path(out_dir)
    csv_path, png_path = out_dir / "insertion_bigrotor.csv", out_dir / "insertion_bigrotor.png"
    lines = [",".join(CSV_COLUMNS)]
    for name, r in zip(names, data):
        lines.append(",".join([f"{r[0]:.4f}", name] + [f"{v:.5g}" for v in r[1:]]))
    text = "\n".join(lines) + "\n"
    _write_atomic(csv_path, lambda tmp: tmp.write_text(text))

    t = data[:, 0]
    fig, axes = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    for i, lab in enumerate(("$F_x$", "$F_y$", "$F_z$")):
        axes[0].plot(t, data[:, 1 + i], lw=0.8, label=lab)
    axes[0].plot(t, data[:, 8], "k--", lw=0.8, label="$F_{z,des}$")
    axes[0].set_ylabel("force (N)")
    for i, lab in enumerate(("$T_x$", "$T_y$", "$T_z$")):
        axes[1].plot(t, data[:, 4 + i], lw=0.8, label=lab)
    axes[1].set_ylabel("torque (N m)")
    axes[2].plot(t, data[:, 7] * 1000, lw=0.8, label="$v_z$")
    axes[2].set_ylabel("velocity (mm/s)")
    axes[2].set_xlabel("time (s)")
    for ax in axes:
        for x, lab in ((ev["contact"], "contact: guarded → insert"), (ev["inserted"], "bottom")):
            ax.axvline(x, color="grey", lw=0.6, ls=":")
        ax.legend(loc="upper right", fontsize=8, ncol=4)
        ax.grid(alpha=0.3)
    axes[0].set_title("big rotor insertion, task frame (z into the bore): Table II F_z,des = −33.5 N, dither 1.33 N m")
    fig.tight_layout()
    try:
        _write_atomic(png_path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"))
    finally:
        plt.close(fig)
    return csv_path, png_path


def _write_atomic(path: Path, write: Callable[[Path], object]) -> None:
    """`write(tmp)` fills a temporary file beside `path`, which then replaces it: a reader never sees half a
    file, and a failed write leaves neither a half file nor the temporary one."""
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


if __name__ == "__main__":
    for p in write(Path(sys.argv[1] if len(sys.argv) > 1 else "docs")):
        print(p)
