"""Build the simulator from a scenario's `Truth`: the true world, contact parameters, sensor bias and grasp slip.

The skills are then handed the belief `WorldModel` (`SkillRunner(sim, robot, world=belief)`); only the
simulator and its contact model hold the truth.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from skills.contact import ContactModel, ContactParams, FTSensor
from skills.robot.model import RobotModel
from skills.scenario import Truth
from skills.sim.grasp import DEFAULT_GRASP, GraspModel
from skills.sim.simulator import SimConfig, Simulator


def build_simulator(robot: RobotModel, truth: Truth, q0: np.ndarray, *, config: SimConfig | None = None,
                    contact_params: ContactParams | None = None, pairs: Sequence = (),
                    sensor_noise: tuple[float, float] = (0.0, 0.0), sensor_bias: Sequence[float] = (0.0,) * 6,
                    compiled_contact: bool | None = None, grasp: GraspModel | None = DEFAULT_GRASP,
                    **sim_kw) -> Simulator:
    """A simulator of `truth`: the contact model on the true part poses with the truth's contact changes
    applied to `contact_params`, an F/T sensor whose bias is `sensor_bias` plus the truth's, and the
    truth's grasp slip applied when the gripper closes; `grasp` is the fingers' hold (default: the cell's
    gripper; None, a rigid hand, only for tests that need one): the part slips past τ_slip and stays turned; its
    elastic turn τ/K_θ below it is left to the runner's admittance, which uses the same K_θ (applying it here too would count it twice, and in series with a seated part's stiff contact
    the explicit step oscillates)."""
    config = config or SimConfig()
    params = truth.contact_params(contact_params or ContactParams())
    contact = ContactModel(truth.world, params, pairs=pairs, compiled=compiled_contact)
    bias = np.asarray(sensor_bias, dtype=float) + np.asarray(truth.ft_bias, dtype=float)
    sensor = FTSensor(bias=bias, noise_std=sensor_noise, seed=config.seed)
    return Simulator(robot, truth.world, q0, config, contact=contact, sensor=sensor,
                     grasp_slip=truth.grasp_slip, grasp=grasp, grip_elastic=False, **sim_kw)
