"""The robot cell around the compressor sample: the world the atomic skills run against.

`compressor_cell()` reads the committed world model `cad_samples/compressor/world.json` (the skills layer's
own format; the service writes it from the package and the default cell, `python -m
assembly_service.execution.world`, and a test keeps it fresh): the fixture and the housing where the package
puts them (world = assembly frame), the rotors and the lid presented upright on a shelf beside it, and the
robot base placed so that every grasp, pre-hole and insertion pose is well inside the iiwa's reach and joint
limits. The task parameters come from the world's mates; no module of `skills/` reads the package format.

Frame conventions are the package's: a grasp frame's `approach` (in its own axes) is the direction the
TCP's z must point when grasping; a task frame sits on the peg axis at the top of its tip chamfer, z
along the insertion; a bore frame sits at the mouth with z out of the hole (the contact model's PegInHole
convention).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from skills.sim.grasp import DEFAULT_GRASP
from skills.world import FramedPose, Pose, WorldFrame, WorldModel, WorldPart

REPO_ROOT = Path(__file__).resolve().parents[2]
COMPRESSOR_WORLD = REPO_ROOT / "cad_samples" / "compressor" / "world.json"
IDENTITY = [1.0, 0.0, 0.0, 0.0]
FLIP_Y = [0.0, 0.0, 1.0, 0.0]  # 180° about y: z → −z, x → −x

# The loose parts are presented on a shelf this high (the default cell's feeders, world.json): the layout's
# reach and joint ranges are tuned to it (at z = 0 a 170° turn about the rotor axis runs joint 7 into its limit).
SHELF_HEIGHT = 0.25
ROBOT_BASE_XYZ = (-0.45, 0.0, 0.0)
# a tool-down configuration above the housing, clear of every limit
HOME_Q = (0.0, 0.45, 0.0, -1.45, 0.0, math.pi - 1.9, 0.0)
CELL_CONTACT_STIFFNESS = 1.0e5  # N/m: the default pair, through the gripper's and arm's compliance
# N/m: the steel rotors on the aluminium housing: a seat then gives F/k = 0.03 mm under the paper's forces
ROTOR_SEAT_STIFFNESS = 1.0e6


def cell_contact_params(**overrides) -> "ContactParams":
    """The cell's contact parameters: CELL_CONTACT_STIFFNESS, and steel on aluminium at ROTOR_SEAT_STIFFNESS."""
    from skills.contact import ContactParams, MaterialPair

    return ContactParams(**{"stiffness": CELL_CONTACT_STIFFNESS,
                            "pairs": [MaterialPair(a="steel", b="aluminium", stiffness=ROTOR_SEAT_STIFFNESS)],
                            **overrides})


def stiffest(params: "ContactParams") -> float:
    """The largest normal stiffness the parameters configure (what bounds the admittance gains)."""
    return max([params.stiffness, *(p.stiffness for p in params.pairs if p.stiffness is not None)])

# Table II of paper 4 (the fuzzy layer infers these; the tests use the published values)
TABLE_II = {"small_rotor": {"insertion_force": -31.1, "dither_amplitude": 1.13},
            "big_rotor": {"insertion_force": -33.5, "dither_amplitude": 1.33}}


@dataclass
class InsertTask:
    """The application parameters of one insert task, read from the package."""

    name: str
    part: str
    grasp_frame: str
    task_frame: str
    hole_part: str
    hole_frame: str
    peg_diameter: float
    hole_diameter: float
    depth: float
    peg_chamfer: float
    hole_chamfer: float

    @property
    def seat_depth(self) -> float:
        """The task frame's depth below the hole frame when seated: the bore's depth less the tip chamfer it sits
        above (the CAD assembled pose, checked against the package's placements in tests/skills)."""
        return self.depth - self.peg_chamfer

    def seated_pose(self, world: WorldModel) -> np.ndarray:
        """The part in the hole part's frame when seated: its task frame at the seat on the hole's axis, z into
        the hole (the turn about the axis is the package's convention for task frames, x kept)."""
        _, hole = world.frame_owner(self.hole_frame)
        _, task = world.frame_owner(self.task_frame)
        T_hole_task = np.diag([1.0, -1.0, -1.0, 1.0])
        T_hole_task[2, 3] = -self.seat_depth
        return hole.matrix() @ T_hole_task @ np.linalg.inv(task.matrix())


@dataclass
class PlaceTask:
    name: str
    part: str
    grasp_frame: str
    task_frame: str
    seat_part: str
    seat_frame: str


@dataclass
class Cell:
    world: WorldModel
    home_q: np.ndarray
    inserts: dict[str, InsertTask]
    places: dict[str, PlaceTask]
    pairs: list = field(default_factory=list)

    def insert_for(self, part: str) -> InsertTask:
        return next(t for t in self.inserts.values() if t.part == part)


def compressor_cell(world_path: Path = COMPRESSOR_WORLD, with_pairs: bool = True) -> Cell:
    """The compressor cell from its committed world model (start state: loose parts on the shelf), with the
    application parameters of its insert and place tasks read from the world's mates."""
    world_path = Path(world_path)
    world = WorldModel.model_validate_json(world_path.read_text())
    world = world.model_copy(update={"mesh_root": str(world_path.parent)})
    inserts, places = {}, {}
    for m in world.mates:
        grasp = next(f.name for f in world.part(m.moving_part).frames if f.role == "grasp")
        if m.kind == "peg_in_hole":
            inserts[m.name] = InsertTask(m.name, m.moving_part, grasp, m.moving_frame, m.fixed_part, m.fixed_frame,
                                         m.peg_diameter, m.hole_diameter, m.depth, m.peg_chamfer, m.hole_chamfer)
        elif m.kind == "seat":
            places[m.name] = PlaceTask(m.name, m.moving_part, grasp, m.moving_frame, m.fixed_part, m.fixed_frame)
    cell = Cell(world=world, home_q=np.array(HOME_Q), inserts=inserts, places=places)
    if with_pairs:
        cell.pairs = insert_pairs(cell)
    return cell


def insert_pairs(cell: Cell) -> list:
    """The contact model's analytic peg/bore pair for every insert task.

    The package's task frames sit at the top of the peg's tip chamfer, so the tip face is `peg_chamfer`
    further along their z (`tip_offset`)."""
    from skills.contact import PegInHole

    return [PegInHole.from_diameters(t.part, t.task_frame, t.hole_part, t.hole_frame, peg_diameter=t.peg_diameter,
                                     hole_diameter=t.hole_diameter, hole_depth=t.depth, peg_chamfer=t.peg_chamfer,
                                     hole_chamfer=t.hole_chamfer, peg_length=t.depth, top_face_width=0.04,
                                     tip_offset=t.peg_chamfer)
            for t in cell.inserts.values()]


@dataclass
class CellSim:
    """Everything one run needs: the cell, the robot model, the contact model, the sim and the runner."""

    cell: Cell
    robot: object
    contact: object
    sim: object
    runner: object


def make_cell_sim(cell: Cell, config=None, contact_params=None, sensor_noise: tuple[float, float] = (0.0, 0.0),
                  sensor_bias=(0.0,) * 6, solver: str = "qp", q0=None, compiled_contact: bool | None = None,
                  scenario=None, grasp=DEFAULT_GRASP) -> CellSim:
    """Build the robot, contact model, F/T sensor, simulator and skill runner for a cell.

    The cell's world is the robot's belief; the simulator is built from `scenario`'s truth drawn from it
    (no scenario: the truth is the belief). `compiled_contact` is ContactModel's `compiled` (None: the C
    kernel when it is built; False: pure Python). `grasp`: the gripper's hold, the simulator's slip and the
    runner's rotational stiffness (None: a rigid hand, for tests that need one)."""
    from skills.atomic.runner import SkillRunner
    from skills.robot import load_robot
    from skills.scenario import Scenario, sample_truth
    from skills.sim.truth import build_simulator

    robot = load_robot()
    truth = sample_truth(cell.world, scenario or Scenario())
    sim = build_simulator(robot, truth, cell.home_q if q0 is None else q0, config=config, pairs=cell.pairs,
                          contact_params=contact_params or cell_contact_params(),
                          sensor_noise=sensor_noise, sensor_bias=sensor_bias, compiled_contact=compiled_contact,
                          grasp=grasp)
    k = stiffest(contact_params or cell_contact_params())  # the configured stiffness, not the truth's
    return CellSim(cell, robot, sim.contact, sim, SkillRunner(sim, robot, solver=solver, world=cell.world,
                                                              contact_stiffness=k, grasp=grasp))


# --- a screw cell (the compressor has no screw task): a coarse cap screw and a threaded block ------
# The iiwa's last joint turns less than one revolution (±175°) and the gripper does not re-grasp, so
# the thread is a coarse one (6 mm lead) engaged over 0.7 turn, like a cap or a two-start plug.
CAP = {"diameter": 0.03, "pitch": 0.006, "engagement": 0.0042, "shank": 0.02, "head_d": 0.04, "head_h": 0.01}


def screw_cell(mesh_dir: Path, thread_start: float = 0.0, cross_thread_tolerance: float = math.radians(3.0),
               cross_thread_stiffness_ratio: float = 30.0) -> Cell:
    """A block with a coarse threaded hole and a cap screw on the shelf, with the contact model's ScrewThread."""
    import trimesh

    from skills.contact import ScrewThread

    mesh_dir = Path(mesh_dir)
    mesh_dir.mkdir(parents=True, exist_ok=True)
    d, top = CAP["diameter"], 0.03
    if not (mesh_dir / "block.stl").exists():
        block = trimesh.creation.box(extents=[0.06, 0.06, top])
        block.apply_translation([0, 0, top / 2])
        hole = trimesh.creation.cylinder(radius=d / 2, height=0.05, sections=64)
        hole.apply_translation([0, 0, top])
        trimesh.boolean.difference([block, hole], engine="manifold").export(mesh_dir / "block.stl")
        shank = trimesh.creation.cylinder(radius=d / 2, height=CAP["shank"], sections=48)
        shank.apply_translation([0, 0, CAP["shank"] / 2])
        head = trimesh.creation.cylinder(radius=CAP["head_d"] / 2, height=CAP["head_h"], sections=6)
        head.apply_translation([0, 0, CAP["shank"] + CAP["head_h"] / 2 - 1e-4])
        trimesh.boolean.union([shank, head], engine="manifold").export(mesh_dir / "bolt.stl")
    at = lambda xyz: FramedPose(xyz=list(xyz), wxyz=IDENTITY, relative_to="world")  # noqa: E731
    head_top = CAP["shank"] + CAP["head_h"]
    world = WorldModel(mesh_root=str(mesh_dir), robot_base=FramedPose(xyz=list(ROBOT_BASE_XYZ), wxyz=IDENTITY,
                                                                      relative_to="world"), parts=[
        WorldPart(name="block", mesh="block.stl", pose=at((0.05, 0.0, 0.0)), fixed=True, material="steel",
                  frames=[WorldFrame(name="block_hole", pose=Pose(xyz=[0, 0, top], wxyz=IDENTITY))]),
        WorldPart(name="bolt", mesh="bolt.stl", pose=at((0.05, -0.22, SHELF_HEIGHT)), material="steel", mass=0.05,
                  frames=[WorldFrame(name="bolt_grasp", role="grasp", pose=Pose(xyz=[0, 0, head_top], wxyz=IDENTITY),
                                     approach=[0.0, 0.0, -1.0]),
                          WorldFrame(name="bolt_tip", role="task", pose=Pose(xyz=[0, 0, 0], wxyz=[0.0, 1.0, 0.0, 0.0]))]),
    ])
    cell = Cell(world=world, home_q=np.array(HOME_Q), inserts={}, places={})
    cell.pairs = [ScrewThread("bolt", "bolt_tip", "block", "block_hole", nominal_diameter=d, pitch=CAP["pitch"],
                              engagement_length=CAP["engagement"], thread_start=thread_start,
                              head_radius=CAP["head_d"] / 2, cross_thread_tolerance=cross_thread_tolerance,
                              cross_thread_stiffness_ratio=cross_thread_stiffness_ratio)]
    return cell
