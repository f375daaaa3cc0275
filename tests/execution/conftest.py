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


BELT_DRIVE = PACKAGE.parents[1] / "belt_drive"


@pytest.fixture(scope="session")
def belt_drive_planned():
    """The belt_drive planned in the cell file beside the sample (the one `arbench plan` picks up)."""
    from assembly_service.planning import load_cell

    pkg, meshes = load_package_dir(BELT_DRIVE / "package")
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes), cell=load_cell(BELT_DRIVE / "cell.yaml"))
    return pkg, plan, world_model(pkg, plan.cell, BELT_DRIVE / "package"), execution_tasks(pkg, plan)
