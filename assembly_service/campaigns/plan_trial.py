"""The plan trial: a whole plan run by the executor on the simulated cell, under one draw of a scenario.

The plan is made once per worker process from the named sample assembly (planning is deterministic), the
world model is the belief, and the scenario (skills.scenario) perturbs only the simulator's truth. The executor
runs with the planner's recovery policy (re-localise with the camera, retry with less force and more dither,
the alternative skill), after a localisation step: the camera locates each presented part before the run
(`localise`, on by default). Nothing here reads the truth except the scoring the executor does at the end.
"""
from __future__ import annotations

import functools
import math
from pathlib import Path
from typing import Any

import numpy as np

from assembly_service.campaigns.record import Attempt, ForceTrace, PoseError, TaskRecord, TrialRecord
from assembly_service.campaigns.spec import TrialInput
from assembly_service.execution.recovery import recovery_policy
from assembly_service.execution.tasks import HOME_Q, execution_tasks
from assembly_service.execution.world import world_model
from assembly_service.planning import load_package_dir, make_plan, precedence_graph
from skills.executor import Executor
from skills.scenario import Scenario

SAMPLES = Path(__file__).resolve().parents[2] / "cad_samples"
MAX_ATTEMPTS = 3
TRACE_POINTS = 250


@functools.lru_cache(maxsize=2)
def planned(assembly: str):
    """(package, plan, belief world) of a committed sample assembly, planned once per process."""
    package_dir = SAMPLES / assembly / "package"
    if not (package_dir / "assembly.json").is_file():
        raise ValueError(f"assembly {assembly!r}: no sample package at {package_dir}")
    pkg, meshes = load_package_dir(package_dir)
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes))
    return pkg, plan, world_model(pkg, plan.cell, package_dir)


def scenario_for(trial: TrialInput) -> Scenario:
    """The trial's scenario: the campaign's ranges, with a swept `presentation_mm`/`presentation_deg` if any."""
    swept = {k: float(trial.params[k]) for k in ("presentation_mm", "presentation_deg") if k in trial.params}
    return Scenario(seed=trial.seed, ranges=trial.perturbation.model_copy(update=swept))


def _presentation_mm(sampled: dict[str, Any], parts: set[str]) -> float:
    """The largest drawn lateral presentation error of the parts the trial moves, mm."""
    drawn = sampled.get("parts", {})
    return max((math.hypot(d["dx_m"], d["dy_m"]) * 1000 for p, d in drawn.items() if p in parts), default=0.0)


def localise_presented(ex: Executor, parts: list[str]) -> None:
    """The cell's vision step before the run: the camera (its own noise) locates each part on its presentation,
    the mean of a few views, as a re-localisation does, and the estimate becomes the belief the grasps resolve
    against (never the simulator's truth)."""
    for part in dict.fromkeys(parts):
        ex.relocalise(part)


def _task_samples(samples: list[dict], task: str) -> list[dict]:
    return [s for s in samples if s.get("task") == task]


def _trace(samples: list[dict], setpoint: float | None) -> ForceTrace | None:
    """The axial force over the failed task's last attempt (its samples since the last machine start)."""
    if not samples:
        return None
    step = max(1, len(samples) // TRACE_POINTS)
    t0 = samples[0]["t"]
    return ForceTrace(t=[round(s["t"] - t0, 3) for s in samples[::step]],
                      fz=[round(s["wrench_task"][2], 3) for s in samples[::step]], setpoint=setpoint)


def run_plan_trial(trial: TrialInput) -> TrialRecord:
    """Run the whole plan once (see the module docstring); a pure function of the trial input."""
    pkg, plan, world = planned(str(trial.params["assembly"]))
    only = trial.params.get("tasks")  # a subset of the plan's tasks (in plan order), e.g. for a short test
    to_run = [t for t in execution_tasks(pkg, plan) if only is None or t.task.split(":")[0] in only]
    ex = Executor(world, to_run, HOME_Q, seed=trial.seed, scenario=scenario_for(trial),
                  recover=recovery_policy(plan), max_attempts=int(trial.params.get("max_attempts", MAX_ATTEMPTS)))
    if trial.params.get("localise", True):
        localise_presented(ex, [t.moving_part for t in to_run])
    ex.run()
    samples, events = ex.stream.snapshot("sample"), ex.stream.snapshot("event")
    tasks, first_failure = [], None
    for outcome in ex.plan_outcomes():
        mine = _task_samples(samples, outcome.task)
        # the 50 Hz samples, and the axial force each state ended with (a guarded stop lasts less than a sample)
        peak = max([float(np.linalg.norm(s["wrench_task"][:3])) for s in mine]
                   + [abs(float(e["values"]["force_z"])) for e in _task_samples(events, outcome.task)
                      if "force_z" in e.get("values", {})], default=0.0)
        attempts = [Attempt(event=str(a.get("event") or a.get("end_state")), ok=a.get("end_state") == "done",
                            reason=str(a.get("why", "")), params={"recovery": a.get("recovery"),
                                                                  "composed_skill": a.get("composed_skill")})
                    for a in outcome.attempts]
        failed = outcome.status != "succeeded"
        event = None
        if failed and outcome.attempts:
            last = outcome.attempts[-1]
            event = str(last.get("event") or last.get("end_state"))
            first_failure = first_failure or event
        status = "succeeded" if not failed else ("failed" if outcome.attempts else "skipped")
        pe = outcome.pose_error
        tasks.append(TaskRecord(task=outcome.task, status=status, event=event, duration_s=outcome.duration_s or 0.0,
                                peak_force_n=peak, attempts=attempts,
                                pose_error=PoseError(position_m=pe["position_m"], angle_rad=pe["angle_rad"]) if pe else None,
                                verified=outcome.verified,
                                trace=_trace(mine, outcome.setpoint_n) if status == "failed" else None))
    moved = {t.moving_part for t in to_run}
    sampled = ex.cs.truth.sampled
    return TrialRecord(index=trial.index, seed=trial.seed, params=trial.params, sampled=sampled,
                       perturbation_size_mm=_presentation_mm(sampled, moved),
                       success=all(t.status == "succeeded" for t in tasks), event=first_failure, tasks=tasks)
