"""`arbench fuzzy plot|fit|export-fis|import-fis|check`: work with rule-base files."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fuzzy import FuzzyError, load_rulebase, load_spec, save_spec


def _fixed(pairs: list[str]) -> dict[str, float]:
    out = {}
    for p in pairs:
        name, sep, value = p.partition("=")
        if not sep:
            raise ValueError(f"--at expects NAME=VALUE, got {p!r}")
        out[name.strip()] = float(value)
    return out


def _plot(args: argparse.Namespace) -> int:
    from fuzzy.plotting import plot_sets, plot_surface  # noqa: PLC0415 (matplotlib is slow to import)

    rb = load_rulebase(args.rulebase)
    written = plot_sets(rb, args.output)
    x, y = args.surface or rb.input_names[:2]
    fixed = _fixed(args.at)
    for out in rb.output_names:
        written.append(plot_surface(rb, x, y, out, args.output, fixed))
    for p in written:
        print(f"wrote {p}")
    return 0


def _fit(args: argparse.Namespace) -> int:
    from fuzzy.tuning import fit, read_trials  # noqa: PLC0415 (scipy)

    spec = load_spec(args.rulebase)
    trials = read_trials(args.trials, spec)
    tuned, report = fit(spec, trials, variables=args.variables.split(",") if args.variables else None,
                        widths=not args.centres_only, weights=args.weights, regularization=args.regularization)
    save_spec(tuned, args.output)
    if args.json:
        print(json.dumps({"output": str(args.output), **report.to_dict()}, indent=2))
    else:
        print(f"fitted {report.n_parameters} parameters to {report.n_trials} successful trials "
              f"({report.evaluations} evaluations; {report.message})")
        for name in report.rmse_before:
            print(f"  {name:18s} RMS error {report.rmse_before[name]:.4g} -> {report.rmse_after[name]:.4g}  "
                  f"max {report.max_abs_error_before[name]:.4g} -> {report.max_abs_error_after[name]:.4g}")
        print(f"wrote {args.output}")
    return 0


def _export_fis(args: argparse.Namespace) -> int:
    out = args.output if str(args.output).lower().endswith(".fis") else Path(f"{args.output}.fis")
    save_spec(load_spec(args.rulebase), out)
    print(f"wrote {out}")
    return 0


def _import_fis(args: argparse.Namespace) -> int:
    spec = load_spec(args.fis)
    if str(args.output).endswith(".fis"):
        raise ValueError("import-fis writes YAML: give an output ending in .yaml")
    save_spec(spec, args.output)
    print(f"wrote {args.output}")
    return 0


def _check(args: argparse.Namespace) -> int:
    rb = load_rulebase(args.rulebase)
    print(f"{args.rulebase}: {rb!r}")
    return 0


def _guard(fn):
    def run(args: argparse.Namespace) -> int:
        try:
            return fn(args)
        except (FuzzyError, ValueError, OSError) as exc:
            print(f"arbench fuzzy: {exc}", file=sys.stderr)
            return 2
    return run


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fuzzy", help="rule-base files: plot, fit to trials, .fis export/import, check")
    fsub = p.add_subparsers(dest="fuzzy_command", required=True, metavar="ACTION")

    q = fsub.add_parser("plot", help="PNGs of every variable's sets and control surfaces")
    q.add_argument("rulebase")
    q.add_argument("-o", "--output", type=Path, required=True, help="output folder")
    q.add_argument("--surface", nargs=2, metavar=("X", "Y"), help="the input pair (default: the first two)")
    q.add_argument("--at", action="append", default=[], metavar="NAME=VALUE",
                   help="value of another input on the surface (default: its universe midpoint)")
    q.set_defaults(handler=_guard(_plot))

    q = fsub.add_parser("fit", help="tune set centres/widths to a trials CSV by bounded least squares")
    q.add_argument("rulebase")
    q.add_argument("trials", help="CSV: a column per input and output, optional success column")
    q.add_argument("-o", "--output", type=Path, required=True, help="the tuned rule base (.yaml or .fis)")
    q.add_argument("--variables", help="comma-separated variables to tune (default: all)")
    q.add_argument("--centres-only", action="store_true", help="keep the widths")
    q.add_argument("--weights", action="store_true", help="also tune the rule weights")
    q.add_argument("--regularization", type=float, default=0.0, help="pull towards the start (few trials)")
    q.add_argument("--json", action="store_true")
    q.set_defaults(handler=_guard(_fit))

    q = fsub.add_parser("export-fis", help="write a rule base as a MATLAB .fis file")
    q.add_argument("rulebase")
    q.add_argument("-o", "--output", type=Path, required=True)
    q.set_defaults(handler=_guard(_export_fis))

    q = fsub.add_parser("import-fis", help="convert a MATLAB .fis file to a YAML rule base")
    q.add_argument("fis")
    q.add_argument("-o", "--output", type=Path, required=True)
    q.set_defaults(handler=_guard(_import_fis))

    q = fsub.add_parser("check", help="validate a rule-base file")
    q.add_argument("rulebase")
    q.set_defaults(handler=_guard(_check))
