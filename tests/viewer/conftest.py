"""One real execution of the compressor's first task (the executor, as the service runs it), for the viewer."""
from __future__ import annotations

from pathlib import Path

import pytest

from assembly_service.app.viewer import plan_summary
from assembly_service.execution.tasks import HOME_Q, execution_tasks
from assembly_service.execution.world import world_model
from assembly_service.planning import load_package_dir, make_plan, precedence_graph
from skills.executor import Control, Executor

PACKAGE = Path(__file__).resolve().parents[2] / "cad_samples" / "compressor" / "package"


@pytest.fixture(scope="session")
def compressor():
    pkg, meshes = load_package_dir(PACKAGE)
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes))
    return pkg, plan, world_model(pkg, plan.cell, PACKAGE)


@pytest.fixture(scope="session")
def plan(compressor):
    return plan_summary("plan-1", compressor[1])


@pytest.fixture(scope="session")
def insertion_force(compressor):
    return compressor[1].entries[0].process_parameters.insertion_force


@pytest.fixture(scope="session")
def records(compressor):
    pkg, plan, world = compressor
    executor = Executor(world, execution_tasks(pkg, plan)[:1], HOME_Q, control=Control(speed=0))
    executor.run()
    return executor.stream.snapshot()
