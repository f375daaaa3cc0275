"""Robustness: the whole plan under part-presentation errors (uniform within the bounds) with μ ±30 %, and the
capture range, success against the size of the presentation error swept from 0 to 4 mm."""
from __future__ import annotations

import json
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np

from assembly_service.campaigns.record import TrialRecord
from assembly_service.campaigns.report import capture_range, fifty_percent_size, plot_capture_range, write_report
from assembly_service.campaigns.runner import run_campaign
from assembly_service.campaigns.spec import CampaignSpec, Perturbation
from assembly_service.campaigns.stats import count_events, rate
from fuzzy.io import write_atomic

CAPTURE_SIZES_MM = (0.0, 1.0, 2.0, 3.0, 4.0)


def robustness_spec(assembly: str, runs: int, perturbation: Perturbation, seed: int) -> CampaignSpec:
    return CampaignSpec(name=f"robustness-{assembly}", kind="plan", assembly=assembly, trials=runs, seed=seed,
                        perturbation=perturbation, params={"assembly": assembly})


def capture_spec(assembly: str, runs_per_size: int, perturbation: Perturbation, seed: int,
                 sizes_mm: tuple[float, ...] = CAPTURE_SIZES_MM) -> CampaignSpec:
    # the repetition outermost: every size is run once before any is run twice, so a sweep stopped early still
    # covers the whole range
    return CampaignSpec(name=f"capture-{assembly}", kind="plan", assembly=assembly, trials=1,
                        seed=seed + 1, perturbation=perturbation, params={"assembly": assembly},
                        grid={"repeat": list(range(runs_per_size)), "presentation_mm": list(sizes_mm)})


def figures(records: list[TrialRecord], perturbation: Perturbation) -> dict[str, Any]:
    r = rate(rec.success for rec in records)
    return {"runs": r["n"], "successes": r["successes"], "success_rate": r["success_rate"],
            "wilson95_low": r["wilson95_low"], "wilson95_high": r["wilson95_high"],
            "by_event": count_events(rec.event for rec in records),
            "perturbation": perturbation.model_dump(exclude_defaults=False),
            "attempts_per_run": sum(rec.attempts for rec in records) / max(1, len(records)),
            "verified": verified_figures(records), "pose_error_mm": pose_error_figures(records)}


def verified_figures(records: list[TrialRecord]) -> dict[str, Any]:
    """Runs whose every scored part ended within its acceptance tolerance (the executor's `verified`): stricter
    than success, which is the machines' own outcome (seated, set down); records without `verified` are left out."""
    scored = [rec for rec in records if rec.success and all(t.verified is not None for t in rec.tasks)]
    r = rate(all(t.verified for t in rec.tasks) for rec in scored)
    return {"runs": r["n"], "verified": r["successes"], "rate": r["success_rate"], "wilson95_low": r["wilson95_low"],
            "by_task": {task: sum(1 for rec in scored for t in rec.tasks if t.task == task and t.verified)
                        for task in dict.fromkeys(t.task for rec in scored for t in rec.tasks)}}


def pose_error_figures(records: list[TrialRecord]) -> dict[str, dict[str, float]]:
    """Per task, the final position error against CAD of the succeeded tasks: median, 95th percentile, max (mm)."""
    errors: dict[str, list[float]] = {}
    for rec in records:
        for t in rec.tasks:
            if t.status == "succeeded" and t.pose_error is not None:
                errors.setdefault(t.task, []).append(t.pose_error.position_m * 1000)
    return {task: {"median": round(float(np.median(v)), 4), "p95": round(float(np.percentile(v, 95)), 4),
                   "max": round(max(v), 4), "n": len(v)} for task, v in errors.items()}


def run_robustness(assembly: str, runs: int, perturbation: Perturbation, seed: int, out_dir: Path,
                   executor: Executor, slots: int, capture_runs: int = 0, progress: bool = True) -> dict[str, Any]:
    out_dir.mkdir(parents=True, exist_ok=True)
    spec = robustness_spec(assembly, runs, perturbation, seed)
    records = run_campaign(spec, out_dir / "robustness.jsonl", executor, slots, progress)
    doc = figures(records, perturbation)
    doc["report"] = write_report(records, out_dir / "report")["files"]
    if capture_runs:
        cap = run_campaign(capture_spec(assembly, capture_runs, perturbation, seed), out_dir / "capture.jsonl",
                           executor, slots, progress)
        curve = capture_range(cap)
        doc["capture_range"] = curve
        doc["capture_50_mm"] = fifty_percent_size(curve)
        doc["capture_plot"] = str(plot_capture_range(curve, out_dir / "capture_range.png",
                                                     title=f"{assembly}: success against presentation error"))
    doc["results"] = str(out_dir / "robustness.jsonl")
    write_atomic(out_dir / "robustness.json", json.dumps(doc, indent=2) + "\n")
    return doc
