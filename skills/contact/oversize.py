"""How far a peg wider than its bore goes in: a package rotor pushed coaxially into a bore narrower than it.

    from skills.contact.oversize import push_oversize_peg
    run = push_oversize_peg(oversize=1e-5, force=-33.5, seconds=5.0)   # the cell's stiffness and force gain
    run.depth_mm        # how far the peg's full-diameter section got past the mouth (its chamfer is a lead-in)

The peg is the committed compressor package's rotor, its bore made `oversize` (m, on the diameter) narrower;
it starts coaxial, `start_height` above the mouth, and is driven by a part-level admittance loop at the force
gain of `cylinder_insert` (v = K (F − F_des) on the three task axes, orientation held) for `seconds` at 1 kHz,
with the contact model's compiled kernel when it is built. A negative `oversize` is a clearance.
"""
from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, Field

from .model import ContactModel
from .params import ContactParams
from .testbed import package_pair, package_world, pose_above


class OversizePush(BaseModel):
    """What `push_oversize_peg` measured (SI units but where the name says mm)."""

    part: str
    oversize_mm: float = Field(description="peg diameter minus bore diameter")
    force_n: float = Field(description="the axial force setpoint (negative: into the hole)")
    seconds: float
    stiffness: float = Field(description="the contact stiffness, N/m")
    depth_mm: float = Field(description="how far the peg's full-diameter section (its tip chamfer's top) got past "
                                        "the mouth plane at the end")
    tip_depth_mm: float = Field(description="how far the tip face got past the mouth plane at the end")
    final_speed: float = Field(description="the commanded insertion speed at the end, m/s (0: it stalled)")
    max_lateral_force_n: float = Field(description="the largest lateral contact force during the push")
    press_fit_squeeze_n: float = Field(description="the press fit's total radial squeeze at the end")
    press_fit_friction_n: float = Field(description="the press fit's axial friction at the end")


def push_oversize_peg(oversize: float = 1e-5, force: float = -33.5, seconds: float = 5.0, part: str = "big_rotor",
                      stiffness: float | None = None, gain: float | None = None, start_height: float = 1e-3,
                      dt: float = 1e-3) -> OversizePush:
    """Push the package's `part` into its bore made `oversize` narrower (see the module); None: the cell's
    contact stiffness (skills.sim.cell) and cylinder_insert's force gain (skills.atomic.library)."""
    if stiffness is None:
        from skills.sim.cell import CELL_CONTACT_STIFFNESS as stiffness  # imported here: skills.sim imports this
    if gain is None:
        from skills.atomic.library import FORCE_GAINS

        gain = FORCE_GAINS[2]
    world, inserts = package_world()
    task = inserts[part]
    pair = package_pair(task, hole_diameter=task["parameters"]["peg_diameter"] - oversize)
    model = ContactModel(world, ContactParams(stiffness=stiffness), [pair], load_meshes=False)
    model.set_held(part)
    T = pose_above(world, pair, start_height)
    T_hole = model.part_pose(pair.hole_part)
    R = (T @ pair.T_peg_part_frame)[:3, :3]  # the task frame's axes (z into the hole), held throughout
    setpoint = np.array([0.0, 0.0, force])
    v_world = np.zeros(3)
    lateral = 0.0
    res = None
    for _ in range(int(round(seconds / dt))):
        res = model.step(T, (*v_world.tolist(), 0.0, 0.0, 0.0), dt)
        f_task = R.T @ res.wrench[:3]
        lateral = max(lateral, math.hypot(f_task[0], f_task[1]))
        v_task = gain * (f_task - setpoint)
        v_world = R @ v_task
        T = T.copy()
        T[:3, 3] += v_world * dt
    depth = pair.insertion_depth(T, T_hole)
    press = [c for c in res.contacts if c.source.endswith("/press_fit")] if res is not None else []
    axis = T_hole[:3, :3] @ (pair.T_hole_part_frame[:3, 2])  # the hole's axis, out of the hole
    return OversizePush(part=part, oversize_mm=oversize * 1e3, force_n=force, seconds=seconds, stiffness=stiffness,
                        depth_mm=(depth - pair.peg_chamfer) * 1e3, tip_depth_mm=depth * 1e3,
                        final_speed=float(v_task[2]), max_lateral_force_n=lateral,
                        press_fit_squeeze_n=float(sum(c.normal_force for c in press)),
                        press_fit_friction_n=float(sum(np.dot(c.friction, axis) for c in press)))
