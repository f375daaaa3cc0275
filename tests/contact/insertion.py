"""Shared set-up of the insertion tests: a rotor of the compressor package driven into its bore.

The driver (driver.py) runs the paper's cylinder_insert constraints on the part: the task frame is
the peg's tip frame (z along the insertion); z follows the force setpoint F_z,des, x and y comply
with zero force. The rotation axes are held by a torsional spring about the tip — the holder:
gripper, wrist and arm, whose rotational compliance is what lets a misaligned peg jam — and
comply to torque through the admittance gain, which is where the dither torques act.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from skills.contact import ContactModel, FTSensor, PegInHole
from skills.contact import testbed as tb

from .conftest import rotor_model
from .driver import AdmittanceDriver, quadrature_dither

TABLE_II = {"small_rotor": (-31.1, 1.13), "big_rotor": (-33.5, 1.33)}  # F_z,des (N), dither amplitude (N m)
K_AXIAL, K_LATERAL = 1.5e-3, 5e-4  # m/(s N)


@dataclass
class Run:
    model: ContactModel
    pair: PegInHole
    driver: AdmittanceDriver
    depth: np.ndarray      # insertion depth per step, m
    speed: np.ndarray      # commanded insertion speed per step, m/s
    drag: np.ndarray       # axial contact force resisting the insertion (task −z), N
    wall_normal: np.ndarray  # normal force of the wall and edge contacts, N
    measured_fz: np.ndarray

    @property
    def final_depth(self) -> float:
        return float(self.depth[-1])


def clearance_ratio(pair: PegInHole) -> float:
    return (pair.hole_radius - pair.peg_radius) / pair.hole_radius


def insert(package, part: str, *, tilt: float = 0.0, lateral=(0.0, 0.0), seconds: float, mu: float | None = None,
           holder_stiffness: float = 1500.0, rotation_gain: float = 0.01, dither: float = 0.0,
           dither_hz: float = 2.0, noise=(0.0, 0.0), seed: int = 0, start_height: float = 0.002) -> Run:
    world, _ = package
    model, pair = rotor_model(package, part, mu=mu)
    force, _ = TABLE_II[part]
    T0 = tb.pose_above(world, pair, start_height, lateral, (0.0, tilt))
    drv = AdmittanceDriver(
        model, T0, pair.T_peg_part_frame, keep_results=True, holder_stiffness=holder_stiffness,
        gains=[K_LATERAL, K_LATERAL, K_AXIAL, rotation_gain, rotation_gain, 0.0],
        setpoint=[0.0, 0.0, force, 0.0, 0.0, 0.0], sensor=FTSensor(noise_std=noise, seed=seed),
        dither=quadrature_dither(dither, dither_hz) if dither else None)
    T_hole = model.part_pose(pair.hole_part)
    depth = []
    for _ in range(int(round(seconds / drv.dt))):
        drv.step()
        depth.append(pair.insertion_depth(drv.T, T_hole))
    tr = drv.trace
    walls = np.array([r.normal_force("wall") + r.normal_force("peg_side") for r in tr.results])
    return Run(model, pair, drv, np.array(depth), tr.array("twist_task")[:, 2], -tr.array("wrench_task")[:, 2],
               walls, tr.array("measured")[:, 2])
