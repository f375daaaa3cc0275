"""The executor's belief: a `skills.world.WorldModel` built from an assembly package and a robot cell.

World = the cell's world frame. Fixed parts sit where the package assembles them (the cell's assembly frame);
loose parts sit on their presentation frames. Insert and screw tasks become the world's `mates`. The cell's
frames (tool stands) become frames of the first fixed part, the one part of the cell that never moves, so a
skill names them like any other frame. This module is the only one that reads both formats.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from assembly_service.package.models import AssemblyPackage, InsertParameters, PlaceParameters, ScrewParameters
from assembly_service.planning.cell import ASSEMBLY_FRAME, WORLD_FRAME, CellConfig
from assembly_service.planning.errors import PlanningError
from assembly_service.planning.geometry import pose_matrix
from skills.world import FramedPose, Mate, Pose, WorldFrame, WorldModel, WorldPart


def cell_frames(cell: CellConfig) -> dict[str, np.ndarray]:
    """Every named frame of the cell, as a 4x4 pose in the world frame."""
    poses = {f.name: f.pose for f in cell.frames}
    poses |= {p.frame: p.pose for p in cell.presentations}
    if cell.fallback_presentation is not None:
        poses[cell.fallback_presentation.frame] = cell.fallback_presentation.pose
    out = {WORLD_FRAME: np.eye(4), ASSEMBLY_FRAME: pose_matrix(cell.assembly_pose),
           cell.robot.base_frame: pose_matrix(cell.robot.base)}

    def resolve(name: str, seen: tuple[str, ...] = ()) -> np.ndarray:
        if name in out:
            return out[name]
        if name not in poses or name in seen:
            raise PlanningError(f"cell '{cell.name}': frame '{name}' cannot be resolved to the world frame")
        p = poses[name]
        out[name] = resolve(p.relative_to, (*seen, name)) @ pose_matrix(p)
        return out[name]

    for n in poses:
        resolve(n)
    return out


def _framed(T: np.ndarray) -> FramedPose:
    return FramedPose(**Pose.from_matrix(T).model_dump(), relative_to=WORLD_FRAME)


def world_model(pkg: AssemblyPackage, cell: CellConfig, mesh_root: str | Path | None,
                mesh_paths: dict[str, str] | None = None) -> WorldModel:
    """`mesh_root` is the package folder its relative mesh paths resolve against; `mesh_paths` (part -> file)
    overrides them (the service's content-addressed store)."""
    frames = cell_frames(cell)
    T_wa = frames[ASSEMBLY_FRAME]
    by_part: dict[str, list[WorldFrame]] = {}
    for f in pkg.frames:
        by_part.setdefault(f.part, []).append(WorldFrame(name=f.name, role=f.role, approach=f.approach,
                                                         pose=Pose(xyz=f.pose.xyz, wxyz=f.pose.wxyz)))
    parts = []
    anchor = next((p for p in pkg.parts if p.fixed), None)
    if anchor is None:
        raise PlanningError(f"assembly '{pkg.name}': no fixed part to hold the cell's frames")
    for p in pkg.parts:
        if p.fixed:
            T = T_wa @ pose_matrix(p.placement)
        else:
            presentation, _ = cell.presentation_for(p.name)
            T = frames[presentation.frame]
        own = list(by_part.get(p.name, []))
        if p is anchor:
            T_inv = np.linalg.inv(T)
            taken = {f.name for f in pkg.frames} | {q.name for q in pkg.parts}
            own += [WorldFrame(name=t.stand_frame, role="feature", pose=Pose.from_matrix(T_inv @ frames[t.stand_frame]))
                    for t in cell.tools if t.stand_frame not in taken]
        parts.append(WorldPart(name=p.name, mesh=(mesh_paths or {}).get(p.name, p.mesh), pose=_framed(T), fixed=p.fixed, mass=p.mass,
                               material=p.material.name if p.material else None,
                               symmetry_frame=p.symmetry.frame if p.symmetry else None, frames=own))
    return WorldModel(mesh_root=None if mesh_root is None else str(mesh_root), robot_base=_framed(frames[cell.robot.base_frame]),
                      parts=parts, mates=mates(pkg))


def mates(pkg: AssemblyPackage) -> list[Mate]:
    out = []
    for t in pkg.tasks:
        p = t.parameters
        common = {"name": t.name, "moving_part": t.moving_part, "moving_frame": t.task_frame,
                  "fixed_part": t.fixed_part, "fixed_frame": t.fixed_frame, "hole_on": t.hole_on}
        if isinstance(p, InsertParameters):
            out.append(Mate(kind="peg_in_hole", peg_diameter=p.peg_diameter, hole_diameter=p.hole_diameter,
                            depth=p.travel or p.insertion_length, peg_chamfer=p.peg_chamfer, hole_chamfer=p.hole_chamfer, **common))
        elif isinstance(p, ScrewParameters):
            out.append(Mate(kind="thread", nominal_diameter=p.nominal_diameter, pitch=p.pitch,
                            engagement_length=p.travel or p.engagement_length, **common))
        elif isinstance(p, PlaceParameters):
            out.append(Mate(kind="seat", **common))
    return out


# The committed world of the control layer's compressor cell (skills/sim/cell.py reads it, never the package):
# the default cell with its world frame on the assembly frame, so the robot base is at (-0.45, 0, 0).
SAMPLE_WORLD = Path(__file__).resolve().parents[2] / "cad_samples" / "compressor" / "world.json"


def sample_world() -> WorldModel:
    """The compressor's belief world in the default cell, world frame = assembly frame, meshes relative to the
    sample folder."""
    from assembly_service.planning import default_cell, load_package_dir

    package = SAMPLE_WORLD.parent / "package"
    pkg, _ = load_package_dir(package)
    cell = default_cell()
    shift = np.linalg.inv(pose_matrix(cell.assembly_pose))
    doc = cell.model_dump(mode="json")

    def moved(pose: dict) -> dict:
        if pose["relative_to"] != WORLD_FRAME:
            return pose
        T = shift @ pose_matrix(type(cell.assembly_pose).model_validate(pose))
        return {**Pose.from_matrix(T).model_dump(), "relative_to": WORLD_FRAME}

    doc["assembly_pose"] = moved(doc["assembly_pose"])
    doc["robot"]["base"] = moved(doc["robot"]["base"])
    for f in doc["frames"]:
        f["pose"] = moved(f["pose"])
    for p in doc["presentations"] + [doc["fallback_presentation"]]:
        p["pose"] = moved(p["pose"])
    world = world_model(pkg, CellConfig.model_validate(doc), None)
    return world.model_copy(update={"parts": [p.model_copy(update={"mesh": f"package/{p.mesh}"}) for p in world.parts]})


if __name__ == "__main__":  # python -m assembly_service.execution.world: rewrite the committed sample world
    SAMPLE_WORLD.write_text(sample_world().model_dump_json(indent=2) + "\n")
    print(f"wrote {SAMPLE_WORLD}")
