"""`arbench campaign run|report|tuning|robustness`: many trials, on a local process pool or a Dask cluster.

    arbench campaign run SPEC.yaml -o RESULTS.jsonl [--workers N | --scheduler tcp://HOST:8786]
    arbench campaign report RESULTS.jsonl -o DIR [--json]
    arbench campaign tuning [--spec FILE] [-o DIR] [--rulebase-out FILE] [--json]
    arbench campaign robustness [--assembly compressor] [--runs N] [--presentation-mm 1] [--presentation-deg 1] [--json]

A re-run with the same results file resumes: the trials already in it are skipped.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from assembly_service.campaigns import results
from assembly_service.campaigns.backends import open_executor
from assembly_service.campaigns.report import write_report
from assembly_service.campaigns.results import ResultsError
from assembly_service.campaigns.runner import CampaignError, run_campaign
from assembly_service.campaigns.spec import SpecError, load_spec


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def _fail(command: str, exc: Exception) -> int:
    print(f"arbench campaign {command}: {exc}", file=sys.stderr)
    return 2


def _run(args: argparse.Namespace) -> int:
    try:
        spec = load_spec(args.spec)
        with open_executor(args.scheduler, args.workers) as (executor, slots):
            records = run_campaign(spec, args.output, executor, slots, progress=not args.no_progress)
    except (SpecError, ResultsError, CampaignError, OSError) as exc:
        return _fail("run", exc)
    ok = sum(r.success for r in records)
    doc = {"results": str(args.output), "trials": len(records), "successes": ok}
    print(json.dumps(doc, indent=2) if args.json else f"{ok}/{len(records)} trials succeeded -> {args.output}")
    return 0


def _report(args: argparse.Namespace) -> int:
    try:
        records = results.read_records(args.results)
    except (ResultsError, OSError) as exc:
        return _fail("report", exc)
    summary = write_report(records, args.output)
    if args.json:
        print(json.dumps(summary, indent=2))
        return 0
    o = summary["overall"]
    print(f"overall  {o['successes']}/{o['n']} = {o['success_rate']:.3f}  "
          f"(95 % Wilson {o['wilson95_low']:.3f}..{o['wilson95_high']:.3f})")
    for task, t in summary["tasks"].items():
        print(f"  {task:20s} {t['successes']}/{t['n']} = {t['success_rate']:.3f}  "
              f"({t['wilson95_low']:.3f}..{t['wilson95_high']:.3f})")
    for event, n in summary["by_event"].items():
        print(f"  failure {event}: {n}")
    if summary["capture_50_mm"] is not None:
        print(f"success drops below 50 % at {summary['capture_50_mm']:.2f} mm")
    for name, path in summary["files"].items():
        print(f"{name}: {path}")
    return 0


def _tuning(args: argparse.Namespace) -> int:
    from assembly_service.campaigns.tuning import load_tuning_spec, run_tuning

    try:
        spec = load_tuning_spec(args.spec)
        with open_executor(args.scheduler, args.workers) as (executor, slots):
            doc = run_tuning(spec, Path(args.output), executor, slots,
                             Path(args.rulebase_out or Path(args.output) / "insertion_tuned.yaml"),
                             spec_path=Path(args.spec), progress=not args.no_progress, log=_log)
    except (ResultsError, CampaignError, OSError, ValueError) as exc:
        return _fail("tuning", exc)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{doc['trials']} trials; tuned rule base -> {doc['tuned_rulebase']}")
    for name in ("hand", "tuned"):
        t = doc["mean_time_to_seat_s"].get(name)
        print(f"  {name:6s} held-out success {doc['success_rate'].get(name, 0):.3f}, mean time to seat "
              f"{'-' if t is None else f'{t:.2f} s'}")
    return 0


def _robustness(args: argparse.Namespace) -> int:
    from assembly_service.campaigns.robustness import run_robustness
    from assembly_service.campaigns.spec import Perturbation

    try:
        perturbation = Perturbation(presentation_mm=args.presentation_mm, presentation_deg=args.presentation_deg,
                                    mu_scale=args.mu_scale)
        with open_executor(args.scheduler, args.workers) as (executor, slots):
            doc = run_robustness(args.assembly, args.runs, perturbation, args.seed, Path(args.output), executor, slots,
                                 capture_runs=args.capture_runs, progress=not args.no_progress)
    except (ResultsError, CampaignError, OSError, ValueError) as exc:
        return _fail("robustness", exc)
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{doc['successes']}/{doc['runs']} runs succeeded: {doc['success_rate']:.3f} "
          f"(95 % Wilson lower bound {doc['wilson95_low']:.3f})")
    for event, n in doc["by_event"].items():
        print(f"  failure {event}: {n}")
    v = doc["verified"]
    print(f"{v['verified']}/{v['runs']} succeeded runs with every part within the acceptance tolerance "
          f"(0.05 mm, 0.1 deg): " + ", ".join(f"{task} {n}" for task, n in v["by_task"].items()))
    for task, e in doc["pose_error_mm"].items():
        print(f"  {task}: position error median {e['median']:.3f} mm, 95th percentile {e['p95']:.3f} mm, max {e['max']:.3f} mm")
    if "capture_range" in doc:
        print("capture range: " + ", ".join(f"{c['size_mm']:g} mm {c['success_rate']:.2f}" for c in doc["capture_range"]))
        c50 = doc["capture_50_mm"]
        print("success stays above 50 % over the sweep" if c50 is None else f"success drops below 50 % at {c50:.2f} mm")
    return 0


def _backend_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, help="local process pool size (default: the CPUs this process may use)")
    p.add_argument("--scheduler", metavar="tcp://HOST:8786", help="run on this Dask distributed scheduler instead")
    p.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    p.add_argument("--json", action="store_true", help="print JSON")


def register(sub: argparse._SubParsersAction) -> None:
    from assembly_service.campaigns.tuning import DEFAULT_SPEC

    p = sub.add_parser("campaign", help="many trials (robustness, tuning) on a process pool or a Dask cluster")
    cmds = p.add_subparsers(dest="campaign_command", required=True, metavar="CAMPAIGN")
    run = cmds.add_parser("run", help="run (or resume) a campaign spec, streaming JSON lines")
    run.add_argument("spec", help="campaign spec, .yaml or .json")
    run.add_argument("-o", "--output", required=True, type=Path, help="results file (JSON lines); resumed if it exists")
    _backend_args(run)
    run.set_defaults(handler=_run)
    rep = cmds.add_parser("report", help="success rates, failure events, capture range and failure force plots")
    rep.add_argument("results", type=Path, help="a campaign's results file (JSON lines)")
    rep.add_argument("-o", "--output", required=True, type=Path, help="directory for summary.json and the plots")
    rep.add_argument("--json", action="store_true", help="print the summary as JSON")
    rep.set_defaults(handler=_report)
    tun = cmds.add_parser("tuning", help="tune the insertion rule base from simulated insertions")
    tun.add_argument("--spec", default=str(DEFAULT_SPEC), help="tuning spec (default: the committed one)")
    tun.add_argument("-o", "--output", default="out/tuning", help="directory for the results (resumable)")
    tun.add_argument("--rulebase-out", help="where to write the tuned rule base (default: in the output directory)")
    _backend_args(tun)
    tun.set_defaults(handler=_tuning)
    rob = cmds.add_parser("robustness", help="the whole plan under presentation errors and mu changes, and the capture range")
    rob.add_argument("--assembly", default="compressor", help="a sample assembly in cad_samples/ (default: compressor)")
    rob.add_argument("--runs", type=int, default=100, help="runs of the whole plan (default: 100)")
    rob.add_argument("--presentation-mm", type=float, default=1.0, help="presentation error, ± mm (default: 1)")
    rob.add_argument("--presentation-deg", type=float, default=1.0, help="presentation error, ± degrees (default: 1)")
    rob.add_argument("--mu-scale", type=float, default=0.3, help="friction, relative ± (default: 0.3)")
    rob.add_argument("--seed", type=int, default=0)
    rob.add_argument("--capture-runs", type=int, default=0, metavar="N",
                     help="also sweep the presentation error over 0..4 mm, N runs per size (default: no sweep)")
    rob.add_argument("-o", "--output", default="out/robustness", help="directory for the results (resumable)")
    _backend_args(rob)
    rob.set_defaults(handler=_robustness)
