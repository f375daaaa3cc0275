"""A trial's result record: one JSON line per trial in a campaign's results file.

Nothing in it depends on the machine or back end that ran the trial (no wall times, no host names), so two
runs of the same spec give the same records, whatever executed them.
"""
from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PoseError(_Strict):
    """The part relative to its fixed part, against the CAD assembled pose (truth against CAD: scoring only)."""

    position_m: float
    angle_rad: float


class ForceTrace(_Strict):
    """The axial force along the task frame's z over the failing skill (downsampled), for the failure plots."""

    t: list[float]
    fz: list[float]
    setpoint: float | None = None


class Attempt(_Strict):
    """One try at a task: the event it ended with, and why it was made (the executor's recovery choice)."""

    event: str
    ok: bool
    reason: str = "first attempt"
    params: dict[str, Any] = {}


class TaskRecord(_Strict):
    task: str
    status: Literal["succeeded", "failed", "skipped"]
    event: str | None = Field(None, description="the failure event, None when the task succeeded")
    duration_s: float = Field(0.0, ge=0, description="simulated time of the task")
    peak_force_n: float = Field(0.0, ge=0, description="largest |F| measured during the task")
    pose_error: PoseError | None = None
    verified: bool | None = Field(None, description="pose_error within the task's tolerance; None: not scored "
                                                    "(older records, or a task that never released its part)")
    attempts: list[Attempt] = []
    trace: ForceTrace | None = Field(None, description="kept for failures only")


class TrialRecord(_Strict):
    kind: Literal["trial"] = "trial"
    index: int = Field(ge=0)
    seed: int
    params: dict[str, Any] = {}
    sampled: dict[str, Any] = Field({}, description="the perturbations drawn for this trial")
    perturbation_size_mm: float = Field(0.0, ge=0, description="the drawn lateral presentation error's magnitude")
    success: bool
    event: str | None = Field(None, description="the first failure event, None on success")
    tasks: list[TaskRecord] = []

    @property
    def attempts(self) -> int:
        return sum(len(t.attempts) for t in self.tasks)
