"""`arbench skills list|draw`: the composed-skill library, and drawings of its machines or a plan's.

    arbench skills draw grasp_and_insert -o grasp_and_insert.svg
    arbench skills draw PLAN.json --task insert_bigrotor -o insert_bigrotor.svg
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from assembly_service.cli.files import write_atomic


def _machine(source: str, task: str | None):
    from skills import composed

    if source in composed.names():
        return composed.get(source), source
    path = Path(source)
    if not path.is_file():
        raise SystemExit(f"arbench skills draw: '{source}' is neither a library machine ({', '.join(composed.names())}) "
                         "nor a plan file")
    from assembly_service.planning.plan import load_plan

    doc = json.loads(path.read_text())
    plan = load_plan(doc.get("plan", doc))
    tasks = [e.task for e in plan.entries]
    if task is None or task not in tasks:
        raise SystemExit(f"arbench skills draw: pass --task, one of {', '.join(tasks)}")
    entry = next(e for e in plan.entries if e.task == task)
    return entry.composed_skill, f"{task}: {entry.composed_skill.name}"


def _draw(args: argparse.Namespace) -> int:
    from skills.composed.draw import draw_svg

    machine, title = _machine(args.source, args.task)
    svg = draw_svg(machine, title)
    if args.output:
        write_atomic(Path(args.output), svg)
        print(f"{title} drawn to {args.output}", file=sys.stderr)
    else:
        sys.stdout.write(svg)
    return 0


def _list(args: argparse.Namespace) -> int:
    from skills import composed

    items = [{"name": n, "description": composed.get(n).description, "states": [s.name for s in composed.get(n).states],
              "parameters": composed.get(n).unbound()} for n in composed.names()]
    if args.json:
        print(json.dumps(items, indent=2))
    else:
        for i in items:
            print(f"{i['name']:<26} {' -> '.join(i['states'])}\n{'':<26} binds: {', '.join(i['parameters'])}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("skills", help="the composed-skill library: list, draw", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    s = p.add_subparsers(dest="action", required=True)
    d = s.add_parser("draw", help="draw a library machine or a plan task's machine as SVG")
    d.add_argument("source", metavar="NAME|PLAN.json")
    d.add_argument("--task", help="the plan's task (with PLAN.json)")
    d.add_argument("-o", "--output", metavar="FILE.svg", help="write here (default: stdout)")
    d.set_defaults(handler=_draw)
    ls = s.add_parser("list", help="the library's machines")
    ls.add_argument("--json", action="store_true")
    ls.set_defaults(handler=_list)
