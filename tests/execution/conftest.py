"""The compressor planned once per session, and its world model, for the execution tests."""
from __future__ import annotations

from pathlib import Path

import pytest

from assembly_service.execution.tasks import execution_tasks
from assembly_service.execution.world import world_model
from assembly_service.planning import load_package_dir, make_plan, precedence_graph

PACKAGE = Path(__file__).resolve().parents[2] / "cad_samples" / "compressor" / "package"


@pytest.fixture(scope="session")
def compressor_planned():
    pkg, meshes = load_package_dir(PACKAGE)
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes))
    return pkg, plan, world_model(pkg, plan.cell, PACKAGE), execution_tasks(pkg, plan)
