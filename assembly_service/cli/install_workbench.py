"""`arbench install-workbench (link the workbench into FreeCAD's Mod folder)`. PLACEHOLDER until issue 2 lands: replace this whole module."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("install-workbench", help="install-workbench (link the workbench into FreeCAD's Mod folder) [not implemented yet]")
    p.set_defaults(handler=lambda args: (print("arbench install-workbench: not implemented yet (issue 2)"), 2)[1])
