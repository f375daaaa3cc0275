"""Tuning the insertion rule base from simulated trials (paper 4's loop, closed in simulation).

1. Sweep the insertion force and the dither amplitude on every training geometry (insertion trials).
2. Score each cell: the time to seat, with a failure, a jam and a peak force over the part's limit heavily
   penalised; the best cell of each geometry is its target.
3. Fit the rule base's output sets to the targets with fuzzy.tuning (bounded least squares).
4. Run the hand and the tuned base on held-out geometries, paired (the same perturbation draws for both).
"""
from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field

from assembly_service.campaigns.record import TrialRecord
from assembly_service.campaigns.runner import run_campaign
from assembly_service.campaigns.spec import CampaignSpec, Geometry, Perturbation
from assembly_service.campaigns.stats import rate
from fuzzy import RuleBase, RuleBaseSpec, dump_yaml, insertion_rulebase
from fuzzy.io import write_atomic
from fuzzy.tuning import fit

DEFAULT_SPEC = Path(__file__).with_name("specs") / "tuning.yaml"
REPO_ROOT = Path(__file__).resolve().parents[2]
FAILURE_PENALTY_S = 60.0      # added to the timeout for a trial that did not seat
JAM_PENALTY_S = 60.0          # again, when it jammed or tipped (the part may be damaged)
FORCE_PENALTY_S_PER_N = 5.0   # per newton of peak force above the part's limit
JAM_EVENTS = {"stalled", "jammed", "tipped"}
OUTPUTS = ("insertion_force", "dither_amplitude")
FIT_EVALUATIONS = 60


class TuningSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = "insertion-tuning"
    seed: int = Field(0, ge=0)
    trials: int = Field(1, ge=1, description="repetitions of each (geometry, force, dither) cell")
    perturbation: Perturbation = Perturbation()
    hand_error_mm: float = Field(0.0, ge=0, description="the peg's lateral error in the hand, ± per axis, mm")
    hand_error_deg: float = Field(0.0, ge=0, description="the peg's tilt in the hand, ± about x and y, degrees")
    peak_force_limit_n: float = Field(gt=0, description="the largest axial load the part may see")
    timeout_s: float = Field(20.0, gt=0)
    forces: list[float] = Field(min_length=1)
    dithers: list[float] = Field(min_length=1)
    evaluation_trials: int = Field(1, ge=1, description="repetitions of each held-out geometry per base")
    geometries: list[Geometry] = Field(min_length=2)
    holdout: list[Geometry] = Field(min_length=1)

    def sweep(self) -> CampaignSpec:
        return CampaignSpec(name=f"{self.name}-sweep", kind="insertion", trials=self.trials, seed=self.seed,
                            perturbation=self.perturbation, geometries=self.geometries, paired=True,
                            grid={"insertion_force": self.forces, "dither_amplitude": self.dithers},
                            params=self._shared())

    def evaluation(self, process: dict[str, dict[str, dict[str, float]]]) -> CampaignSpec:
        return CampaignSpec(name=f"{self.name}-holdout", kind="insertion", trials=self.evaluation_trials,
                            seed=self.seed + 1, perturbation=self.perturbation, geometries=self.holdout, paired=True,
                            grid={"rulebase": ["hand", "tuned"]}, params={**self._shared(), "process": process})

    def _shared(self) -> dict[str, float]:
        return {"timeout_s": self.timeout_s, "hand_error_mm": self.hand_error_mm, "hand_error_deg": self.hand_error_deg}


def load_tuning_spec(path: str | Path = DEFAULT_SPEC) -> TuningSpec:
    return TuningSpec.model_validate(yaml.safe_load(Path(path).read_text()))


def score(record: TrialRecord, limit_n: float, timeout_s: float) -> float:
    """Seconds: the time to seat, or the timeout plus penalties for a failure, a jam, and force over the limit."""
    task = record.tasks[0]
    s = task.duration_s if record.success else timeout_s + FAILURE_PENALTY_S
    if record.event in JAM_EVENTS:
        s += JAM_PENALTY_S
    return s + FORCE_PENALTY_S_PER_N * max(0.0, task.peak_force_n - limit_n)


def targets(records: list[TrialRecord], limit_n: float, timeout_s: float) -> dict[str, dict[str, Any]]:
    """Per geometry, the (force, dither) cell with the lowest mean score (ties: the gentler cell)."""
    cells: dict[tuple[str, float, float], list[float]] = defaultdict(list)
    shapes: dict[str, dict[str, Any]] = {}
    for r in records:
        g = r.params["geometry"]
        shapes[g["name"]] = g
        cells[(g["name"], float(r.params["insertion_force"]), float(r.params["dither_amplitude"]))].append(
            score(r, limit_n, timeout_s))
    best: dict[str, dict[str, Any]] = {}
    for (name, force, dither), scores in sorted(cells.items(), key=lambda kv: (-kv[0][1], kv[0][2])):
        mean = float(np.mean(scores))
        if name not in best or mean < best[name]["score_s"] - 1e-9:
            best[name] = {**shapes[name], "insertion_force": force, "dither_amplitude": dither, "score_s": mean}
    return best


def fit_targets(hand: RuleBaseSpec, best: dict[str, dict[str, Any]]) -> tuple[RuleBaseSpec, dict[str, Any]]:
    """The hand base's output sets fitted to the targets (inputs and rules unchanged)."""
    rows = list(best.values())
    data = {"length": np.array([r["length_mm"] for r in rows], dtype=float),
            "diameter": np.array([r["diameter_mm"] for r in rows], dtype=float),
            "clearance": np.array([r["clearance_mm"] for r in rows], dtype=float),
            **{o: np.array([r[o] for r in rows], dtype=float) for o in OUTPUTS}}
    # each evaluation compiles a rule base (~20 ms) and the Jacobian takes one per parameter: 60 is ~20 s
    tuned, report = fit(hand, data, variables=list(OUTPUTS), regularization=1e-3, max_evaluations=FIT_EVALUATIONS,
                        tolerance=1e-6)
    return tuned, report.to_dict()


def process_table(geometries: list[Geometry], bases: dict[str, RuleBase]) -> dict[str, dict[str, dict[str, float]]]:
    """geometry name -> base name -> inferred {insertion_force, dither_amplitude}."""
    return {g.name: {b: {k: float(v) for k, v in rb.infer(g.inputs(), clamp=True).outputs.items()}
                     for b, rb in bases.items()} for g in geometries}


def compare(records: list[TrialRecord]) -> dict[str, dict[str, float | None]]:
    by_base: dict[str, list[TrialRecord]] = defaultdict(list)
    for r in records:
        by_base[r.params["rulebase"]].append(r)
    times = {b: [r.tasks[0].duration_s for r in rs if r.success] for b, rs in by_base.items()}
    return {"mean_time_to_seat_s": {b: (float(np.mean(t)) if t else None) for b, t in times.items()},
            "success_rate": {b: rate(r.success for r in rs)["success_rate"] for b, rs in by_base.items()}}


def _shown(path: Path) -> str:
    """A path as the repository names it when it is inside the repository."""
    try:
        return path.resolve().relative_to(REPO_ROOT).as_posix()
    except ValueError:
        return path.as_posix()


def provenance_header(spec_path: Path, spec: TuningSpec, n_trials: int, fit_report: dict[str, Any]) -> str:
    lines = ["# Tuned from simulated trials by `arbench campaign tuning` (assembly_service/campaigns/tuning.py).",
             f"# Campaign spec: {_shown(spec_path)} (name {spec.name!r}, seed {spec.seed}).",
             f"# Trials: {n_trials} ({len(spec.geometries)} training geometries x {len(spec.forces)} forces x "
             f"{len(spec.dithers)} dithers x {spec.trials}, plus {len(spec.holdout)} held-out geometries x 2 bases x "
             f"{spec.evaluation_trials}).",
             "# Only the output sets were fitted (fuzzy.tuning.fit on the best cell per geometry); inputs and rules "
             "are the hand base's.",
             f"# Fit RMS before -> after: " + ", ".join(
                 f"{k} {fit_report['rmse_before'][k]:.3g} -> {fit_report['rmse_after'][k]:.3g}" for k in OUTPUTS),
             "# The planner keeps the hand base (fuzzy/insertion.yaml) unless the cell configuration names this one."]
    return "\n".join(lines) + "\n"


def run_tuning(spec: TuningSpec, out_dir: Path, executor: Executor, slots: int, rulebase_out: Path,
               spec_path: Path = DEFAULT_SPEC, progress: bool = True,
               log: Callable[[str], None] = lambda _: None) -> dict[str, Any]:
    out_dir.mkdir(parents=True, exist_ok=True)
    sweep = spec.sweep()
    log(f"sweep: {len(sweep.expand())} insertion trials on {len(spec.geometries)} geometries")
    sweep_records = run_campaign(sweep, out_dir / "sweep.jsonl", executor, slots, progress)
    best = targets(sweep_records, spec.peak_force_limit_n, spec.timeout_s)
    hand = insertion_rulebase()
    tuned_spec, fit_report = fit_targets(hand.spec, best)
    tuned_spec = tuned_spec.model_copy(update={
        "name": "insertion_tuned",
        "description": f"The insertion rule base with its output sets fitted to simulated trials ({spec.name}, "
                       f"seed {spec.seed}); see the header."})
    evaluation = spec.evaluation(process_table(spec.holdout, {"hand": hand, "tuned": RuleBase(tuned_spec)}))
    log(f"held-out: {len(evaluation.expand())} insertion trials, hand and tuned base on the same draws")
    eval_records = run_campaign(evaluation, out_dir / "holdout.jsonl", executor, slots, progress)
    n_trials = len(sweep_records) + len(eval_records)
    rulebase_out = Path(rulebase_out)
    write_atomic(rulebase_out, provenance_header(spec_path, spec, n_trials, fit_report) + dump_yaml(tuned_spec))
    doc = {"trials": n_trials, "geometries": list(best.values()), "tuned_rulebase": str(rulebase_out),
           "holdout_geometries": [g.model_dump() for g in spec.holdout], **compare(eval_records),
           "holdout_process": evaluation.params["process"], "fit": fit_report, "spec": str(spec_path),
           "seed": spec.seed, "peak_force_limit_n": spec.peak_force_limit_n,
           "results": {"sweep": str(out_dir / "sweep.jsonl"), "holdout": str(out_dir / "holdout.jsonl")},
           "note": "success_rate and mean_time_to_seat_s are over the held-out trials; the time is over the seated ones"}
    write_atomic(out_dir / "tuning.json", json.dumps(doc, indent=2) + "\n")
    return doc
