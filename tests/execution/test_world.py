"""The world model the service builds from a package and a cell, and the committed sample world of the
control layer's compressor cell (skills/sim/cell.py reads it, never the package)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from assembly_service.execution.world import SAMPLE_WORLD, cell_frames, sample_world
from skills.sim.cell import compressor_cell


def test_the_committed_sample_world_is_what_the_service_builds():
    assert json.loads(SAMPLE_WORLD.read_text()) == json.loads(sample_world().model_dump_json()), (
        "cad_samples/compressor/world.json is stale: python -m assembly_service.execution.world")


def test_the_world_puts_fixed_parts_assembled_and_loose_parts_on_their_feeders(compressor_planned):
    pkg, plan, world, _ = compressor_planned
    frames = cell_frames(plan.cell)
    housing = world.part("housing").pose.matrix()
    assert housing[:3, 3] == pytest.approx(frames["assembly"][:3, 3] + [0.0, 0.0, 0.02])
    assert world.part("small_rotor").pose.matrix() == pytest.approx(frames["feeder_small_rotor"])
    assert {m.name: m.kind for m in world.mates} == {"insert_littlerotor": "peg_in_hole",
                                                     "insert_bigrotor": "peg_in_hole", "place_lid": "seat"}
    bore = next(m for m in world.mates if m.name == "insert_bigrotor")
    assert (bore.peg_diameter, bore.hole_diameter, bore.depth) == (0.0755, 0.07558, 0.192)
    assert "stand_screwdriver" in world.frame_names()  # the cell's frames resolve like any other


def test_the_compressor_cell_reads_its_tasks_from_the_world():
    cell = compressor_cell(with_pairs=False)
    task = cell.insert_for("big_rotor")
    assert (task.grasp_frame, task.task_frame, task.hole_frame) == ("big_rotor_grasp", "insert_bigrotor_task",
                                                                     "housing_big_bore")
    assert cell.places["place_lid"].seat_frame == "housing_top"
    assert np.allclose(cell.world.robot_base.xyz, [-0.45, 0.0, 0.0])
