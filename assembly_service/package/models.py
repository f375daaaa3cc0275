"""The assembly package: `assembly.json` plus `meshes/<part>.stl`, as exported by the workbench.

These models are the one definition of the format; `schemas/assembly.schema.json` is generated
from them. Units are SI (m, rad, kg). Every pose names the frame it is relative to:
part placements are relative to the assembly frame, feature frames to their part's frame,
and primitive attributes are expressed in the part frame.
"""
from __future__ import annotations

import math
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from assembly_service.package.migration import migrate

SCHEMA_VERSION = "1.1"
ASSEMBLY_FRAME = "assembly"

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Quat = Annotated[list[float], Field(min_length=4, max_length=4, description="unit quaternion [w, x, y, z]")]
Name = Annotated[str, Field(min_length=1, max_length=128, pattern=r"^[A-Za-z_][A-Za-z0-9_.\-]*$")]


class Model(BaseModel):
    # allow_inf_nan=False: every float of the format refuses NaN and +-Inf (and 1e400, which JSON parses as Inf).
    model_config = ConfigDict(extra="forbid", frozen=False, allow_inf_nan=False)


class Pose(Model):
    """A rigid transform: translation in m, rotation as a unit quaternion."""

    xyz: Vec3
    wxyz: Quat

    @field_validator("wxyz")
    @classmethod
    def _unit(cls, v: list[float]) -> list[float]:
        n = math.sqrt(sum(c * c for c in v))
        if not math.isfinite(n) or abs(n - 1.0) > 1e-6:
            raise ValueError(f"wxyz must be a unit quaternion (norm {n:.9g})")
        return v


class FramedPose(Pose):
    """A pose that names the frame it is relative to."""

    relative_to: Name


class Units(Model):
    length: Literal["m"] = "m"
    angle: Literal["rad"] = "rad"
    mass: Literal["kg"] = "kg"
    force: Literal["N"] = "N"


class Source(Model):
    """Provenance: where the package came from. Only the exporter is required of a producer."""

    model: str | None = Field(default=None, description="file name of the CAD model the package was exported from")
    sha256: str | None = Field(default=None, pattern=r"^[0-9a-f]{64}$", description="sha256 of the source model file")
    freecad_version: str | None = Field(default=None, description="FreeCAD's version, when FreeCAD exported it")
    exporter: str = Field(description="name and version of the exporter (a workbench, a STEP converter, a script)")


class Tessellation(Model):
    """How the meshes were made. Optional provenance: without the chord error the loader estimates it."""

    linear_deflection: float | None = Field(default=None, gt=0, description="max chord error used for the STL meshes, m")
    angular_deflection: float | None = Field(default=None, gt=0,
                                             description="max angle between adjacent facet normals, rad")
    derived: bool = Field(default=False, description="true when the loader estimated linear_deflection from the "
                                                     "meshes, because the package did not give it")
    smallest_clearance: float | None = Field(
        default=None, gt=0, description="the smallest diametral clearance of the assembly's tasks, m"
    )


class BoundingBox(Model):
    min: Vec3
    max: Vec3

    @model_validator(mode="after")
    def _ordered(self) -> "BoundingBox":
        if any(a > b for a, b in zip(self.min, self.max)):
            raise ValueError("bounding box min must not exceed max")
        return self


class Material(Model):
    name: str
    density: float | None = Field(default=None, gt=0, description="kg/m^3")


class Symmetry(Model):
    """Rotational symmetry of a part about the z axis of one of its frames."""

    kind: Literal["axisymmetric", "n_fold"]
    frame: Name = Field(description="frame whose z axis is the symmetry axis")
    order: int | None = Field(default=None, ge=2, description="n for n-fold symmetry")

    @model_validator(mode="after")
    def _order(self) -> "Symmetry":
        if self.kind == "n_fold" and self.order is None:
            raise ValueError("n_fold symmetry needs an order")
        if self.kind == "axisymmetric" and self.order is not None:
            raise ValueError("axisymmetric symmetry takes no order")
        return self


class Part(Model):
    name: Name
    label: str | None = Field(default=None, description="the part's label in the CAD model")
    mesh: str = Field(pattern=r"^meshes/[A-Za-z0-9_.\-]+\.stl$", description="path of the STL inside the package")
    mesh_sha256: str | None = Field(default=None, pattern=r"^[0-9a-f]{64}$")
    placement: FramedPose = Field(description="the part frame in the assembly frame")
    fixed: bool = Field(default=False, description="mounted on the fixture; never moved by the robot")
    volume: float = Field(gt=0, description="m^3")
    center_of_mass: Vec3 = Field(description="in the part frame, m")
    inertia: Annotated[list[Vec3], Field(min_length=3, max_length=3)] | None = Field(
        default=None, description="about the centre of mass, part-frame axes, kg m^2; needs a density"
    )
    mass: float | None = Field(default=None, gt=0, description="kg; needs a density")
    bounding_box: BoundingBox = Field(description="in the part frame, m")
    material: Material | None = None
    symmetry: Symmetry | None = None


PrimitiveType = Literal["vertex", "line", "circle", "arc", "ellipse", "curve", "plane", "cylinder", "cone", "sphere", "torus", "surface"]


class Primitive(Model):
    """The attributes of the CAD element a frame was placed on, in the part frame."""

    type: PrimitiveType
    element: str | None = Field(default=None, description="sub-element name at export time, e.g. Face3")
    center: Vec3 | None = None
    axis: Vec3 | None = None
    normal: Vec3 | None = None
    radius: float | None = Field(default=None, gt=0)
    radii: list[float] | None = None
    half_angle: float | None = Field(default=None, description="cone half angle, rad")
    area: float | None = Field(default=None, ge=0)
    length: float | None = Field(default=None, ge=0)
    extent: float | None = Field(default=None, ge=0, description="axial extent of a cylinder or cone, m")
    hole: bool | None = Field(default=None, description="a cylinder or cone: true for a hole (material outside), false for a peg")


FrameRole = Literal["part", "feature", "grasp", "task"]


class Frame(Model):
    name: Name
    role: FrameRole
    part: Name
    pose: FramedPose = Field(description="relative to the part's frame (relative_to is the part name)")
    primitive: Primitive | None = None
    approach: Vec3 | None = Field(default=None, description="grasp approach direction, in the frame's own axes")
    stale: bool = Field(default=False, description="the CAD element was lost; the pose is the last known one")

    @model_validator(mode="after")
    def _relative_to_part(self) -> "Frame":
        if self.pose.relative_to != self.part:
            raise ValueError(f"frame '{self.name}': pose.relative_to must be its part '{self.part}'")
        return self


TRAVEL_DOC = ("how far the leading end travels relative to the mate, from the mouth of the hole (or the tip of "
              "the peg, when the hole moves) to its assembled place, m; longer than the engagement for a "
              "through-insertion; absent: equal to the engagement (a blind hole)")


class InsertParameters(Model):
    type: Literal["insert"] = "insert"
    peg_diameter: float = Field(gt=0, description="m")
    hole_diameter: float = Field(gt=0, description="m")
    clearance: float = Field(ge=0, description="diametral clearance, hole minus peg, m")
    insertion_length: float = Field(gt=0, description="the engagement: axial overlap of peg and hole when "
                                    "assembled, m")
    travel: float | None = Field(default=None, gt=0, description=TRAVEL_DOC)
    peg_chamfer: float = Field(default=0.0, ge=0, description="m")
    hole_chamfer: float = Field(default=0.0, ge=0, description="m")

    @model_validator(mode="after")
    def _consistent(self) -> "InsertParameters":
        if self.peg_diameter > self.hole_diameter:
            raise ValueError("peg_diameter exceeds hole_diameter")
        if abs((self.hole_diameter - self.peg_diameter) - self.clearance) > 1e-6:
            raise ValueError("clearance must equal hole_diameter - peg_diameter")
        return self


class PlaceParameters(Model):
    type: Literal["place"] = "place"
    seat_normal: Vec3 = Field(description="outward normal of the seat face, assembly frame")
    contact_area: float = Field(gt=0, description="m^2")
    lateral_clearance: float | None = Field(default=None, ge=0, description="where pins or holes guide it, m")


class ScrewParameters(Model):
    type: Literal["screw"] = "screw"
    nominal_diameter: float = Field(gt=0, description="m")
    pitch: float = Field(gt=0, description="m per turn")
    engagement_length: float = Field(gt=0, description="axial overlap of the threads when assembled, m")
    travel: float | None = Field(default=None, gt=0, description=TRAVEL_DOC)


TaskParameters = Annotated[InsertParameters | PlaceParameters | ScrewParameters, Field(discriminator="type")]


class Task(Model):
    name: Name
    type: Literal["insert", "place", "screw"]
    moving_part: Name
    fixed_part: Name
    hole_on: Literal["fixed", "moving"] = Field(
        default="fixed", description="which part carries the hole (insert) or the internal thread (screw); "
        "'moving' for a pulley slid onto a shaft or a nut screwed onto a bolt; always 'fixed' for place")
    moving_frame: Name = Field(description="feature frame on the moving part's mating face: its peg or shank, or "
                               "its hole or internal thread when hole_on is 'moving', or its place face")
    fixed_frame: Name = Field(description="feature frame on the fixed part's mating face: its hole or thread, or "
                              "its peg or bolt when hole_on is 'moving', or its seat")
    task_frame: Name = Field(description="instantaneous task frame for force control, on the moving part's mating "
                             "face (the hole's when hole_on is 'moving')")
    grasp_frame: Name | None = Field(default=None, description="where the gripper takes the moving part")
    assembly_direction: Vec3 = Field(description="unit direction the moving part travels to assemble, assembly frame")
    parameters: TaskParameters

    @model_validator(mode="after")
    def _consistent(self) -> "Task":
        if self.moving_part == self.fixed_part:
            raise ValueError(f"task '{self.name}': moving_part and fixed_part are the same part")
        if self.parameters.type != self.type:
            raise ValueError(f"task '{self.name}': parameters are for '{self.parameters.type}', not '{self.type}'")
        if self.type == "place" and self.hole_on != "fixed":
            raise ValueError(f"task '{self.name}': a place task has no hole; hole_on must be 'fixed'")
        n = math.sqrt(sum(c * c for c in self.assembly_direction))
        if abs(n - 1.0) > 1e-6:
            raise ValueError(f"task '{self.name}': assembly_direction must be a unit vector")
        return self


class Precedence(Model):
    before: Name
    after: Name
    reason: str = "user"


class AssemblyPackage(Model):
    """`assembly.json`: the whole annotated assembly."""

    schema_version: Literal["1.1"] = SCHEMA_VERSION
    name: Name
    units: Units = Units()
    assembly_frame: Literal["assembly"] = ASSEMBLY_FRAME
    source: Source
    tessellation: Tessellation = Field(default_factory=Tessellation)
    parts: list[Part] = Field(min_length=1)
    frames: list[Frame] = []
    tasks: list[Task] = []
    precedence: list[Precedence] = Field(default=[], description="user-given task precedences")

    @model_validator(mode="before")
    @classmethod
    def _migrate(cls, data: object) -> object:
        """Older documents are brought up to this version first (see `package.migration`)."""
        return migrate(data) if isinstance(data, dict) else data

    @model_validator(mode="after")
    def _references(self) -> "AssemblyPackage":
        """Cross-references between parts, frames and tasks; errors name the offending element."""
        errors: list[str] = []
        parts = {p.name for p in self.parts}
        _duplicates("part", [p.name for p in self.parts], errors)
        _duplicates("frame", [f.name for f in self.frames], errors)
        _duplicates("task", [t.name for t in self.tasks], errors)
        frames = {f.name: f for f in self.frames}
        for p in self.parts:
            if p.placement.relative_to != ASSEMBLY_FRAME:
                errors.append(f"part '{p.name}': placement must be relative_to '{ASSEMBLY_FRAME}'")
            if p.symmetry is not None:
                f = frames.get(p.symmetry.frame)
                if f is None or f.part != p.name:
                    errors.append(f"part '{p.name}': symmetry frame '{p.symmetry.frame}' is not a frame of this part")
        for f in self.frames:
            if f.part not in parts:
                errors.append(f"frame '{f.name}': unknown part '{f.part}'")
        for t in self.tasks:
            for role in ("moving_part", "fixed_part"):
                if getattr(t, role) not in parts:
                    errors.append(f"task '{t.name}': {role} '{getattr(t, role)}' is not a part")
            for role, owner in (("moving_frame", t.moving_part), ("fixed_frame", t.fixed_part),
                                ("task_frame", t.moving_part), ("grasp_frame", t.moving_part)):
                fname = getattr(t, role)
                if fname is None:
                    continue
                f = frames.get(fname)
                if f is None:
                    errors.append(f"task '{t.name}': {role} '{fname}' is not a frame")
                elif f.part != owner:
                    errors.append(f"task '{t.name}': {role} '{fname}' belongs to '{f.part}', not '{owner}'")
            holes = {name: f.primitive.hole for name, f in frames.items() if f.primitive is not None}
            errors += [msg for _role, msg in hole_side_problems(t.name, t.type, t.hole_on, t.moving_frame,
                                                                 t.fixed_frame, holes)]
        tasks = {t.name for t in self.tasks}
        for i, pr in enumerate(self.precedence):
            for end in ("before", "after"):
                if getattr(pr, end) not in tasks:
                    errors.append(f"precedence[{i}]: {end} '{getattr(pr, end)}' is not a task")
        if errors:
            raise ValueError("; ".join(errors))
        return self

    def part(self, name: str) -> Part:
        return next(p for p in self.parts if p.name == name)

    def frame(self, name: str) -> Frame:
        return next(f for f in self.frames if f.name == name)

    def task(self, name: str) -> Task:
        return next(t for t in self.tasks if t.name == name)


def hole_side_problems(task: str, kind: str, hole_on: str, moving_frame: str, fixed_frame: str,
                       holes: dict[str, bool | None]) -> list[tuple[str, str]]:
    """(field, message) where a frame's primitive says peg or hole against the task's `hole_on`."""
    if kind == "place":
        return []
    out = []
    for role, name, want in (("moving_frame", moving_frame, hole_on == "moving"),
                             ("fixed_frame", fixed_frame, hole_on == "fixed")):
        hole = holes.get(name)
        if hole is not None and hole != want:
            out.append((role, f"task '{task}': {role} '{name}' is a {'hole' if hole else 'peg'}, but hole_on is "
                              f"'{hole_on}'"))
    return out


def _duplicates(kind: str, names: list[str], errors: list[str]) -> None:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            errors.append(f"duplicate {kind} name '{n}'")
        seen.add(n)
