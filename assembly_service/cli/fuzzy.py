"""`arbench fuzzy plot|fit RULEBASE`. PLACEHOLDER until issue 4 lands: replace this whole module."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fuzzy", help="fuzzy plot|fit RULEBASE [not implemented yet]")
    p.set_defaults(handler=lambda args: (print("arbench fuzzy: not implemented yet (issue 4)"), 2)[1])
