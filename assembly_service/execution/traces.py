"""An execution's traces from its 50 Hz samples: CSV or JSON rows, and the force plot of paper 4's Fig. 7."""
from __future__ import annotations

import csv
import io
from collections.abc import Iterable

import numpy as np

COLUMNS = (["t", "task", "state", "held", "gripper_width"] + [f"q{i}" for i in range(1, 8)]
           + ["fx", "fy", "fz", "tx", "ty", "tz", "fz_setpoint"])


def rows(records: Iterable[dict]) -> list[dict]:
    out = []
    for r in records:
        if r.get("kind") != "sample":
            continue
        row = {"t": r["t"], "task": r["task"], "state": r["state"], "held": r["held"],
               "gripper_width": r["gripper_width"]}
        row |= {f"q{i + 1}": q for i, q in enumerate(r["q"])}
        row |= dict(zip(("fx", "fy", "fz", "tx", "ty", "tz"), r["wrench_task"]))
        row["fz_setpoint"] = None if r["setpoint"] is None else r["setpoint"][2]
        out.append(row)
    return out


def to_csv(table: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(table)
    return buf.getvalue()


def force_plot_png(records: list[dict]) -> bytes:
    """Per insertion (samples with a force setpoint): F_z against its setpoint, and the velocity along the
    task axis (the held part's descent), over time from the insertion's start (paper 4, Fig. 7)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    samples = [r for r in records if r.get("kind") == "sample" and r["setpoint"] is not None and r["held"]]
    runs: dict[tuple, list[dict]] = {}
    for r in samples:
        runs.setdefault((r["task"], r["state"]), []).append(r)
    fig, (ax_f, ax_v) = plt.subplots(2, 1, sharex=True, figsize=(7.5, 5.5))
    for (task, _), rs in runs.items():
        t = np.array([r["t"] for r in rs])
        t = t - t[0]
        fz = np.array([r["wrench_task"][2] for r in rs])
        z = np.array([r["parts"][r["held"]]["xyz"][2] for r in rs])
        v = np.gradient(-z, t) * 1e3 if len(t) > 1 else np.zeros_like(t)
        line, = ax_f.plot(t, fz, label=f"{task}: measured $F_z$")
        ax_f.axhline(rs[0]["setpoint"][2], color=line.get_color(), ls="--", lw=1,
                     label=f"{task}: setpoint {rs[0]['setpoint'][2]:.1f} N")
        ax_v.plot(t, v, color=line.get_color(), label=task)
    ax_f.set_ylabel("force along task z [N]")
    ax_v.set_ylabel("insertion velocity [mm/s]")
    ax_v.set_xlabel("time from the insertion's start [s]")
    if runs:
        ax_f.legend(loc="best", fontsize=8)
        ax_v.legend(loc="best", fontsize=8)
    else:
        ax_f.text(0.5, 0.5, "no force-controlled insertion in this execution", ha="center", transform=ax_f.transAxes)
    fig.suptitle("cylinder_insert: force and velocity (cf. paper 4, Fig. 7)")
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    plt.close(fig)
    return buf.getvalue()
