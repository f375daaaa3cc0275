"""Geometry for the contact tests and benchmark: the committed compressor package, and synthetic parts.

`package_world()` reads cad_samples/compressor/package; `package_pair(task)` is the PegInHole of
one of its insert tasks; `pose_above()` places a peg relative to its hole. The synthetic parts are
built with trimesh (+ manifold3d for booleans): a chamfered peg and bore block revolved with the
same number of sections from the same angle, so their polygon flats are parallel (FACTS.md:
unequal sections give false collisions at small clearance); a block and a plate; a plate with a
through hole over a pin; an M8 screw and a threaded block. Frames follow the PegInHole conventions.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import trimesh

from skills.world import FramedPose, Pose, WorldFrame, WorldModel, WorldPart

from .peg_hole import PegInHole

IDENTITY = [1.0, 0.0, 0.0, 0.0]
DOWN = [0.0, 1.0, 0.0, 0.0]  # a half turn about x: z points down


def peg_mesh(radius: float, length: float, chamfer: float, sections: int) -> trimesh.Trimesh:
    """A chamfered cylinder in its own frame: tip face at z = 0, body along +z."""
    profile = [(0.0, 0.0), (radius - chamfer, 0.0), (radius, chamfer), (radius, length), (0.0, length)]
    return trimesh.creation.revolve(np.array(profile), sections=sections)


def bore_block(radius: float, depth: float, chamfer: float, sections: int, outer: float = 0.06) -> trimesh.Trimesh:
    """A round block around one bore, mouth at z = 0 (for the FCL comparison)."""
    bottom = depth + 0.01
    profile = [(0.0, -bottom), (outer, -bottom), (outer, 0.0), (radius + chamfer, 0.0), (radius, -chamfer),
               (radius, -depth), (0.0, -depth)]
    return trimesh.creation.revolve(np.array(profile), sections=sections)


def plate_and_block(directory: Path) -> WorldModel:
    """A fixed plate (top face at z = 0) and a 40 mm cube to press on it (for the plane tests)."""
    directory.mkdir(parents=True, exist_ok=True)
    move = trimesh.transformations.translation_matrix
    plate = trimesh.creation.box(extents=(0.4, 0.4, 0.02), transform=move((0, 0, -0.01)))
    block = trimesh.creation.box(extents=(0.04, 0.04, 0.04), transform=move((0, 0, 0.02)))
    plate.export(directory / "plate.stl")
    block.export(directory / "block.stl")
    return WorldModel(
        mesh_root=str(directory),
        robot_base=FramedPose(xyz=[0.0, -0.6, 0.0], wxyz=IDENTITY, relative_to="world"),
        parts=[
            WorldPart(name="plate", mesh="plate.stl", fixed=True, material="steel",
                      pose=FramedPose(xyz=[0.0, 0.0, 0.0], wxyz=IDENTITY, relative_to="world")),
            WorldPart(name="block", mesh="block.stl", material="aluminium",
                      pose=FramedPose(xyz=[0.0, 0.0, 0.05], wxyz=IDENTITY, relative_to="world")),
        ],
    )


def rot_xy(ax: float, ay: float) -> np.ndarray:
    cx, sx, cy, sy = math.cos(ax), math.sin(ax), math.cos(ay), math.sin(ay)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    return Ry @ Rx


# --- the committed compressor package -----------------------------------------------------------
REPO_ROOT = Path(__file__).resolve().parents[2]
PACKAGE_DIR = REPO_ROOT / "cad_samples" / "compressor" / "package"


def package_world(package_dir: Path = PACKAGE_DIR) -> tuple[WorldModel, dict[str, dict]]:
    """The assembly package as a world (world = assembly frame, parts where the package puts them).

    Reads assembly.json directly (skills never imports assembly_service). Returns the world and
    the package's insert tasks by moving part, each with its parameters and frame names.
    """
    import json

    doc = json.loads((package_dir / "assembly.json").read_text())
    frames: dict[str, list[WorldFrame]] = {}
    for f in doc["frames"]:
        frames.setdefault(f["part"], []).append(WorldFrame(
            name=f["name"], role=f["role"], pose=Pose(xyz=f["pose"]["xyz"], wxyz=f["pose"]["wxyz"]),
            approach=f.get("approach")))
    parts = [WorldPart(name=p["name"], mesh=p["mesh"], fixed=p["fixed"], material=(p.get("material") or {}).get("name"),
                       pose=FramedPose(xyz=p["placement"]["xyz"], wxyz=p["placement"]["wxyz"], relative_to="world"),
                       frames=frames.get(p["name"], []))
             for p in doc["parts"]]
    world = WorldModel(mesh_root=str(package_dir), parts=parts,
                       robot_base=FramedPose(xyz=[-0.45, 0.0, 0.0], wxyz=IDENTITY, relative_to="world"))
    inserts = {t["moving_part"]: t for t in doc["tasks"] if t["type"] == "insert"}
    return world, inserts


def package_pair(task: dict, **kw) -> PegInHole:
    """The PegInHole of a package insert task (its task frame sits on the peg axis at the chamfer top)."""
    prm = task["parameters"]
    args = dict(peg_diameter=prm["peg_diameter"], hole_diameter=prm["hole_diameter"],
                hole_depth=prm["insertion_length"], peg_chamfer=prm["peg_chamfer"], hole_chamfer=prm["hole_chamfer"],
                peg_length=prm["insertion_length"], tip_offset=prm["peg_chamfer"], top_face_width=0.02)
    args.update(kw)
    return PegInHole.from_diameters(task["moving_part"], task["task_frame"], task["fixed_part"], task["fixed_frame"],
                                    **args)


def pose_above(world: WorldModel, pair: PegInHole, height: float, lateral=(0.0, 0.0), tilt=(0.0, 0.0)) -> np.ndarray:
    """World pose of the peg part that puts its tip `height` above the hole mouth (negative: inside),
    offset by `lateral` (hole-frame x, y) and tilted by `tilt` (about hole-frame x, y, through the tip)."""
    hole = world.part(pair.hole_part)
    T_mouth = hole.pose.matrix() @ pair.T_hole_part_frame
    T_tip = np.eye(4)
    # the peg frame's z (out of the tip) points into the hole: a half turn about x, then the tilt
    T_tip[:3, :3] = rot_xy(*tilt) @ np.diag([1.0, -1.0, -1.0])
    T_tip[:3, 3] = [lateral[0], lateral[1], height]
    T_world_tip = T_mouth @ T_tip
    return T_world_tip @ np.linalg.inv(pair.T_peg_part_frame)


# --- a screw and a threaded block (for the thread model) -------------------------------------------
M8 = dict(nominal_diameter=0.008, pitch=0.00125, engagement_length=0.012)


def screw_world(directory: Path, sections: int = 64) -> WorldModel:
    """An M8 screw (tip face at its origin, body along +z) above a block with a 16 mm threaded hole."""
    directory.mkdir(parents=True, exist_ok=True)
    d, depth = M8["nominal_diameter"], 0.016
    peg_mesh(d / 2, 0.02, M8["pitch"] / 2, sections).export(directory / "screw.stl")
    bore_block(d / 2, depth, M8["pitch"] / 2, sections, outer=0.015).export(directory / "block.stl")
    return WorldModel(
        mesh_root=str(directory),
        robot_base=FramedPose(xyz=[0.0, -0.5, 0.0], wxyz=IDENTITY, relative_to="world"),
        parts=[
            WorldPart(name="block", mesh="block.stl", fixed=True, material="steel",
                      pose=FramedPose(xyz=[0.0, 0.0, 0.0], wxyz=IDENTITY, relative_to="world"),
                      frames=[WorldFrame(name="block_thread", pose=Pose(xyz=[0.0, 0.0, 0.0], wxyz=IDENTITY))]),
            WorldPart(name="screw", mesh="screw.stl", material="steel",
                      pose=FramedPose(xyz=[0.0, 0.0, 0.01], wxyz=IDENTITY, relative_to="world"),
                      frames=[WorldFrame(name="screw_tip", pose=Pose(xyz=[0.0, 0.0, 0.0], wxyz=DOWN))]),
        ],
    )


# --- a plate with a chamfered through hole, lowered over a fixed pin (a held hole) -----------------
PIN = dict(radius=0.012, hole_radius=0.0121, chamfer=0.001, plate=0.02, length=0.06)


def pin_and_plate(directory: Path, sections: int = 128) -> WorldModel:
    """A fixed pin standing on the world origin (tip up at z = 0.06) and a 20 mm plate above it
    with a chamfered through hole; frames `pin_tip` (z up, out of the tip) and `plate_hole` (at
    the plate's underside, z down: out of the hole towards the pin)."""
    directory.mkdir(parents=True, exist_ok=True)
    r, R, c, t, L = PIN["radius"], PIN["hole_radius"], PIN["chamfer"], PIN["plate"], PIN["length"]
    pin_profile = np.array([(0.0, 0.0), (r, 0.0), (r, L - c), (r - c, L), (0.0, L)])
    pin = trimesh.creation.revolve(pin_profile, sections=sections)
    plate = trimesh.creation.box(extents=(0.08, 0.08, t),
                                 transform=trimesh.transformations.translation_matrix((0, 0, t / 2)))
    # the hole: chamfered at the underside (z = 0), where the pin enters
    cavity = trimesh.creation.revolve(np.array([(0.0, -0.01), (R + c + 0.01, -0.01), (R + c, 0.0), (R, c),
                                                (R, t + 0.01), (0.0, t + 0.01)]), sections=sections)
    trimesh.boolean.difference([plate, cavity], engine="manifold").export(directory / "plate.stl")
    pin.export(directory / "pin.stl")
    return WorldModel(
        mesh_root=str(directory),
        robot_base=FramedPose(xyz=[0.0, -0.5, 0.0], wxyz=IDENTITY, relative_to="world"),
        parts=[
            WorldPart(name="pin", mesh="pin.stl", fixed=True, material="steel",
                      pose=FramedPose(xyz=[0.0, 0.0, 0.0], wxyz=IDENTITY, relative_to="world"),
                      frames=[WorldFrame(name="pin_tip", pose=Pose(xyz=[0.0, 0.0, L], wxyz=IDENTITY))]),
            WorldPart(name="plate", mesh="plate.stl", material="aluminium",
                      pose=FramedPose(xyz=[0.0, 0.0, L + 0.01], wxyz=IDENTITY, relative_to="world"),
                      frames=[WorldFrame(name="plate_hole", pose=Pose(xyz=[0.0, 0.0, 0.0], wxyz=DOWN))]),
        ],
    )


def pin_pair() -> PegInHole:
    return PegInHole("pin", "pin_tip", "plate", "plate_hole", peg_radius=PIN["radius"], hole_radius=PIN["hole_radius"],
                     hole_depth=PIN["plate"], peg_chamfer=PIN["chamfer"], hole_chamfer=PIN["chamfer"],
                     peg_length=PIN["length"], through=True, top_face_width=0.02)
