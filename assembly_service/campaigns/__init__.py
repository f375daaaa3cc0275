"""Campaigns: many trials of one kind, each a pure function of (plan, scenario sample, seed), run through one
`concurrent.futures.Executor` (a local process pool, or Dask distributed), streamed to JSON lines, resumable."""
from assembly_service.campaigns.record import TaskRecord, TrialRecord
from assembly_service.campaigns.spec import CampaignSpec, Geometry, Perturbation, TrialInput, load_spec
from assembly_service.campaigns.stats import wilson_interval

__all__ = ["CampaignSpec", "Geometry", "Perturbation", "TaskRecord", "TrialInput", "TrialRecord", "load_spec",
           "wilson_interval"]
