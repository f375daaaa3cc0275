"""`arbench plan PACKAGE (a client of the API)`. PLACEHOLDER until issue 3 lands: replace this whole module."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("plan", help="plan PACKAGE (a client of the API) [not implemented yet]")
    p.set_defaults(handler=lambda args: (print("arbench plan: not implemented yet (issue 3)"), 2)[1])
