"""The campaign spec (YAML or JSON): what to run, under which perturbations, how many times, from which seed.

A spec expands into trial inputs, one per (grid cell, repetition), each with its own seed derived from the
campaign seed and the trial's index, so a trial's result depends only on its input and never on which back
end ran it, or in which order.
"""
from __future__ import annotations

import hashlib
import itertools
import json
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from skills.scenario import PerturbationRanges as Perturbation  # the scenario's ranges (interface 2)

SCHEMA_VERSION = "1.0"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Geometry(_Strict):
    """A peg and its bore, in the rule base's units (mm)."""

    name: str = Field(min_length=1)
    length_mm: float = Field(gt=0, description="insertion length")
    diameter_mm: float = Field(gt=0, description="peg diameter")
    clearance_mm: float = Field(gt=0, description="diametral clearance, hole minus peg")

    def inputs(self) -> dict[str, float]:
        """The rule base's inputs for this geometry."""
        return {"length": self.length_mm, "diameter": self.diameter_mm, "clearance": self.clearance_mm}


class TrialInput(_Strict):
    """Everything a trial depends on: its kind, its parameters (a grid cell), the ranges and its seed."""

    index: int = Field(ge=0)
    kind: Literal["insertion", "plan"]
    seed: int = Field(ge=0)
    params: dict[str, Any] = {}
    perturbation: Perturbation = Perturbation()


class CampaignSpec(_Strict):
    """A campaign: `trials` repetitions of every cell of the grid (the product of `grid`'s lists and
    `geometries`), each under a fresh draw of `perturbation`."""

    schema_version: Literal["1.0"] = SCHEMA_VERSION
    name: str = Field(min_length=1)
    kind: Literal["insertion", "plan"] = Field(description="insertion: one cylinder_insert on a peg/bore geometry "
                                                           "through the full robot; plan: a whole plan through the executor")
    assembly: str | None = Field(None, description="plan campaigns: a sample assembly name (e.g. compressor)")
    plan: str | None = Field(None, description="plan campaigns: a plan JSON file (instead of `assembly`)")
    trials: int = Field(1, ge=1, description="repetitions of each grid cell")
    seed: int = Field(0, ge=0)
    perturbation: Perturbation = Perturbation()
    geometries: list[Geometry] = Field([], description="insertion campaigns: the peg/bore geometries")
    grid: dict[str, list[float | int | str]] = Field(
        {}, description="parameter name -> values; a trial runs at every combination (e.g. insertion_force, "
                        "dither_amplitude, presentation_mm to sweep the error size)")
    params: dict[str, Any] = Field({}, description="parameters shared by every trial")
    paired: bool = Field(False, description="every cell of a geometry sees the same perturbation draws (its "
                                            "repetitions' seeds do not depend on the grid cell): a paired comparison")

    @model_validator(mode="after")
    def _check(self) -> "CampaignSpec":
        if self.kind == "insertion" and not self.geometries:
            raise ValueError("an insertion campaign needs at least one entry in geometries")
        if self.kind == "plan" and (self.assembly is None) == (self.plan is None):
            raise ValueError("a plan campaign names exactly one of assembly or plan")
        empty = [k for k, v in self.grid.items() if not v]
        if empty:
            raise ValueError(f"grid.{empty[0]} is empty")
        names = [g.name for g in self.geometries]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ValueError(f"geometries: {dup[0]!r} is named twice")
        return self

    def digest(self) -> str:
        """A hash of everything that decides the trials (a results file is resumable only under the same)."""
        return hashlib.sha256(json.dumps(self.model_dump(mode="json"), sort_keys=True).encode()).hexdigest()[:16]

    def cells(self) -> list[dict[str, Any]]:
        """Every parameter combination, in a fixed order (geometry outermost, then the grid keys as given)."""
        keys = list(self.grid)
        geoms: list[dict[str, Any]] = [{"geometry": g.model_dump()} for g in self.geometries] or [{}]
        return [{**self.params, **g, **dict(zip(keys, combo))}
                for g in geoms for combo in itertools.product(*(self.grid[k] for k in keys))]

    def expand(self) -> list[TrialInput]:
        cells = self.cells()
        per_geometry = len(cells) // max(1, len(self.geometries))
        out = []
        for i, (c, rep) in enumerate((c, rep) for c in cells for rep in range(self.trials)):
            draw = (i // self.trials // per_geometry) * self.trials + rep if self.paired else i
            out.append(TrialInput(index=i, kind=self.kind, seed=trial_seed(self.seed, draw), params=c,
                                  perturbation=self.perturbation))
        return out


def trial_seed(campaign_seed: int, index: int) -> int:
    """An independent seed per trial (numpy's SeedSequence), the same on every machine."""
    return int(np.random.SeedSequence([campaign_seed, index]).generate_state(1, dtype=np.uint32)[0])


class SpecError(ValueError):
    """A campaign spec that cannot be read; the message names the file and the field."""


def load_spec(path: str | Path) -> CampaignSpec:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise SpecError(f"{path}: {exc.strerror}") from None
    try:
        data = json.loads(text) if path.suffix == ".json" else yaml.safe_load(text)
    except (json.JSONDecodeError, yaml.YAMLError) as exc:
        raise SpecError(f"{path}: not valid {'JSON' if path.suffix == '.json' else 'YAML'}: {exc}") from None
    try:
        return CampaignSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(x) for x in err["loc"]) or "(top level)"
        raise SpecError(f"{path}: {where}: {err['msg']}") from None
