"""The world model the skills run against: parts with meshes, poses and named frames.

The planner builds it from an assembly package and a robot cell; skills only read it. Every pose
names the frame it is relative to: part poses are relative to `world`, part frames to their part.
Frame names are unique across the world, so a skill parameter names a frame with one string.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

WORLD_FRAME = "world"
SCHEMA_VERSION = "1.1"  # 1.1: `mates` (1.0 documents load unchanged, with none)

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Quat = Annotated[list[float], Field(min_length=4, max_length=4, description="unit quaternion [w, x, y, z]")]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Pose(_Model):
    """A rigid transform: translation in m, rotation as a unit quaternion [w, x, y, z]."""

    xyz: Vec3
    wxyz: Quat

    @field_validator("wxyz")
    @classmethod
    def _unit(cls, v: list[float]) -> list[float]:
        n = math.sqrt(sum(c * c for c in v))
        if abs(n - 1.0) > 1e-6:
            raise ValueError(f"wxyz must be a unit quaternion (norm {n:.9g})")
        return v

    def matrix(self) -> np.ndarray:
        return pose_matrix(self.xyz, self.wxyz)

    @classmethod
    def from_matrix(cls, T: np.ndarray, **extra: object) -> "Pose":
        return cls(xyz=[float(c) for c in T[:3, 3]], wxyz=matrix_to_wxyz(T[:3, :3]), **extra)


class FramedPose(Pose):
    relative_to: str = Field(min_length=1)


class WorldFrame(_Model):
    name: str = Field(min_length=1)
    role: Literal["part", "feature", "grasp", "task"] = "feature"
    pose: Pose = Field(description="relative to the owning part's frame")
    approach: Vec3 | None = Field(default=None, description="grasp approach direction in this frame's axes")


    def tcp_offset(self) -> np.ndarray:
        """4x4 pose, in this frame's axes, that a gripper's TCP takes to grasp here: its z along
        `approach` (the frame's z if none), by the smallest rotation; a reversed z turns about y."""
        R = np.eye(3)
        if self.approach is not None:
            a = np.asarray(self.approach, dtype=float)
            a /= np.linalg.norm(a)
            axis = np.cross([0.0, 0.0, 1.0], a)
            s, c = float(np.linalg.norm(axis)), float(a[2])
            if s < 1e-9:
                R = np.eye(3) if c > 0 else np.diag([-1.0, 1.0, -1.0])
            else:
                k = axis / s
                K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
                R = np.eye(3) + s * K + (1 - c) * K @ K
        T = np.eye(4)
        T[:3, :3] = R
        return T


class WorldPart(_Model):
    name: str = Field(min_length=1)
    mesh: str = Field(description="STL path in meters, in the part frame; relative paths resolve against mesh_root")
    pose: FramedPose = Field(description="the part frame relative to the world frame")
    fixed: bool = False
    mass: float | None = Field(default=None, gt=0)
    material: str | None = None
    symmetry_frame: str | None = Field(default=None, description="frame whose z is the part's symmetry axis")
    frames: list[WorldFrame] = []

    @model_validator(mode="after")
    def _world_relative(self) -> "WorldPart":
        if self.pose.relative_to != WORLD_FRAME:
            raise ValueError(f"part '{self.name}': pose must be relative_to '{WORLD_FRAME}'")
        return self


class Mate(_Model):
    """A mating pair of a task: a peg in a bore or a screw in a thread (the contact model treats these
    analytically), or a part set on a seat (its contact comes from the meshes).

    `moving_frame` sits on the moving part's axis (a peg's task frame: at the top of its tip chamfer, z along
    the insertion); `fixed_frame` at the hole's mouth, z out of the hole. With `hole_on` "moving" (a pulley onto
    a shaft, a nut onto a pin) the roles swap: `fixed_frame` is the peg's (top of its tip chamfer, z out of the
    tip) and `moving_frame` the hole's mouth (z along the insertion, out of the hole towards the peg)."""

    name: str = Field(min_length=1)
    kind: Literal["peg_in_hole", "thread", "seat"]
    hole_on: Literal["fixed", "moving"] = Field(default="fixed", description="which part carries the hole (or the "
                                                "internal thread); absent: the fixed part")
    moving_part: str
    moving_frame: str
    fixed_part: str
    fixed_frame: str
    peg_diameter: float | None = Field(default=None, gt=0, description="peg_in_hole, m")
    hole_diameter: float | None = Field(default=None, gt=0, description="peg_in_hole, m")
    depth: float | None = Field(default=None, gt=0, description="peg_in_hole: how far the peg's tip goes into the "
                                "hole to its stop, m (the bore's depth; a through-insertion's travel to its seat)")
    peg_chamfer: float = Field(default=0.0, ge=0, description="m")
    hole_chamfer: float = Field(default=0.0, ge=0, description="m")
    nominal_diameter: float | None = Field(default=None, gt=0, description="thread, m")
    pitch: float | None = Field(default=None, gt=0, description="thread, m per turn")
    engagement_length: float | None = Field(default=None, gt=0, description="thread, m")

    @model_validator(mode="after")
    def _fields(self) -> "Mate":
        need = {"peg_in_hole": ("peg_diameter", "hole_diameter", "depth"), "seat": (),
                "thread": ("nominal_diameter", "pitch", "engagement_length")}[self.kind]
        missing = [f for f in need if getattr(self, f) is None]
        if missing:
            raise ValueError(f"mate '{self.name}': a {self.kind} mate needs {', '.join(missing)}")
        return self


class WorldModel(_Model):
    schema_version: Literal["1.0", "1.1"] = SCHEMA_VERSION
    world_frame: Literal["world"] = WORLD_FRAME
    mesh_root: str | None = Field(default=None, description="folder that relative mesh paths resolve against")
    robot_base: FramedPose = Field(description="the robot base frame relative to the world frame")
    parts: list[WorldPart] = []
    mates: list[Mate] = Field(default=[], description="pairs the contact model treats analytically")

    @model_validator(mode="after")
    def _unique_names(self) -> "WorldModel":
        seen: set[str] = set()
        for part in self.parts:
            for name in (part.name, *(f.name for f in part.frames)):
                if name in seen:
                    raise ValueError(f"frame name '{name}' is not unique in the world")
                seen.add(name)
        for m in self.mates:
            for part, frame in ((m.moving_part, m.moving_frame), (m.fixed_part, m.fixed_frame)):
                owner = next((p for p in self.parts if p.name == part), None)
                if owner is None or frame not in {f.name for f in owner.frames}:
                    raise ValueError(f"mate '{m.name}': no frame '{frame}' on a part '{part}' of the world")
        return self

    def frame_names(self) -> set[str]:
        return {n for p in self.parts for n in (p.name, *(f.name for f in p.frames))}

    def part(self, name: str) -> WorldPart:
        for p in self.parts:
            if p.name == name:
                return p
        raise KeyError(f"no part named '{name}' in the world")

    def mesh_path(self, part: WorldPart) -> Path:
        path = Path(part.mesh)
        return path if path.is_absolute() or self.mesh_root is None else Path(self.mesh_root) / path

    def frame_owner(self, frame: str) -> tuple[WorldPart, Pose]:
        """The part that owns `frame` and the frame's pose in that part's frame."""
        for p in self.parts:
            if p.name == frame:
                return p, Pose(xyz=[0.0, 0.0, 0.0], wxyz=[1.0, 0.0, 0.0, 0.0])
            for f in p.frames:
                if f.name == frame:
                    return p, f.pose
        raise KeyError(f"no frame named '{frame}' in the world")


def pose_matrix(xyz: list[float] | np.ndarray, wxyz: list[float] | np.ndarray) -> np.ndarray:
    w, x, y, z = wxyz
    T = np.eye(4)
    T[:3, :3] = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    T[:3, 3] = xyz
    return T


def matrix_to_wxyz(R: np.ndarray) -> list[float]:
    """Unit quaternion [w, x, y, z] of a rotation matrix, with w >= 0 (Shepperd's method)."""
    t = np.trace(R)
    if t > 0:
        s = 2.0 * math.sqrt(t + 1.0)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    n = math.sqrt(sum(c * c for c in q))
    q = [c / n for c in q]
    return [-c for c in q] if q[0] < 0 else q
