"""The simulated cell: joint-velocity robot, gripper, held parts, contact model and F/T sensor."""
from skills.sim.simulator import Gripper, SimConfig, SimEvent, Simulator

__all__ = ["Gripper", "SimConfig", "SimEvent", "Simulator"]
