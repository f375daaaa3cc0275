"""The `arbench` command line. It sits on top of every layer.

Each subcommand lives in its own module with a `register(subparsers)` function that adds its
parser and sets `handler`; a handler returns the process exit code.
"""
from __future__ import annotations

import argparse
import importlib
import sys

COMMAND_MODULES = (
    "export",
    "install_workbench",
    "serve",
    "plan",
    "execute",
    "skills",
    "infer",
    "fuzzy",
    "demo",
    "bench",
    "campaign",
    "schemas",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="arbench", description="Annotated CAD to executed robotic assembly.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMAND_MODULES:
        importlib.import_module(f"assembly_service.cli.{name}").register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
