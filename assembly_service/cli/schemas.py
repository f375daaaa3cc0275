"""`arbench schemas [--check]`: write (or check) the committed JSON Schemas under schemas/."""
from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path

from pydantic import BaseModel

from assembly_service.cli.files import write_atomic

LAYER_SCHEMA_MODULES = ("assembly_service.schemas", "fuzzy.schemas", "skills.schemas")
DEFAULT_DIR = Path(__file__).resolve().parents[2] / "schemas"


def all_schemas() -> dict[str, type[BaseModel]]:
    found: dict[str, type[BaseModel]] = {}
    for mod_name in LAYER_SCHEMA_MODULES:
        try:
            mod = importlib.import_module(mod_name)
        except ModuleNotFoundError as exc:
            if exc.name != mod_name:
                raise
            continue  # that layer defines no format yet
        found.update(mod.SCHEMAS)
    return found


def render(model: type[BaseModel]) -> str:
    schema = model.model_json_schema(mode="validation")
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    return json.dumps(schema, indent=2, sort_keys=True) + "\n"


def stale(directory: Path) -> list[str]:
    """Names of schema files that are missing or differ from the models."""
    out = []
    for fname, model in all_schemas().items():
        path = directory / fname
        if not path.exists() or path.read_text() != render(model):
            out.append(fname)
    return out


def write(directory: Path) -> list[str]:
    written = []
    for fname, model in all_schemas().items():
        write_atomic(directory / fname, render(model))
        written.append(fname)
    return written


def _run(args: argparse.Namespace) -> int:
    directory = Path(args.dir)
    if args.check:
        bad = stale(directory)
        for fname in bad:
            print(f"stale: {directory / fname}")
        return 1 if bad else 0
    for fname in write(directory):
        print(f"wrote {directory / fname}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("schemas", help="write or check the JSON Schemas generated from the models")
    p.add_argument("--check", action="store_true", help="exit 1 if a committed schema is stale")
    p.add_argument("--dir", default=str(DEFAULT_DIR), help="schema folder (default: the repo's schemas/)")
    p.set_defaults(handler=_run)
