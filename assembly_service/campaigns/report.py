"""The campaign report: success with its 95 % Wilson interval (overall and per task), counts per failure event,
the capture range (success against the perturbation size) and the force traces of the failures.

`summarize` is pure (records in, a JSON-ready dict out); `write_report` adds the plots and summary.json.
"""
from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from assembly_service.campaigns.record import TrialRecord
from assembly_service.campaigns.stats import count_events, rate
from fuzzy.io import replace_atomically, write_atomic

MAX_TRACES = 30  # failure traces drawn in one plot


def capture_range(records: list[TrialRecord], key: str = "presentation_mm", bins: int = 8) -> list[dict[str, Any]]:
    """Success per error size: grouped by the swept range `params[key]` when the campaign swept it, otherwise
    by the drawn lateral error's magnitude in `bins` equal bins."""
    if records and all(key in r.params for r in records):
        groups: dict[float, list[bool]] = defaultdict(list)
        for r in records:
            groups[float(r.params[key])].append(r.success)
        return [{"size_mm": size, **rate(v)} for size, v in sorted(groups.items())]
    sizes = np.array([r.perturbation_size_mm for r in records])
    if not len(sizes) or sizes.max() <= 0:
        return [{"size_mm": 0.0, **rate(r.success for r in records)}] if records else []
    edges = np.linspace(0.0, float(sizes.max()) * (1 + 1e-9), bins + 1)
    out = []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = [r.success for r, s in zip(records, sizes) if lo <= s < hi]
        if inside:
            out.append({"size_mm": float((lo + hi) / 2), **rate(inside)})
    return out


def fifty_percent_size(curve: list[dict[str, Any]]) -> float | None:
    """Where success first drops below 50 %, interpolated linearly between the sizes either side (None if never)."""
    for prev, cur in zip([None] + curve[:-1], curve):
        if cur["success_rate"] < 0.5:
            if prev is None:
                return cur["size_mm"]
            a, b = prev["success_rate"], cur["success_rate"]
            return prev["size_mm"] + (a - 0.5) / (a - b) * (cur["size_mm"] - prev["size_mm"])
    return None


def summarize(records: list[TrialRecord]) -> dict[str, Any]:
    per_task: dict[str, list[bool]] = defaultdict(list)
    for r in records:
        for t in r.tasks:
            if t.status != "skipped":
                per_task[t.task].append(t.status == "succeeded")
    curve = capture_range(records)
    return {"overall": rate(r.success for r in records), "tasks": {k: rate(v) for k, v in per_task.items()},
            "by_event": count_events(r.event for r in records),
            "capture_range": curve, "capture_50_mm": fifty_percent_size(curve)}


def _save(fig, path: Path) -> None:
    import matplotlib.pyplot as plt

    try:
        replace_atomically(path, lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    finally:
        plt.close(fig)


def plot_capture_range(curve: list[dict[str, Any]], path: Path, title: str = "capture range") -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [c["size_mm"] for c in curve]
    y = [c["success_rate"] for c in curve]
    err = [[max(0.0, c["success_rate"] - c["wilson95_low"]) for c in curve],
           [max(0.0, c["wilson95_high"] - c["success_rate"]) for c in curve]]
    fig, ax = plt.subplots(figsize=(6, 3.6))
    ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label="success (95 % Wilson interval)")
    ax.axhline(0.5, color="grey", linestyle=":", linewidth=1)
    ax.set(xlabel="presentation error (mm)", ylabel="success rate", ylim=(-0.02, 1.02), title=title)
    ax.legend(loc="lower left")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    return path


def plot_failure_forces(records: list[TrialRecord], path: Path) -> Path | None:
    traces = [(r, t) for r in records for t in r.tasks if t.trace is not None][:MAX_TRACES]
    if not traces:
        return None
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4))
    events = sorted({t.event or "?" for _, t in traces})
    colours = {e: plt.cm.tab10(i % 10) for i, e in enumerate(events)}
    for r, t in traces:
        ax.plot(t.trace.t, t.trace.fz, color=colours[t.event or "?"], alpha=0.6, linewidth=0.8)
    for e in events:
        ax.plot([], [], color=colours[e], label=e)
    ax.set(xlabel="time in the failing skill (s)", ylabel="F_z, task frame (N)",
           title=f"force traces of {len(traces)} failures")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    return path


def write_report(records: list[TrialRecord], out_dir: str | Path) -> dict[str, Any]:
    """summary.json, capture_range.png and (when any trial failed) failure_forces.png in `out_dir`."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    summary = summarize(records)
    files = {"summary": str(out / "summary.json")}
    if summary["capture_range"]:
        files["capture_range"] = str(plot_capture_range(summary["capture_range"], out / "capture_range.png"))
    forces = plot_failure_forces(records, out / "failure_forces.png")
    if forces is not None:
        files["failure_forces"] = str(forces)
    summary["files"] = files
    write_atomic(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    return summary
