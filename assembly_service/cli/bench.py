"""`arbench bench [SUITE ...] [--json]`: benchmarks, each printed beside a baseline from the same run.

Each layer owns its suite as a module with `run(log) -> dict`: `log` takes human-readable progress
lines (written to stderr), and the returned dict holds the figures (the keys other tools read).
"""
from __future__ import annotations

import argparse
import importlib
import json
import sys
from typing import Any

SUITES = {
    "fuzzy": "fuzzy.bench",
    "planner": "assembly_service.bench",
    "control": "skills.bench",
    "fidelity": "skills.fidelity",
    "campaign": "assembly_service.campaigns.bench",
}


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def run_suites(names: list[str]) -> dict[str, dict[str, Any]]:
    return {name: importlib.import_module(SUITES[name]).run(_log) for name in names}


def _print_human(results: dict[str, dict[str, Any]]) -> None:
    for suite, figures in results.items():
        print(f"== {suite}")
        for key, value in figures.items():
            print(f"  {key:32s} {json.dumps(value)}")


def _run(args: argparse.Namespace) -> int:
    names = args.suites or list(SUITES)
    unknown = [n for n in names if n not in SUITES]
    if unknown:
        print(f"arbench bench: unknown suite {', '.join(unknown)}; choose from {', '.join(SUITES)}", file=sys.stderr)
        return 2
    results = run_suites(names)
    if args.json:
        # One suite: its figures at the top level, so `arbench bench fuzzy --json` has the keys directly.
        print(json.dumps(results[names[0]] if len(names) == 1 else results, indent=2))
    else:
        _print_human(results)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="benchmarks beside their baselines")
    p.add_argument("suites", nargs="*", metavar="SUITE",
                   help=f"one or more of: {', '.join(SUITES)} (default: all)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(handler=_run)
