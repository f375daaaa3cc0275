"""The insertion trial: one cylinder_insert of a peg into its bore, of a given geometry, through the full robot.

The tuning campaign's unit of work. The cell is the smallest that still runs the real skill: the iiwa at its
tool-down home pose, a peg of the trial's geometry in the gripper, and a bore block coaxial below it, 2 mm
under the peg's tip. The robot closes the gripper, then runs `cylinder_insert` with the trial's force and
dither through the skill runner, the CLIK controller, the simulator and the contact model's peg/bore pair.

The perturbations are drawn from the trial's seed: the peg's pose error in the hand (params `hand_error_mm`,
lateral per axis, and `hand_error_deg`, tilt about the TCP's x and y; the robot does not know it and believes
the nominal grasp: its belief world has the peg where the grasp should put it, the simulator's truth has it
where it is), and from the perturbation ranges μ, the contact stiffness and the F/T bias (the presentation and
grasp-slip ranges do not apply: the peg starts in the hand, and its error there is the hand error).
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from assembly_service.campaigns.record import ForceTrace, PoseError, TaskRecord, TrialRecord
from assembly_service.campaigns.spec import Geometry, Perturbation, TrialInput
from skills.atomic import library as L
from skills.atomic.runner import SkillResult, SkillRunner
from skills.contact import ContactModel, ContactParams, FTSensor, PegInHole
from skills.robot import load_robot
from skills.sim.cell import CELL_CONTACT_STIFFNESS, HOME_Q, ROBOT_BASE_XYZ
from skills.sim.simulator import SimConfig, Simulator
from skills.world import FramedPose, Pose, WorldFrame, WorldModel, WorldPart

START_GAP = 0.002       # m between the peg's tip and the bore's mouth when the skill starts
GRIP_STUB = 0.03        # m of peg above the insertion length, where the fingers hold it
MU = 0.15               # nominal friction, steel on aluminium (ContactParams' default)
FT_NOISE = (0.2, 0.01)  # N, N m: the sensor's noise (standard deviation per axis)
TRACE_POINTS = 250      # samples kept of a failure's force trace
IDENTITY = [1.0, 0.0, 0.0, 0.0]
DOWN = [0.0, 1.0, 0.0, 0.0]  # a half turn about x: z points down, into the bore


def chamfer(geometry: Geometry) -> float:
    """The peg's and the bore's chamfer, m: 1 mm, or 5 % of the diameter on small pegs."""
    return min(1e-3, 0.05 * geometry.diameter_mm / 1000)


def draw(perturbation: Perturbation, hand_mm: float, hand_deg: float, seed: int) -> dict[str, Any]:
    """The perturbations of one trial, uniform within ±range, from its own generator (every value is drawn,
    so turning one range on leaves the other draws of a seed as they were)."""
    rng = np.random.default_rng(seed)
    u = lambda r, n=1: (rng.uniform(-1.0, 1.0, n) * r).tolist()  # noqa: E731
    return {"lateral_mm": u(hand_mm, 2), "tilt_deg": u(hand_deg, 2),
            "mu_factor": 1.0 + u(perturbation.mu_scale)[0], "stiffness_factor": 1.0 + u(perturbation.stiffness_scale)[0],
            "ft_bias": u(perturbation.ft_bias_n, 3) + u(perturbation.ft_bias_nm, 3)}


def _rot_xy(ax: float, ay: float) -> np.ndarray:
    cx, sx, cy, sy = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay)
    return np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]]) @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])


def _hand_error(T_part_tcp: np.ndarray, sampled: dict[str, Any]) -> np.ndarray:
    """The peg's true pose in the hand relative to the believed one (TCP axes): tilted about its tip, which
    is shifted laterally, so the tip lands where the lateral error says whatever the peg's length."""
    tip = np.linalg.inv(T_part_tcp)[:3, 3]  # the tip face's centre (the part origin) in TCP axes
    E = np.eye(4)
    E[:3, :3] = _rot_xy(*np.radians(sampled["tilt_deg"]))
    E[:3, 3] = tip - E[:3, :3] @ tip
    E[:2, 3] += np.asarray(sampled["lateral_mm"]) / 1000
    return E


def _worlds(geometry: Geometry, T_world_tcp: np.ndarray,
            sampled: dict[str, Any]) -> tuple[WorldModel, WorldModel, PegInHole]:
    """(belief, truth, pair): the peg in the hand where the robot believes it (the nominal grasp) and where it
    is (with the drawn hand error), and its bore block, coaxial with the nominal grasp."""
    length, diameter = geometry.length_mm / 1000, geometry.diameter_mm / 1000
    c = chamfer(geometry)
    grasp = WorldFrame(name="peg_grasp", role="grasp", pose=Pose(xyz=[0, 0, length + GRIP_STUB], wxyz=IDENTITY),
                       approach=[0.0, 0.0, -1.0])
    tip = WorldFrame(name="peg_tip", role="task", pose=Pose(xyz=[0, 0, c], wxyz=DOWN))
    T_part_tcp = grasp.pose.matrix() @ grasp.tcp_offset()
    T_nominal = T_world_tcp @ np.linalg.inv(T_part_tcp)   # the peg where the robot believes it is
    T_peg = T_world_tcp @ _hand_error(T_part_tcp, sampled) @ np.linalg.inv(T_part_tcp)
    mouth = T_nominal[:3, 3] - [0.0, 0.0, START_GAP]
    at = lambda T: FramedPose(**Pose.from_matrix(T).model_dump(), relative_to="world")  # noqa: E731
    peg = WorldPart(name="peg", mesh="peg.stl", material="steel", frames=[grasp, tip], pose=at(T_nominal))
    block = WorldPart(name="block", mesh="block.stl", fixed=True, material="aluminium",
                      pose=FramedPose(xyz=mouth.tolist(), wxyz=IDENTITY, relative_to="world"),
                      frames=[WorldFrame(name="bore", pose=Pose(xyz=[0, 0, 0], wxyz=IDENTITY))])
    belief = WorldModel(mesh_root=".", robot_base=FramedPose(xyz=list(ROBOT_BASE_XYZ), wxyz=IDENTITY,
                                                             relative_to="world"), parts=[peg, block])
    truth = belief.model_copy(update={"parts": [peg.model_copy(update={"pose": at(T_peg)}), block]})
    pair = PegInHole.from_diameters("peg", "peg_tip", "block", "bore", peg_diameter=diameter,
                                    hole_diameter=diameter + geometry.clearance_mm / 1000, hole_depth=length,
                                    peg_chamfer=c, hole_chamfer=c, peg_length=length + GRIP_STUB,
                                    top_face_width=0.04, tip_offset=c)
    return belief, truth, pair


def _pose_error(sim: Simulator, length: float) -> PoseError:
    """The peg against its seat: tip face on the bore's bottom, coaxial (rotation about the axis is free)."""
    T_rel = np.linalg.inv(sim.part_pose["block"]) @ sim.part_pose["peg"]
    axis = T_rel[:3, 2]  # the peg's body axis; seated it is the bore's z
    return PoseError(position_m=float(np.linalg.norm(T_rel[:3, 3] - [0.0, 0.0, -length])),
                     angle_rad=float(math.acos(max(-1.0, min(1.0, axis[2])))))


def _trace(result: SkillResult, setpoint: float) -> ForceTrace:
    step = max(1, len(result.log) // TRACE_POINTS)
    return ForceTrace(t=[round(v, 4) for v in result.column("t")[::step].tolist()],
                      fz=[round(v, 3) for v in result.column("fz")[::step].tolist()], setpoint=setpoint)


def run_insertion(trial: TrialInput) -> TrialRecord:
    """One insertion (see the module docstring); a pure function of the trial input. The force and dither are
    the params' `insertion_force`/`dither_amplitude`, or `process[geometry name][rulebase]` (a comparison)."""
    prm = trial.params
    geometry = Geometry.model_validate(prm["geometry"])
    process = prm if "insertion_force" in prm else prm["process"][geometry.name][prm["rulebase"]]
    force, dither = float(process["insertion_force"]), float(process["dither_amplitude"])
    sampled = draw(trial.perturbation, float(prm.get("hand_error_mm", 0.0)), float(prm.get("hand_error_deg", 0.0)),
                   trial.seed)
    robot = load_robot()
    q0 = np.array(HOME_Q)
    T_world_base = np.eye(4)
    T_world_base[:3, 3] = ROBOT_BASE_XYZ
    belief, truth, pair = _worlds(geometry, T_world_base @ robot.fk(q0, robot.tcp), sampled)
    params = ContactParams(stiffness=CELL_CONTACT_STIFFNESS * sampled["stiffness_factor"], mu=MU * sampled["mu_factor"])
    contact = ContactModel(truth, params, pairs=[pair], load_meshes=False)  # the pair is all that can touch
    sensor = FTSensor(bias=sampled["ft_bias"], noise_std=FT_NOISE, seed=trial.seed)
    sim = Simulator(robot, truth, q0, SimConfig(seed=trial.seed), contact=contact, sensor=sensor)
    runner = SkillRunner(sim, robot, world=belief)  # the robot knows the nominal grasp, not the error
    grasp = runner.run(L.close_gripper())
    seat = geometry.length_mm / 1000 - chamfer(geometry)  # the task frame's depth below the mouth, seated
    insert = (runner.run(L.cylinder_insert("peg_tip", force, dither, depth=seat, hole_frame="bore",
                                           timeout=float(prm.get("timeout_s", 20.0))))
              if grasp.ok else grasp)
    ok = grasp.ok and insert.ok
    forces = insert.log[:, 8:11] if len(insert.log) else np.zeros((1, 3))
    task = TaskRecord(task="insert", status="succeeded" if ok else "failed", event=None if ok else insert.event,
                      duration_s=float(insert.t), peak_force_n=float(np.sqrt((forces ** 2).sum(axis=1)).max()),
                      pose_error=_pose_error(sim, geometry.length_mm / 1000),
                      attempts=[{"event": insert.event, "ok": ok}],
                      trace=None if ok or not len(insert.log) else _trace(insert, force))
    size = float(np.hypot(*sampled["lateral_mm"]))
    return TrialRecord(index=trial.index, seed=trial.seed, params=prm, sampled=sampled, perturbation_size_mm=size,
                       success=ok, event=task.event, tasks=[task])
