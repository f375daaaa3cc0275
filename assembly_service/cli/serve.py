"""`arbench serve (the API and the viewer)`. PLACEHOLDER until issue 3 lands: replace this whole module."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("serve", help="serve (the API and the viewer) [not implemented yet]")
    p.set_defaults(handler=lambda args: (print("arbench serve: not implemented yet (issue 3)"), 2)[1])
