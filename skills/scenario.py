"""Belief and truth: a scenario perturbs the world the robot believes into the world the simulator holds.

The world model handed to the skills is the robot's belief (CAD poses, the cell configuration). A
`Scenario` names perturbations and their ranges; `sample_truth` draws one `Truth` from it, deterministic
in the seed. The simulator is built from the `Truth`; the skills never see it (they read sensors).

Conventions (all ranges are half-widths of uniform draws, ±):
- presentation (loose parts) and fixed-part errors are offsets in the part's own frame,
  T_truth = T_belief @ T_offset: a translation in the part's x-y plane and a turn about its z (a part
  resting on a support keeps its z; the compressor's parts stand upright, z up);
- grasp slip is where the part ends up in the fingers: a translation in the TCP's y-z plane (the fingers
  close along TCP x, so the part cannot move along x between them);
- μ is scaled per material pair present in the world, the contact stiffness by one factor;
- the F/T bias is added to the sensor's reading (force axes N, torque axes N m).
"""
from __future__ import annotations

import itertools
from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from skills.contact.params import ContactParams, MaterialPair
from skills.world import Pose, WorldModel, pose_matrix

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Vec6 = Annotated[list[float], Field(min_length=6, max_length=6)]
NoRange = Field(0.0, ge=0)


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PerturbationRanges(_M):
    """Half-widths of the uniform draws (0: that perturbation is off)."""

    presentation_mm: float = Field(0.0, ge=0, description="loose parts, translation in their x-y plane, mm")
    presentation_deg: float = Field(0.0, ge=0, description="loose parts, turn about their z, degrees")
    fixed_part_mm: float = Field(0.0, ge=0, description="fixed parts, translation in their x-y plane, mm")
    fixed_part_deg: float = Field(0.0, ge=0, description="fixed parts, turn about their z, degrees")
    grasp_slip_mm: float = Field(0.0, ge=0, description="the part in the fingers, TCP y and z, mm")
    mu_scale: float = Field(0.0, ge=0, lt=1, description="relative μ change per material pair (0.3 = ±30 %)")
    stiffness_scale: float = Field(0.0, ge=0, lt=1, description="relative contact stiffness change")
    ft_bias_n: float = Field(0.0, ge=0, description="F/T bias per force axis, N")
    ft_bias_nm: float = Field(0.0, ge=0, description="F/T bias per torque axis, N m")


class Scenario(_M):
    """Named perturbations of the truth: random ranges drawn from `seed`, and explicit offsets."""

    seed: int = 0
    ranges: PerturbationRanges = PerturbationRanges()
    offsets: dict[str, Pose] = Field(default_factory=dict, description=(
        "explicit truth offsets per part, in that part's own frame (T_truth = T_belief @ T_offset), "
        "applied after the drawn ones"))


class ContactChanges(_M):
    """How the truth's contact parameters differ from the nominal ones."""

    mu_scale: dict[str, float] = Field(default_factory=dict, description="'material_a|material_b' → factor on μ")
    stiffness_scale: float = Field(1.0, gt=0, description="factor on every normal and tangential stiffness")

    def apply(self, params: ContactParams) -> ContactParams:
        """The nominal parameters with these changes: one MaterialPair per scaled pair (its μ scaled from the
        pair's nominal μ), every stiffness scaled."""
        s = self.stiffness_scale
        pairs = []
        for p in params.pairs:
            pairs.append(p.model_copy(update={
                "stiffness": None if p.stiffness is None else p.stiffness * s,
                "tangential_stiffness": None if p.tangential_stiffness is None else p.tangential_stiffness * s}))
        for key, factor in self.mu_scale.items():
            if factor == 1.0:
                continue
            a, b = _unkey(key)
            nominal = params.resolve(a, b)
            existing = next((i for i, p in enumerate(pairs) if {p.a, p.b} == {a, b}), None)
            if existing is None:
                pairs.append(MaterialPair(a=a, b=b, mu=nominal.mu * factor))
            else:
                pairs[existing] = pairs[existing].model_copy(update={"mu": nominal.mu * factor})
        return params.model_copy(update={
            "stiffness": params.stiffness * s, "pairs": pairs,
            "tangential_stiffness": None if params.tangential_stiffness is None else params.tangential_stiffness * s})


class Truth(_M):
    """One draw of a scenario: what the simulator is built from."""

    world: WorldModel = Field(description="the perturbed world (true part poses)")
    contact: ContactChanges = ContactChanges()
    ft_bias: Vec6 = Field(default_factory=lambda: [0.0] * 6, description="added to the F/T reading, N and N m")
    grasp_slip: dict[str, Vec3] = Field(default_factory=dict, description=(
        "per part, where it sits in the fingers relative to the nominal grasp: TCP axes, m"))
    sampled: dict = Field(default_factory=dict, description="the drawn values (JSON), for campaign records")

    def contact_params(self, nominal: ContactParams) -> ContactParams:
        return self.contact.apply(nominal)


UNKNOWN_MATERIAL = "unspecified"


def pair_key(a: str | None, b: str | None) -> str:
    """The key of an unordered material pair ('unspecified' for a part without a material)."""
    return "|".join(sorted((a or UNKNOWN_MATERIAL, b or UNKNOWN_MATERIAL)))


def _unkey(key: str) -> tuple[str | None, str | None]:
    a, b = key.split("|")
    return (None if a == UNKNOWN_MATERIAL else a), (None if b == UNKNOWN_MATERIAL else b)


def planar_offset(dx: float, dy: float, theta: float) -> np.ndarray:
    """A part-frame offset: translation (dx, dy, 0) and a turn `theta` (rad) about z."""
    c, s = np.cos(theta / 2), np.sin(theta / 2)
    return pose_matrix([dx, dy, 0.0], [c, 0.0, 0.0, s])


def _uniform(rng: np.random.Generator, half: float, n: int = 1) -> list[float]:
    # always draw, so that turning one range on does not change the other draws of the same seed
    u = rng.uniform(-1.0, 1.0, n)
    return [float(x) for x in u * half]


def sample_truth(belief: WorldModel, scenario: Scenario) -> Truth:
    """Draw the truth from the belief: deterministic in `scenario.seed`, the same draws for the same seed
    whatever ranges are on (parts in the world's order, then the contact, then the sensor)."""
    unknown = sorted(set(scenario.offsets) - {p.name for p in belief.parts})
    if unknown:
        raise ValueError(f"scenario offsets name parts not in the world: {', '.join(unknown)}")
    r = scenario.ranges
    rng = np.random.default_rng(scenario.seed)
    sampled: dict = {"seed": scenario.seed, "parts": {}, "grasp_slip": {}}
    parts, slips = [], {}
    for part in belief.parts:
        mm, deg = (r.fixed_part_mm, r.fixed_part_deg) if part.fixed else (r.presentation_mm, r.presentation_deg)
        dx, dy = _uniform(rng, mm * 1e-3, 2)
        (dtheta,) = _uniform(rng, np.radians(deg))
        slip_y, slip_z = _uniform(rng, r.grasp_slip_mm * 1e-3, 2)
        T = part.pose.matrix() @ planar_offset(dx, dy, dtheta)
        if part.name in scenario.offsets:
            T = T @ scenario.offsets[part.name].matrix()
        parts.append(part.model_copy(update={"pose": type(part.pose).from_matrix(T, relative_to=part.pose.relative_to)}))
        sampled["parts"][part.name] = {"dx_m": dx, "dy_m": dy, "dtheta_rad": dtheta}
        if not part.fixed:
            slips[part.name] = [0.0, slip_y, slip_z]
            sampled["grasp_slip"][part.name] = [0.0, slip_y, slip_z]
    materials = sorted({p.material or UNKNOWN_MATERIAL for p in belief.parts})
    mu = {}
    for a, b in itertools.combinations_with_replacement(materials, 2):
        (u,) = _uniform(rng, r.mu_scale)
        mu[pair_key(a, b)] = 1.0 + u
    (k,) = _uniform(rng, r.stiffness_scale)
    bias = _uniform(rng, r.ft_bias_n, 3) + _uniform(rng, r.ft_bias_nm, 3)
    sampled.update(mu_scale=mu, stiffness_scale=1.0 + k, ft_bias=bias,
                   offsets={n: o.model_dump() for n, o in scenario.offsets.items()})
    return Truth(world=belief.model_copy(update={"parts": parts}), contact=ContactChanges(mu_scale=mu, stiffness_scale=1.0 + k),
                 ft_bias=bias, grasp_slip=slips, sampled=sampled)
