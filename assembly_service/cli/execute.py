"""`arbench execute PLAN (run a plan in the simulator)`. PLACEHOLDER until issue 5 lands: replace this whole module."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("execute", help="execute PLAN (run a plan in the simulator) [not implemented yet]")
    p.set_defaults(handler=lambda args: (print("arbench execute: not implemented yet (issue 5)"), 2)[1])
