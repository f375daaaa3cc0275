"""The composed-skill library: one JSON file per machine in `library/`, validated as it loads."""
from __future__ import annotations

import functools
import json
from pathlib import Path

from pydantic import ValidationError

from skills.composed.exceptions import ComposedSkillError
from skills.composed.spec import ComposedSkillSpec

LIBRARY_DIR = Path(__file__).with_name("library")


def names() -> list[str]:
    return sorted(p.stem for p in LIBRARY_DIR.glob("*.json"))


def load_spec(path: str | Path) -> ComposedSkillSpec:
    """A machine from a JSON file; ComposedSkillError names the file and every fault."""
    path = Path(path)
    try:
        return ComposedSkillSpec.model_validate_json(path.read_text())
    except OSError as exc:
        raise ComposedSkillError(f"{path}: {exc}") from None
    except ValidationError as exc:
        raise ComposedSkillError(f"{path.name}: " + "; ".join(_message(e) for e in exc.errors())) from None


def _message(e: dict) -> str:
    where = "/".join(str(p) for p in e["loc"])
    return f"{where}: {e['msg']}" if where else e["msg"]


@functools.lru_cache(maxsize=None)
def _cached(name: str) -> ComposedSkillSpec:
    path = LIBRARY_DIR / f"{name}.json"
    if not path.exists():
        raise ComposedSkillError(f"no composed skill '{name}' in the library (it has {', '.join(names())})")
    return load_spec(path)


def get(name: str) -> ComposedSkillSpec:
    """A fresh copy of a library machine, parameters unbound."""
    return _cached(name).model_copy(deep=True)


def load_json(doc: dict | str) -> ComposedSkillSpec:
    try:
        if isinstance(doc, str):
            return ComposedSkillSpec.model_validate_json(doc)
        return ComposedSkillSpec.model_validate(doc)
    except ValidationError as exc:
        raise ComposedSkillError("; ".join(_message(e) for e in exc.errors())) from None
