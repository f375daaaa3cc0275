"""Constraint-based CLIK (CASCLIK / eTaSL style): constraints, output functions, QP and null-space solvers."""
from skills.control.constraints import Constraint, Kind, in_tangent_cone
from skills.control.controller import Clik, Task
from skills.control.outputs import FrameAxis, FrameOrientation, FramePosition, FrameTwist, MovedFrame, WorldTwist
from skills.control.qp import QPController

__all__ = ["Constraint", "Kind", "in_tangent_cone", "Clik", "Task", "FrameAxis", "FrameOrientation",
           "FramePosition", "FrameTwist", "MovedFrame", "WorldTwist", "QPController"]
