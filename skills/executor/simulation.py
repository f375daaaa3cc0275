"""The simulated cell an execution runs on, built from a world model: robot, contact pairs, F/T, simulator, runner.

The contact model's analytic pairs come from the world's `mates` (a peg's task frame sits at the top of its
tip chamfer, so its tip face is `peg_chamfer` further along z).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.world import Mate, WorldModel

TOP_FACE_WIDTH = 0.04  # m of the hole block's top face the contact model's ring carries


def mate_pair(m: Mate):
    from skills.contact import PegInHole, ScrewThread

    if m.kind == "peg_in_hole":
        return PegInHole.from_diameters(m.moving_part, m.moving_frame, m.fixed_part, m.fixed_frame,
                                        peg_diameter=m.peg_diameter, hole_diameter=m.hole_diameter,
                                        hole_depth=m.depth, peg_chamfer=m.peg_chamfer, hole_chamfer=m.hole_chamfer,
                                        peg_length=m.depth, top_face_width=TOP_FACE_WIDTH, tip_offset=m.peg_chamfer,
                                        name=m.name)
    return ScrewThread(m.moving_part, m.moving_frame, m.fixed_part, m.fixed_frame,
                       nominal_diameter=m.nominal_diameter, pitch=m.pitch, engagement_length=m.engagement_length,
                       name=m.name)


@dataclass
class CellSim:
    world: WorldModel
    robot: object
    contact: object
    sim: object
    runner: object


def build_sim(truth: WorldModel, home_q, *, seed: int = 0, contact_params=None, sensor_bias=(0.0,) * 6,
              sensor_noise: tuple[float, float] = (0.0, 0.0)) -> CellSim:
    """The simulator holds `truth` (the belief when nothing is perturbed)."""
    from skills.atomic.runner import SkillRunner
    from skills.contact import ContactModel, ContactParams, FTSensor
    from skills.robot import load_robot
    from skills.sim.cell import CELL_CONTACT_STIFFNESS
    from skills.sim.simulator import SimConfig, Simulator

    robot = load_robot()
    params = contact_params or ContactParams(stiffness=CELL_CONTACT_STIFFNESS)
    contact = ContactModel(truth, params, pairs=[mate_pair(m) for m in truth.mates])
    sensor = FTSensor(bias=sensor_bias, noise_std=sensor_noise, seed=seed)
    sim = Simulator(robot, truth, np.asarray(home_q, dtype=float), SimConfig(seed=seed), contact=contact, sensor=sensor)
    return CellSim(truth, robot, contact, sim, SkillRunner(sim, robot))
