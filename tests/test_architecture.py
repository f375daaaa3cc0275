"""Imports run one way (DESIGN.md): workbench and fuzzy stand alone, skills never reach up."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LAYERS = ("arbench_workbench", "assembly_service", "fuzzy", "skills")

# layer -> project layers it must never import
FORBIDDEN = {
    "fuzzy": {"arbench_workbench", "assembly_service", "skills"},
    "skills": {"arbench_workbench", "assembly_service", "fuzzy"},
    "arbench_workbench": {"assembly_service", "fuzzy", "skills", "pydantic"},
    "assembly_service": {"arbench_workbench"},
}
# The CLI sits on top of everything and may call every layer.
EXEMPT = (ROOT / "assembly_service" / "cli",)


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    roots: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


def layer_files(layer: str) -> list[Path]:
    return [p for p in (ROOT / layer).rglob("*.py") if not any(p.is_relative_to(e) for e in EXEMPT)]


@pytest.mark.parametrize("layer", LAYERS)
def test_layer_imports_run_one_way(layer):
    offenders = {
        str(p.relative_to(ROOT)): sorted(imported_roots(p) & FORBIDDEN[layer]) for p in layer_files(layer)
    }
    offenders = {k: v for k, v in offenders.items() if v}
    assert not offenders, f"{layer} must not import {sorted(FORBIDDEN[layer])}: {offenders}"


def test_the_checker_sees_a_forbidden_import(tmp_path):
    probe = tmp_path / "probe.py"
    probe.write_text("import os\nfrom assembly_service.package import models\nimport skills.world as w\n")
    assert imported_roots(probe) == {"os", "assembly_service", "skills"}
