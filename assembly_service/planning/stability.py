"""Is the partial assembly standing after each step of the sequence, and which parts must be held?

Indices (`index`, `held_from`, `held_until`) count from 0; the messages number steps from 1, as `arbench plan`.

After each step, every placed part must be connected to a fixed part (or to a part present from the
start) through the fixed parts of the tasks done so far. A placed part needs holding when gravity
would take it off its place:
- a part resting on its seat (seat normal within `MAX_SEAT_TILT` of "up") stays (`held_by: seat`);
- a screwed part is held by its thread (`thread`);
- an inserted part, in its fit, can only leave along its removal direction, so it stays unless that
  direction is within `MAX_SEAT_TILT` of "down" (`fit`). A place task is never a fit: the pins or holes
  that guide it (its `lateral_clearance`) may belong to parts placed later (the belt drive's motor is
  guided by the pulley on its shaft), so they do not hold it when it is placed;
- any other part needs holding (`nothing`). When its removal direction is within `MAX_SEAT_TILT` of
  "down" (it hangs under its seat, or drops out of a fit), a part placed later that blocks that removal
  traps it, and from then on it no longer needs holding. On a wall it would slide along the wall, which
  the blocking relations do not cover, so it stays held to the end.
"Up" is against the cell's gravity, in the assembly frame. The seat normal of an insert or a screw is
its removal direction (the reverse of its assembly direction); of a place, the package's seat normal.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

import numpy as np
from pydantic import Field

from assembly_service.package.models import AssemblyPackage, Model, PlaceParameters, Task
from assembly_service.planning.cell import CellConfig
from assembly_service.planning.geometry import pose_matrix
from assembly_service.planning.precedence import PrecedenceGraph

MAX_SEAT_TILT = math.radians(45.0)


class PartStability(Model):
    part: str
    task: str
    seat_tilt_deg: float = Field(description="angle between the part's seat normal and 'up'")
    held_by: Literal["seat", "thread", "fit", "nothing"] = Field(description="what keeps it in place once placed")
    trapped_by: str | None = Field(default=None, description="the part, placed later, that traps a part held by "
                                   "nothing (it blocks the part's downward removal)")
    held_from: int | None = Field(default=None, description="first step at which it needs holding")
    held_until: int | None = Field(default=None, description="last step at which it needs holding (None: to the end, "
                                   "or never)")
    detail: str


class StabilityStep(Model):
    index: int = Field(description="position of the task in the sequence")
    task: str
    needs_holding: list[str] = Field(description="placed parts gravity would take off their place after this step")
    unsupported: list[str] = Field(description="placed parts not connected to a fixed part through parts in place")


class Stability(Model):
    up: list[float] = Field(description="unit 'up' (against the cell's gravity), assembly frame")
    parts: list[PartStability]
    steps: list[StabilityStep]
    needs_holding: list[str] = Field(description="every part that needs holding at some step, in sequence order")


def up_in_assembly(cell: CellConfig) -> np.ndarray:
    g_world = np.asarray(cell.gravity, dtype=float)
    R = pose_matrix(cell.assembly_pose)[:3, :3]
    return -(R.T @ g_world) / np.linalg.norm(g_world)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    c = float(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)))
    return math.acos(max(-1.0, min(1.0, c)))


def _held_by(task: Task, up: np.ndarray) -> tuple[str, float, bool]:
    """(held_by, seat tilt in rad, whether it would leave downwards along its removal direction)."""
    removal = -np.asarray(task.assembly_direction, dtype=float)
    p = task.parameters
    seat = np.asarray(p.seat_normal, dtype=float) if isinstance(p, PlaceParameters) else removal
    tilt = _angle(seat, up)
    drops = _angle(removal, -up) <= MAX_SEAT_TILT
    if tilt <= MAX_SEAT_TILT:
        return "seat", tilt, drops
    if task.type == "screw":
        return "thread", tilt, drops
    if task.type == "insert" and not drops:
        return "fit", tilt, drops
    return "nothing", tilt, drops


def assess(pkg: AssemblyPackage, precedence: PrecedenceGraph, order: Sequence[str], cell: CellConfig) -> Stability:
    up = up_in_assembly(cell)
    step_of = {name: i for i, name in enumerate(order)}
    placed_by = {pkg.task(name).moving_part: name for name in order}
    roots = {p.name for p in pkg.parts if p.name not in placed_by}
    parts: list[PartStability] = []
    for name in order:
        t = pkg.task(name)
        held, tilt, drops = _held_by(t, up)
        trappers = sorted((step_of[placed_by[e.blocking_part]], e.blocking_part) for e in precedence.edges
                          if e.reason == "blocking" and e.before == name and e.blocking_part in placed_by)
        entry = PartStability(part=t.moving_part, task=name, seat_tilt_deg=round(math.degrees(tilt), 3), held_by=held,
                              detail="")
        if held != "nothing":
            entry.detail = {"seat": "rests on its seat", "thread": "held by its thread",
                            "fit": "held in its fit"}[held]
        else:
            entry.held_from = step_of[name]
            if drops and trappers:
                entry.trapped_by = trappers[0][1]
                entry.held_until = trappers[0][0] - 1
                entry.detail = (f"needs holding from step {entry.held_from + 1} ('{name}') to step "
                                f"{entry.held_until + 1}, until '{entry.trapped_by}' traps it")
            else:
                entry.detail = (f"needs holding from step {entry.held_from + 1} ('{name}') to the end: its seat is "
                                f"{math.degrees(tilt):.0f} deg from up and no fit or later part holds it")
        parts.append(entry)
    steps: list[StabilityStep] = []
    for i, name in enumerate(order):
        present = roots | {pkg.task(n).moving_part for n in order[: i + 1]}
        holding = [s.part for s in parts if s.held_from is not None and s.held_from <= i
                   and (s.held_until is None or i <= s.held_until)]
        steps.append(StabilityStep(index=i, task=name, needs_holding=holding,
                                   unsupported=_unsupported(pkg, order[: i + 1], present, roots)))
    needing = [s.part for s in parts if s.held_from is not None]
    return Stability(up=[float(c) + 0.0 for c in up], parts=parts, steps=steps, needs_holding=needing)


def _unsupported(pkg: AssemblyPackage, done: Sequence[str], present: set[str], roots: set[str]) -> list[str]:
    """Placed parts with no chain of fixed parts, among the parts present, down to a root."""
    fixed_part = {pkg.task(n).moving_part: pkg.task(n).fixed_part for n in done}
    out = []
    for part in fixed_part:
        seen, p = set(), part
        while p not in roots and p in fixed_part and p not in seen:
            seen.add(p)
            p = fixed_part[p]
        if p not in roots or p not in present:
            out.append(part)
    return out
