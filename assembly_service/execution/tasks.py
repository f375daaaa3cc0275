"""A plan's entries as the executor's tasks: the bound machines (a tool change first where the plan has one)
and, for scoring, the moving part's CAD pose in its fixed part's frame."""
from __future__ import annotations

import numpy as np

from assembly_service.package.models import AssemblyPackage
from assembly_service.planning.geometry import pose_matrix
from assembly_service.planning.plan import Plan
from skills.executor import ExecutionTask
from skills.world import Pose

# the iiwa's start configuration: tool down above the fixture, clear of every limit
HOME_Q = (0.0, 0.45, 0.0, -1.45, 0.0, np.pi - 1.9, 0.0)


def execution_tasks(pkg: AssemblyPackage, plan: Plan) -> list[ExecutionTask]:
    out = []
    for e in plan.entries:
        T = np.linalg.inv(pose_matrix(pkg.part(e.fixed_part).placement)) @ pose_matrix(pkg.part(e.moving_part).placement)
        setpoint = e.process_parameters.insertion_force if e.process_parameters else None
        if e.tool_change_skill is not None:
            out.append(ExecutionTask(task=f"{e.task}:tool_change", machine=e.tool_change_skill, moving_part=e.moving_part,
                                     fixed_part=e.fixed_part, assembled=Pose.from_matrix(T), scored=False))
        out.append(ExecutionTask(task=e.task, machine=e.composed_skill, moving_part=e.moving_part,
                                 fixed_part=e.fixed_part, assembled=Pose.from_matrix(T), setpoint_n=setpoint))
    return out
