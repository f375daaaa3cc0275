"""The simulated cell an execution runs on: the truth drawn from the belief world by a scenario, its contact
pairs, F/T sensor and simulator, and a runner that gets the belief only.

The contact model's analytic pairs come from the world's `mates` (a peg's task frame sits at the top of its
tip chamfer, so its tip face is `peg_chamfer` further along z).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.sim.grasp import DEFAULT_GRASP
from skills.world import Mate, WorldModel

TOP_FACE_WIDTH = 0.04  # m of the hole block's top face the contact model's ring carries
EXECUTOR_GRASP = DEFAULT_GRASP  # the gripper's hold: compliant, slipping past τ_slip


def mate_pair(m: Mate):
    from skills.contact import PegInHole, ScrewThread

    peg = (m.moving_part, m.moving_frame)
    hole = (m.fixed_part, m.fixed_frame)
    if m.hole_on == "moving":  # the held part carries the hole: the fixed part's feature is the peg (or screw)
        peg, hole = hole, peg
    if m.kind == "peg_in_hole":
        return PegInHole.from_diameters(*peg, *hole,
                                        peg_diameter=m.peg_diameter, hole_diameter=m.hole_diameter,
                                        hole_depth=m.depth, peg_chamfer=m.peg_chamfer, hole_chamfer=m.hole_chamfer,
                                        peg_length=m.depth, top_face_width=TOP_FACE_WIDTH, tip_offset=m.peg_chamfer,
                                        name=m.name)
    return ScrewThread(*peg, *hole,
                       nominal_diameter=m.nominal_diameter, pitch=m.pitch, engagement_length=m.engagement_length,
                       name=m.name)


@dataclass
class CellSim:
    belief: WorldModel
    truth: object
    robot: object
    sim: object
    runner: object


def build_sim(belief: WorldModel, home_q, *, scenario=None, contact_params=None,
              sensor_noise: tuple[float, float] = (0.0, 0.0), grasp=EXECUTOR_GRASP) -> CellSim:
    """The simulator holds the truth drawn from `belief` by `scenario` (none: the truth is the belief); the
    runner gets the belief only. `grasp`: the gripper's hold (a GraspModel: slip past τ_slip; None: rigid)."""
    from skills.atomic.runner import SkillRunner
    from skills.robot import load_robot
    from skills.scenario import Scenario, sample_truth
    from skills.sim.cell import cell_contact_params, stiffest
    from skills.sim.camera import CameraConfig
    from skills.sim.simulator import SimConfig
    from skills.sim.truth import build_simulator

    scenario = scenario or Scenario()
    robot = load_robot()
    truth = sample_truth(belief, scenario)
    params = contact_params or cell_contact_params()  # configured; the truth's may differ by the scenario
    sim = build_simulator(robot, truth, np.asarray(home_q, dtype=float), config=SimConfig(seed=scenario.seed, camera=CameraConfig(seed=scenario.seed)),
                          contact_params=params,
                          pairs=[mate_pair(m) for m in belief.mates if m.kind != "seat"], sensor_noise=sensor_noise,
                          grasp=grasp)
    return CellSim(belief, truth, robot, sim, SkillRunner(sim, robot, world=belief, grasp=grasp,
                                                          contact_stiffness=stiffest(params)))
