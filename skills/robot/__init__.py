"""The simulated robot: the iiwa 14 R820 URDF with gripper and F/T sensor, and its Pinocchio model."""
from skills.robot.model import RobotModel, load_robot, URDF_PATH

__all__ = ["RobotModel", "load_robot", "URDF_PATH"]
