from __future__ import annotations

import pytest

from skills.sim.cell import compressor_cell
from skills.viewer import PlanSummary, TaskSummary
from tests.viewer.sim_records import simulated_records

STATES = ["pregrasp", "grasp", "close_gripper", "postgrasp", "prehole", "guarded_cartesian", "cylinder_insert"]


@pytest.fixture(scope="session")
def cell():
    return compressor_cell(with_pairs=False)


@pytest.fixture(scope="session")
def plan(cell):
    task = cell.inserts["insert_littlerotor"]
    return PlanSummary(sequence=[task.name], tasks=[TaskSummary(
        name=task.name, skill="grasp_and_insert", part=task.part, states=STATES, axis_frame=task.hole_frame,
        depth=task.depth)])


@pytest.fixture(scope="session")
def records():
    return list(simulated_records("insert_littlerotor"))
