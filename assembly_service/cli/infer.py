"""`arbench infer --length MM --diameter MM --clearance MM [--json] [--clamp] [--rulebase FILE] [--plot PNG]`."""
from __future__ import annotations

import argparse
import json
import sys

from fuzzy import FuzzyError, insertion_rulebase, load_rulebase


def _run(args: argparse.Namespace) -> int:
    try:
        rb = load_rulebase(args.rulebase) if args.rulebase else insertion_rulebase()
        res = rb.infer({"length": args.length, "diameter": args.diameter, "clearance": args.clearance},
                       clamp=args.clamp)
    except (FuzzyError, ValueError) as exc:
        print(f"arbench infer: {exc}", file=sys.stderr)
        return 2
    if args.plot:
        from fuzzy.plotting import plot_inference  # noqa: PLC0415 (matplotlib is slow to import)

        plot_inference(rb, res.inputs, args.plot)
    if args.json:
        doc = {**res.outputs, "inputs": res.inputs, "clamped": res.clamped,
               "rules": [{"index": f.index, "rule": f.text, "strength": f.strength, "weight": f.weight,
                          "activation": f.activation} for f in res.firing]}
        print(json.dumps(doc, indent=2))
        return 0
    units = {v.name: v.unit for v in rb.spec.outputs}
    for name, value in res.outputs.items():
        print(f"{name:18s} {value:10.3f} {units[name]}")
    if res.clamped:
        print(f"clamped inputs: {', '.join(res.clamped)}")
    if args.verbose:
        for f in sorted(res.firing, key=lambda f: -f.activation):
            print(f"  {f.activation:6.3f}  [{f.index:2d}] {f.text}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("infer", help="insertion force and dither amplitude for a peg (mm)")
    p.add_argument("--length", type=float, required=True, help="peg insertion length [mm]")
    p.add_argument("--diameter", type=float, required=True, help="peg diameter [mm]")
    p.add_argument("--clearance", type=float, required=True, help="diametral clearance [mm]")
    p.add_argument("--rulebase", help="a rule-base file (.yaml or .fis); default: the packaged insertion rule base")
    p.add_argument("--clamp", action="store_true", help="clamp out-of-range inputs instead of failing")
    p.add_argument("--json", action="store_true", help="print JSON: outputs, inputs, clamped, rules")
    p.add_argument("--plot", metavar="PNG", help="also draw each output's aggregated set and centroid")
    p.add_argument("-v", "--verbose", action="store_true", help="also list the rules by activation")
    p.set_defaults(handler=_run)
