"""Process parameters from the fuzzy rule base: insertion force and dither amplitude.

The package is SI; the rule base works in millimetres, so the conversion happens here and only here.
An input outside its universe is recorded in the plan, then clamped to the universe's edge for the
inference: never silently.
"""
from __future__ import annotations

import functools
from pathlib import Path

from pydantic import Field

from assembly_service.package.models import InsertParameters, Model
from assembly_service.planning.errors import PlanningError

MM_PER_M = 1000.0
SOURCE = "fuzzy.insertion_rulebase"



class RuleFiring(Model):
    index: int
    text: str
    strength: float = Field(ge=0, le=1, description="degree of the rule's antecedent")
    activation: float = Field(ge=0, description="weight * strength: the cut applied to the consequent")


class OutOfUniverse(Model):
    variable: str
    value: float = Field(description="the input as given, mm")
    universe: tuple[float, float]
    used: float = Field(description="the universe edge the inference used instead, mm")


class ProcessParameters(Model):
    source: str = SOURCE
    inputs_mm: dict[str, float] = Field(description="the rule base's inputs: length, diameter, clearance (mm)")
    insertion_force: float = Field(description="force setpoint along the task frame z, N")
    dither_amplitude: float = Field(description="dither torque amplitude about task frame x and y, N m")
    firing: list[RuleFiring] = Field(description="rule activations that produced the outputs")
    out_of_universe: list[OutOfUniverse] = []


def insertion_inputs_mm(params: InsertParameters) -> dict[str, float]:
    return {"length": params.insertion_length * MM_PER_M, "diameter": params.peg_diameter * MM_PER_M,
            "clearance": params.clearance * MM_PER_M}


@functools.lru_cache(maxsize=4)
def _rulebase(name: str | None = None):
    """The hand-written insertion base, or the file a cell names (relative paths: in the fuzzy/ folder)."""
    import fuzzy  # noqa: PLC0415 (compiled once, on first use)
    from fuzzy import FuzzyError  # noqa: PLC0415

    if name is None:
        return fuzzy.insertion_rulebase()
    path = Path(name) if Path(name).is_absolute() else Path(fuzzy.__file__).parent / name
    try:
        return fuzzy.load_rulebase(path)
    except (OSError, FuzzyError, ValueError) as exc:
        raise PlanningError(f"cell rulebase '{name}': {exc}") from None


def insertion_process_parameters(params: InsertParameters, task: str, rulebase_file: str | None = None) -> ProcessParameters:
    from fuzzy.errors import OutOfRangeError  # noqa: PLC0415

    rulebase = _rulebase(rulebase_file)
    given = insertion_inputs_mm(params)
    used = dict(given)
    outside: list[OutOfUniverse] = []
    for _ in range(len(used) + 1):
        try:
            res = rulebase.infer(used)
            break
        except OutOfRangeError as exc:
            lo, hi = exc.range
            edge = min(max(used[exc.variable], lo), hi)
            if edge == used[exc.variable]:
                raise PlanningError(f"task '{task}': fuzzy input '{exc.variable}' rejected: {exc}") from None
            outside.append(OutOfUniverse(variable=exc.variable, value=given[exc.variable], universe=(lo, hi), used=edge))
            used[exc.variable] = edge
    else:  # pragma: no cover - every input clamped and still refused
        raise PlanningError(f"task '{task}': the fuzzy rule base refused the inputs {given}")
    firing = [RuleFiring(index=int(f.index), text=str(f.text), strength=float(f.strength),
                         activation=float(getattr(f, "activation", f.strength))) for f in res.firing]
    return ProcessParameters(source=SOURCE if rulebase_file is None else rulebase_file, inputs_mm=given, insertion_force=float(res.outputs["insertion_force"]),
                             dither_amplitude=float(res.outputs["dither_amplitude"]), firing=firing,
                             out_of_universe=outside)
