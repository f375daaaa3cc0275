"""Run a campaign through an Executor: submit the trials not yet in the results file, stream each record
to it as it finishes, and show progress. Re-running with the same file resumes where it stopped."""
from __future__ import annotations

from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from pathlib import Path

from assembly_service.campaigns import results
from assembly_service.campaigns.progress import Progress
from assembly_service.campaigns.record import TrialRecord
from assembly_service.campaigns.spec import CampaignSpec, TrialInput
from assembly_service.campaigns.trials import execute


class CampaignError(RuntimeError):
    """A campaign that cannot start or go on; the message says why (and which trial)."""


def pending_trials(spec: CampaignSpec, out: Path) -> tuple[list[TrialInput], list[TrialRecord]]:
    """The trials still to run, and the records already in `out` (which must come from the same spec)."""
    trials = spec.expand()
    if not out.exists() or out.stat().st_size == 0:
        return trials, []
    head, done = results.read(out, truncate_partial=True)
    if head.get("digest") != spec.digest():
        raise CampaignError(f"{out} holds the results of another campaign ({head.get('name')!r}, digest "
                            f"{head.get('digest')}; this spec's is {spec.digest()}): choose another output file")
    finished = {r.index for r in done}
    return [t for t in trials if t.index not in finished], done


def run_campaign(spec: CampaignSpec, out: str | Path, executor: Executor, slots: int = 1,
                 progress: bool = True) -> list[TrialRecord]:
    """All of the campaign's records (those found in `out` and those run now), ordered by trial index."""
    out = Path(out)
    todo, done = pending_trials(spec, out)
    bar = Progress(total=len(todo) + len(done), done=len(done), enabled=progress)
    writer = results.Writer(out, spec)
    records = list(done)
    queue = iter(todo)
    running: dict[Future, TrialInput] = {}
    window = max(2, 2 * slots)  # enough queued to keep every slot busy, few enough to stop quickly
    try:
        while True:
            for trial in queue:
                running[executor.submit(execute, trial.model_dump(mode="json"))] = trial
                if len(running) >= window:
                    break
            if not running:
                break
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                trial = running.pop(future)
                try:
                    doc = future.result()
                except Exception as exc:
                    raise CampaignError(f"trial {trial.index} ({trial.params}) raised {type(exc).__name__}: {exc}") from exc
                writer.write(doc)
                record = TrialRecord.model_validate(doc)
                records.append(record)
                bar.update(record.success)
    finally:
        for future in running:
            future.cancel()
        writer.close()
        bar.close()
    return sorted(records, key=lambda r: r.index)
