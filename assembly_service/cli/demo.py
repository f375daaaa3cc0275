"""`arbench demo`: the main job, end to end, on the compressor sample. PLACEHOLDER: grows with each issue."""
from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("demo", help="the main job, end to end, on the compressor sample")
    p.set_defaults(handler=lambda args: (print("arbench demo: not implemented yet"), 2)[1])
