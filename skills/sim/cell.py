"""A robot cell around the compressor: the world (parts, meshes, frames), the analytic contact pairs,
and the robot base placed so both rotors, the lid and the housing are in reach.

The geometry matches the compressor sample (bores Ø61.10/Ø75.58 × 192 mm, rotors Ø61.00/Ø75.50 ×
192 mm with a Ø20 mm shaft on top, a lid with two chamfered holes). It is built with trimesh, so
tests and benchmarks run before (and independently of) the CAD package. Frame conventions are the
contact model's: a rotor's `*_tip` frame sits on the tip face with z out of the tip (the insertion
direction); a bore frame sits at the mouth with z out of the hole. Grasp frames have z along the
approach (pointing down for a top grasp), so the TCP's z coincides with it when grasped.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import trimesh

from skills.world import FramedPose, Pose, WorldFrame, WorldModel, WorldPart

DOWN = [0.0, 0.0, 1.0, 0.0]   # wxyz of a 180° turn about y: z points down, x along −x (the tool-down TCP)
IDENTITY = [1.0, 0.0, 0.0, 0.0]

HOUSING_HEIGHT = 0.21
BORE_DEPTH = 0.192
CHAMFER = 0.001
SHAFT_DIAMETER = 0.020
SHAFT_LENGTH = 0.060
GRASP_BELOW_SHAFT_TOP = 0.02
LID_THICKNESS = 0.02
LID_HOLE_DIAMETER = 0.026


@dataclass(frozen=True)
class RotorSpec:
    name: str
    diameter: float
    bore_diameter: float
    length: float
    bore_x: float
    stand_xy: tuple[float, float]  # where it stands on the table before it is picked
    insertion_force: float   # paper 4 Table II (N, negative: pushing in)
    dither_amplitude: float  # N m

    @property
    def clearance(self) -> float:
        return self.bore_diameter - self.diameter


ROTORS = (
    RotorSpec("small_rotor", 0.061, 0.0611, 0.192, -0.045, (-0.05, -0.28), -31.1, 1.13),
    RotorSpec("big_rotor", 0.0755, 0.07558, 0.192, 0.045, (0.07, -0.28), -33.5, 1.33),
)
# The rotors wait upright on a parts shelf above the housing's top plane (the analytic bore models the
# housing as the half-space below its mouth plane, so a rotor beside and below it would be "inside").
SHELF_HEIGHT = 0.22
ROBOT_BASE_XYZ = (-0.45, 0.0, 0.0)
# a tool-down configuration in front of the robot, clear of every limit
HOME_Q = (0.0, 0.55, 0.0, -1.45, 0.0, math.pi - 2.0, 0.0)


@dataclass
class Cell:
    world: WorldModel
    rotors: tuple[RotorSpec, ...]
    home_q: np.ndarray
    pairs: list = field(default_factory=list)

    def rotor(self, name: str) -> RotorSpec:
        return next(r for r in self.rotors if r.name == name)


def _frame(name: str, xyz, wxyz=IDENTITY, role: str = "feature") -> WorldFrame:
    return WorldFrame(name=name, role=role, pose=Pose(xyz=list(xyz), wxyz=list(wxyz)))


def _cyl(radius: float, height: float, z0: float = 0.0, sections: int = 96) -> trimesh.Trimesh:
    m = trimesh.creation.cylinder(radius=radius, height=height, sections=sections)
    m.apply_translation([0, 0, z0 + height / 2])
    return m


def _housing_mesh() -> trimesh.Trimesh:
    box = trimesh.creation.box(extents=[0.26, 0.14, HOUSING_HEIGHT])
    box.apply_translation([0, 0, HOUSING_HEIGHT / 2])
    cuts = [_cyl(r.bore_diameter / 2, BORE_DEPTH + 0.01, HOUSING_HEIGHT - BORE_DEPTH, 128) for r in ROTORS]
    for c, r in zip(cuts, ROTORS):
        c.apply_translation([r.bore_x, 0, 0])
    return trimesh.boolean.difference([box, *cuts], engine="manifold")


def _rotor_mesh(r: RotorSpec) -> trimesh.Trimesh:
    body = _cyl(r.diameter / 2, r.length, 0.0, 128)
    shaft = _cyl(SHAFT_DIAMETER / 2, SHAFT_LENGTH, r.length - 0.001, 48)
    return trimesh.boolean.union([body, shaft], engine="manifold")


def _lid_mesh() -> trimesh.Trimesh:
    plate = trimesh.creation.box(extents=[0.26, 0.14, LID_THICKNESS])
    plate.apply_translation([0, 0, LID_THICKNESS / 2])
    holes = []
    for r in ROTORS:
        h = _cyl(LID_HOLE_DIAMETER / 2, LID_THICKNESS + 0.01, -0.005, 48)
        h.apply_translation([r.bore_x, 0, 0])
        holes.append(h)
    return trimesh.boolean.difference([plate, *holes], engine="manifold")


def compressor_cell(mesh_dir: Path, with_pairs: bool = True) -> Cell:
    """The compressor cell. Meshes (m, part frames) are written to `mesh_dir` once."""
    mesh_dir = Path(mesh_dir)
    mesh_dir.mkdir(parents=True, exist_ok=True)
    meshes = {"housing": _housing_mesh, "lid": _lid_mesh,
              **{r.name: (lambda r=r: _rotor_mesh(r)) for r in ROTORS}}
    for name, make in meshes.items():
        path = mesh_dir / f"{name}.stl"
        if not path.exists():
            tmp = path.with_suffix(".tmp.stl")
            make().export(tmp)
            tmp.replace(path)
    at = lambda xyz: FramedPose(xyz=list(xyz), wxyz=IDENTITY, relative_to="world")  # noqa: E731
    housing_frames = []
    for r in ROTORS:
        short = r.name.split("_")[0]
        housing_frames.append(_frame(f"{short}_bore", (r.bore_x, 0.0, HOUSING_HEIGHT)))
        housing_frames.append(_frame(f"{short}_bore_bottom", (r.bore_x, 0.0, HOUSING_HEIGHT - BORE_DEPTH)))
    housing_frames.append(_frame("housing_top", (0.0, 0.0, HOUSING_HEIGHT)))
    parts = [
        WorldPart(name="housing", mesh="housing.stl", pose=at((0.0, 0.0, 0.0)), fixed=True, material="cast_iron",
                  frames=housing_frames),
    ]
    for r in ROTORS:
        top = r.length + SHAFT_LENGTH
        parts.append(WorldPart(
            name=r.name, mesh=f"{r.name}.stl", pose=at((r.stand_xy[0], r.stand_xy[1], SHELF_HEIGHT)), material="steel",
            mass=1.5, symmetry_frame=f"{r.name}_axis",
            frames=[_frame(f"{r.name}_grasp", (0, 0, top - GRASP_BELOW_SHAFT_TOP), DOWN, role="grasp"),
                    _frame(f"{r.name}_tip", (0, 0, 0), DOWN, role="task"),
                    _frame(f"{r.name}_axis", (0, 0, 0))]))
    parts.append(WorldPart(
        name="lid", mesh="lid.stl", pose=at((0.0, 0.28, SHELF_HEIGHT)), material="aluminium", mass=0.8,
        frames=[_frame("lid_grasp", (0, 0, LID_THICKNESS), DOWN, role="grasp"),
                _frame("lid_bottom", (0, 0, 0), DOWN, role="task")]))
    world = WorldModel(mesh_root=str(mesh_dir), parts=parts,
                       robot_base=FramedPose(xyz=list(ROBOT_BASE_XYZ), wxyz=IDENTITY, relative_to="world"))
    cell = Cell(world=world, rotors=ROTORS, home_q=np.array(HOME_Q))
    if with_pairs:
        cell.pairs = rotor_pairs()
    return cell


def rotor_pairs() -> list:
    """The analytic peg/bore pairs of the two rotors (the contact model's PegInHole)."""
    from skills.contact import PegInHole

    return [PegInHole.from_diameters(r.name, f"{r.name}_tip", "housing", f"{r.name.split('_')[0]}_bore",
                                     peg_diameter=r.diameter, hole_diameter=r.bore_diameter, hole_depth=BORE_DEPTH,
                                     peg_chamfer=CHAMFER, hole_chamfer=CHAMFER, peg_length=r.length,
                                     top_face_width=0.04)
            for r in ROTORS]


@dataclass
class CellSim:
    """Everything one run needs: the cell, the robot model, the contact model, the sim and the runner."""

    cell: Cell
    robot: object
    contact: object
    sim: object
    runner: object


CELL_CONTACT_STIFFNESS = 1.0e5  # N/m: steel on cast iron through the gripper's and arm's compliance


def make_cell_sim(cell: Cell, config=None, contact_params=None, sensor_noise: tuple[float, float] = (0.0, 0.0),
                  sensor_bias=(0.0,) * 6, solver: str = "qp", q0=None) -> CellSim:
    """Build the robot, contact model, F/T sensor, simulator and skill runner for a cell."""
    from skills.atomic.runner import SkillRunner
    from skills.contact import ContactModel, ContactParams, FTSensor
    from skills.robot import load_robot
    from skills.sim.simulator import SimConfig, Simulator

    config = config or SimConfig()
    robot = load_robot()
    params = contact_params or ContactParams(stiffness=CELL_CONTACT_STIFFNESS)
    contact = ContactModel(cell.world, params, pairs=cell.pairs)
    sensor = FTSensor(bias=sensor_bias, noise_std=sensor_noise, seed=config.seed)
    sim = Simulator(robot, cell.world, cell.home_q if q0 is None else q0, config, contact=contact, sensor=sensor)
    return CellSim(cell, robot, contact, sim, SkillRunner(sim, robot, solver=solver))
