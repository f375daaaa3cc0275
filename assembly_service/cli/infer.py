"""`arbench infer --length MM --diameter MM --clearance MM`. PLACEHOLDER until issue 4 lands: replace this whole module."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("infer", help="infer --length MM --diameter MM --clearance MM [not implemented yet]")
    p.set_defaults(handler=lambda args: (print("arbench infer: not implemented yet (issue 4)"), 2)[1])
