"""Suggest Insert tasks: coaxial cylindrical peg/hole fits between parts in the assembled pose, ranked.

- A fit is one physical peg/hole pair: the faces a STEP writer split a cylinder into (coaxial, same radius,
  contiguous) count as one feature.
- The smaller of the two parts moves (a bolt into the plates, a nut or a washer onto the bolt); a part
  marked fixed never moves.
- Each moving part gets one task: the fit with the longest engagement, then the smallest clearance. Its
  other fits are liaisons, not tasks. A task is ticked only when no other fit of its part comes close.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

from FreeCAD import BoundBox as FreeCADBox

from arbench_workbench.core import frames as fr
from arbench_workbench.core import geometry, tasks
from arbench_workbench.core import parts as part_tree
from arbench_workbench.core.errors import AnnotationError

CLOSE_LENGTH = 0.05  # a runner-up engaging within 5 % of the best fit's length...
CLOSE_CLEARANCE = 0.01  # ...and within 0.01 mm of its clearance makes the choice ambiguous


@dataclass(frozen=True)
class Suggestion:
    """An Insert task the user may create (role "task") or a contact that is not one ("liaison"); lengths in mm.

    moving_subname is the moving part's face (its hole when hole_on is "moving"), fixed_subname the other's.
    """

    moving_part: object
    moving_subname: str
    fixed_part: object
    fixed_subname: str
    clearance: float
    peg_diameter: float
    hole_diameter: float
    insertion_length: float
    hole_on: str = "fixed"
    role: str = "task"
    ticked: bool = True
    reason: str = ""
    fit_error: float = 0.0
    alternatives: tuple = field(default=())  # the fixed parts of the mover's other fits
    direction: tuple = field(default=())  # where the mover travels, global unit vector

    def describe(self) -> str:
        onto = "onto" if self.hole_on == "moving" else "into"
        text = "{} '{}'.{} {} '{}'.{}: peg {:.3f} mm, hole {:.3f} mm, clearance {:.3f} mm, engagement {:.1f} mm".format(
            "insert" if self.role == "task" else "liaison", self.moving_part.Label, self.moving_subname, onto,
            self.fixed_part.Label, self.fixed_subname, self.peg_diameter, self.hole_diameter, self.clearance,
            self.insertion_length)
        return text + (" ({})".format(self.reason) if self.reason else "")

    def as_dict(self) -> dict:
        """Plain values for a report (suggest.json): part and face names, mm."""
        return {"moving_part": fr.object_name(self.moving_part), "moving_face": self.moving_subname,
                "fixed_part": fr.object_name(self.fixed_part), "fixed_face": self.fixed_subname,
                "hole_on": self.hole_on, "role": self.role, "ticked": self.ticked, "reason": self.reason,
                "clearance_mm": self.clearance, "peg_diameter_mm": self.peg_diameter,
                "hole_diameter_mm": self.hole_diameter, "insertion_length_mm": self.insertion_length,
                "fit_error_mm": self.fit_error, "description": self.describe()}


def _same_feature(a: tasks.Side, b: tasks.Side, distance_tolerance: float, angular_tolerance: float) -> bool:
    """Two faces of one cylinder, as a STEP writer splits it: same side, radius and axis, touching along it."""
    if a.prim.hole != b.prim.hole or abs(a.prim.radius - b.prim.radius) > distance_tolerance:
        return False
    try:
        tasks._check_coaxial(a, b, angular_tolerance, distance_tolerance)
    except AnnotationError:
        return False
    u = geometry.unit(a.axis)
    a_lo, a_hi = a.interval_along(a.origin, u)
    b_lo, b_hi = b.interval_along(a.origin, u)
    return min(a_hi, b_hi) - max(a_lo, b_lo) >= -distance_tolerance


def features(part, *, distance_tolerance: float = tasks.DISTANCE_TOLERANCE,
             angular_tolerance: float = tasks.ANGULAR_TOLERANCE) -> list:
    """The part's cylindrical features: lists of faces that are one cylinder, the largest face first."""
    groups: list = []
    for side in tasks.axial_faces(part):
        for group in groups:
            if _same_feature(group[0], side, distance_tolerance, angular_tolerance):
                group.append(side)
                break
        else:
            groups.append([side])
    return [sorted(g, key=lambda s: -s.prim.area) for g in groups]


def _existing(doc) -> tuple:
    """(faces already joined by a task, parts already moved by one)."""
    faces, movers = set(), set()
    for t in [o for o in doc.Objects if fr.arbench_kind(o) == "task"]:
        if t.MovingFrame is not None and t.FixedFrame is not None and t.MovingFrame.Part and t.FixedFrame.Part:
            a = (t.MovingFrame.Part.Name, t.MovingFrame.SubElement)
            b = (t.FixedFrame.Part.Name, t.FixedFrame.SubElement)
            faces.add(frozenset((a, b)))
            movers.add(t.MovingFrame.Part.Name)
    return faces, movers


def _movers(peg_part, hole_part, fixed: set, volume: dict) -> list:
    """Who may move in a fit, best first: (mover, hole_on); the smaller part moves, a fixed part never."""
    options = []
    if peg_part.Name not in fixed:
        options.append((peg_part, "fixed"))
    if hole_part.Name not in fixed:
        options.append((hole_part, "moving"))
    return sorted(options, key=lambda o: volume[o[0].Name])


def _fit(peg_group, hole_group, fixed, volume, tolerances, max_clearance, existing_faces, hole_may_move=True):
    """The fit between two features as a Suggestion (role still "task"), or None when they don't fit."""
    peg, hole = peg_group[0], hole_group[0]
    if any(frozenset(((p.part.Name, p.subname), (h.part.Name, h.subname))) in existing_faces
            for p in peg_group for h in hole_group):
        return None
    for mover, hole_on in _movers(peg.part, hole.part, fixed, volume):
        if hole_on == "moving" and not hole_may_move:
            continue
        moving, other = (peg, hole) if hole_on == "fixed" else (hole, peg)
        try:
            v = tasks.insert_parameters(moving, other, **tolerances)
        except AnnotationError:
            continue  # not coaxial, not overlapping, or (before the format allowed it) a hole on the mover
        if v["Clearance"] > max_clearance:
            return None
        error = max(peg.prim.fit_error or 0.0, hole.prim.fit_error or 0.0)
        return Suggestion(moving.part, moving.subname, other.part, other.subname, v["Clearance"], v["PegDiameter"],
                          v["HoleDiameter"], v["InsertionLength"], hole_on=v.get("HoleOn", hole_on), fit_error=error,
                          direction=tuple(v["AssemblyDirection"]))
    return None


def _blocked(s: Suggestion, static: list, partners: set) -> bool:
    """A part slid onto a peg (hole on the mover) that cannot get there: on its way back along the peg it runs
    into a part that never moves and that it has no fit with (a washer under a bolt head, on the plates)."""
    box = part_tree.global_shape(s.moving_part).BoundBox
    d = geometry.unit(geometry.Vector(*s.direction)) * -1.0
    reach = max(b.DiagonalLength for b in [box] + [part_tree.global_shape(p).BoundBox for p in static]) * 2
    step = max(min(box.XLength, box.YLength, box.ZLength) / 2, 1e-3)
    others = []
    for p in static:
        if p == s.moving_part or p == s.fixed_part or p.Name in partners:
            continue
        b = FreeCADBox(part_tree.global_shape(p).BoundBox)
        b.enlarge(-tasks.DISTANCE_TOLERANCE)
        others.append(b)
    travelled = 0.0
    while travelled <= reach:
        moved = FreeCADBox(box)
        moved.move(d * travelled)
        moved.enlarge(-tasks.DISTANCE_TOLERANCE)
        if any(moved.intersect(b) for b in others):
            return True
        travelled += step
    return False


def suggest_fits(doc, *, angular_tolerance: float = tasks.ANGULAR_TOLERANCE,
            distance_tolerance: float = tasks.DISTANCE_TOLERANCE, max_clearance: float = 1.0) -> list:
    """Every fit between the visible parts, once: one "task" per moving part, the rest "liaison".

    Fits with a diametral clearance above max_clearance (mm) are loose, not insertions; fits that a task
    already joins are left out, and a part that a task already moves gets only liaisons.
    """
    parts = part_tree.assembly_parts(doc, visible_only=True)
    fixed = {p.Name for p in parts if (fr.part_frame_of(p) is not None and fr.part_frame_of(p).Fixed)}
    volume = {p.Name: part_tree.global_shape(p).Volume for p in parts}
    feats = {p.Name: features(p, distance_tolerance=distance_tolerance, angular_tolerance=angular_tolerance)
             for p in parts}
    existing_faces, existing_movers = _existing(doc)
    tolerances = dict(angular_tolerance=angular_tolerance, distance_tolerance=distance_tolerance)
    fits = []
    for a in parts:
        for b in parts:
            if a == b:
                continue
            for pg in [g for g in feats[a.Name] if g[0].prim.hole is False]:
                for hg in [g for g in feats[b.Name] if g[0].prim.hole]:
                    found = _fit(pg, hg, fixed, volume, tolerances, max_clearance, existing_faces)
                    if found is not None:
                        fits.append(found)
    static = [p for p in parts if p.Name not in {s.moving_part.Name for s in fits}]
    partners: dict = {}
    for s in fits:
        partners.setdefault(s.moving_part.Name, set()).add(s.fixed_part.Name)
        partners.setdefault(s.fixed_part.Name, set()).add(s.moving_part.Name)
    for i, s in enumerate(fits):
        if s.hole_on == "moving" and _blocked(s, static, partners[s.moving_part.Name]):
            peg_group = next(g for g in feats[s.fixed_part.Name] if s.fixed_subname in [x.subname for x in g])
            hole_group = next(g for g in feats[s.moving_part.Name] if s.moving_subname in [x.subname for x in g])
            fits[i] = _fit(peg_group, hole_group, fixed, volume, tolerances, max_clearance, existing_faces,
                           hole_may_move=False)
    fits = [s for s in fits if s is not None]
    out = []
    by_mover: dict = {}
    for s in fits:
        by_mover.setdefault(s.moving_part.Name, []).append(s)
    for name, candidates in by_mover.items():
        candidates.sort(key=lambda s: (-round(s.insertion_length, 6), s.clearance, s.fixed_part.Name))
        best, rest = candidates[0], candidates[1:]
        if name in existing_movers:
            out += [replace(s, role="liaison", ticked=False, reason="its part is already moved by a task")
                    for s in candidates]
            continue
        close = [s for s in rest if s.insertion_length >= best.insertion_length * (1 - CLOSE_LENGTH)
                 and abs(s.clearance - best.clearance) <= CLOSE_CLEARANCE]
        reason = ("ambiguous: '{}' fits as well".format("', '".join(s.fixed_part.Label for s in close)) if close
                  else "")
        out.append(replace(best, ticked=not close, reason=reason,
                           alternatives=tuple(fr.object_name(s.fixed_part) for s in rest)))
        best = out[-1]
        out += [replace(s, role="liaison", ticked=False,
                        reason="'{}' goes {} '{}'".format(best.moving_part.Label, "onto" if best.hole_on == "moving"
                                                          else "into", best.fixed_part.Label))
                for s in rest]
    out.sort(key=lambda s: (s.role != "task", s.clearance, s.moving_part.Name, s.moving_subname))
    return out


def suggest_insert_tasks(doc, *, angular_tolerance: float = tasks.ANGULAR_TOLERANCE,
                         distance_tolerance: float = tasks.DISTANCE_TOLERANCE, max_clearance: float = 1.0) -> list:
    """The task suggestions of `suggest_fits`: at most one per moving part, ticked when unambiguous."""
    return [s for s in suggest_fits(doc, angular_tolerance=angular_tolerance, distance_tolerance=distance_tolerance,
                               max_clearance=max_clearance) if s.role == "task"]


def make_suggested_task(s: Suggestion):
    """Create the Insert task of a suggestion, with a grasp frame on the moving part when it has none."""
    task = tasks.make_task("insert", s.moving_part, s.moving_subname, s.fixed_part, s.fixed_subname)
    if task.GraspFrame is None:
        face = back_face(s.moving_part, task.AssemblyDirection)
        if face:
            task.GraspFrame = fr.make_grasp_frame(s.moving_part, face, name="{}_grasp".format(
                fr.object_name(s.moving_part)))
    return task


def back_face(part, direction) -> str:
    """The planar face of a part that looks most directly against the direction it travels (a bolt head's
    top), the largest of equals: where a gripper coming from behind takes it; "" when there is none."""
    shape = geometry.local_shape(part)
    local = geometry.unit(geometry.global_placement(part).Rotation.inverted().multVec(direction))
    best, key = "", None
    for name in geometry.element_names(shape, "Face"):
        if not geometry.could_be(shape, name, "plane"):
            continue
        prim = geometry.classify(shape, name)
        if prim.type != "plane":
            continue
        facing = -prim.normal.dot(local)
        if facing < 0.99:
            continue
        k = (round(-prim.center.dot(local), 6), prim.area)
        if key is None or k > key:
            best, key = name, k
    return best


def fix_base_part(doc) -> str:
    """The part the others go onto: the one marked fixed, else the largest visible part, marked fixed now."""
    parts = part_tree.assembly_parts(doc, visible_only=True)
    for p in parts:
        pf = fr.part_frame_of(p)
        if pf is not None and pf.Fixed:
            return fr.object_name(p)
    if not parts:
        return ""
    base = max(parts, key=lambda p: part_tree.global_shape(p).Volume)
    fr.make_part_frame(base, fixed=True)
    return fr.object_name(base)
