"""The one entry point every back end calls: a trial input (as JSON data) in, its record (as JSON data) out.

Plain dicts cross the process boundary (pickled by the pool, or by Dask), and the function is module level so
that any worker that can import the project can run it.
"""
from __future__ import annotations

import importlib
from typing import Any

from assembly_service.campaigns.record import TrialRecord
from assembly_service.campaigns.spec import TrialInput

# trial kind -> "module:function" taking a TrialInput and returning a TrialRecord
RUNNERS = {
    "insertion": "assembly_service.campaigns.insertion:run_insertion",
    "plan": "assembly_service.campaigns.plan_trial:run_plan_trial",
}


def run_trial(trial: TrialInput) -> TrialRecord:
    module, function = RUNNERS[trial.kind].split(":")
    return getattr(importlib.import_module(module), function)(trial)


def execute(payload: dict[str, Any]) -> dict[str, Any]:
    """Run one trial from its JSON input; the record comes back as JSON data."""
    return run_trial(TrialInput.model_validate(payload)).model_dump(mode="json")
