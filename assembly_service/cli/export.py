"""`arbench export MODEL.FCStd -o DIR (headless FreeCAD export)`. PLACEHOLDER until issue 2 lands: replace this whole module."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("export", help="export MODEL.FCStd -o DIR (headless FreeCAD export) [not implemented yet]")
    p.set_defaults(handler=lambda args: (print("arbench export: not implemented yet (issue 2)"), 2)[1])
