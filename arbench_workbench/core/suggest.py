"""Suggest Insert tasks: coaxial cylindrical peg/hole pairs between parts in the assembled pose."""
from __future__ import annotations

from dataclasses import dataclass

from arbench_workbench.core import frames as fr
from arbench_workbench.core import tasks
from arbench_workbench.core.errors import AnnotationError


@dataclass(frozen=True)
class Suggestion:
    """An Insert task the user may create; lengths in mm."""

    moving_part: object
    moving_subname: str
    fixed_part: object
    fixed_subname: str
    clearance: float
    peg_diameter: float
    hole_diameter: float
    insertion_length: float

    def describe(self) -> str:
        return "insert '{}'.{} (diameter {:.3f} mm) into '{}'.{} (diameter {:.3f} mm): clearance {:.3f} mm".format(
            self.moving_part.Label, self.moving_subname, self.peg_diameter, self.fixed_part.Label,
            self.fixed_subname, self.hole_diameter, self.clearance)


def _existing(doc) -> set:
    out = set()
    for t in [o for o in doc.Objects if fr.arbench_kind(o) == "task"]:
        if t.MovingFrame is not None and t.FixedFrame is not None:
            out.add((t.MovingFrame.Part.Name, t.MovingFrame.SubElement, t.FixedFrame.Part.Name, t.FixedFrame.SubElement))
    return out


def suggest_insert_tasks(doc, *, angular_tolerance: float = tasks.ANGULAR_TOLERANCE,
                         distance_tolerance: float = tasks.DISTANCE_TOLERANCE, max_clearance: float = 1.0) -> list:
    """Insert tasks offered for every coaxial peg/hole pair that overlaps in the assembled pose.

    Pegs on parts marked fixed are not offered (a fixed part is never moved); pairs with a
    diametral clearance above max_clearance (mm) are loose fits, not insertions; existing tasks are skipped.
    """
    parts = tasks.assembly_parts(doc)
    faces = {p.Name: tasks.axial_faces(p) for p in parts}
    existing = _existing(doc)
    out = []
    for mover in parts:
        pf = fr.part_frame_of(mover)
        if pf is not None and pf.Fixed:
            continue
        for peg in [s for s in faces[mover.Name] if s.prim.hole is False]:
            for fixed in parts:
                if fixed == mover:
                    continue
                for hole in [s for s in faces[fixed.Name] if s.prim.hole]:
                    if (mover.Name, peg.subname, fixed.Name, hole.subname) in existing:
                        continue
                    try:
                        v = tasks.insert_parameters(peg, hole, angular_tolerance=angular_tolerance,
                                                    distance_tolerance=distance_tolerance)
                    except AnnotationError:
                        continue
                    if v["Clearance"] > max_clearance:
                        continue
                    out.append(Suggestion(mover, peg.subname, fixed, hole.subname, v["Clearance"], v["PegDiameter"],
                                          v["HoleDiameter"], v["InsertionLength"]))
    out.sort(key=lambda s: (s.clearance, s.moving_part.Name, s.moving_subname))
    return out
