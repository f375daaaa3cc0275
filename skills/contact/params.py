"""Contact parameters: penalty stiffness and damping, Coulomb friction, per material pair.

The normal force of a contact is F_n = max(0, k δ + c δ̇) for penetration δ; friction is a
tangential spring-damper anchor (k_t, c_t) that sticks below μ F_n and slips at μ F_n.
"""
from __future__ import annotations

from dataclasses import dataclass

from pydantic import BaseModel, ConfigDict, Field


class MaterialPair(BaseModel):
    """Overrides for the contact between two materials (order does not matter)."""

    model_config = ConfigDict(extra="forbid")

    a: str = Field(min_length=1, description="material name of one part (WorldPart.material)")
    b: str = Field(min_length=1, description="material name of the other part")
    stiffness: float | None = Field(default=None, gt=0, description="normal penalty stiffness, N/m")
    damping: float | None = Field(default=None, ge=0, description="normal penalty damping, N s/m")
    mu: float | None = Field(default=None, ge=0, description="Coulomb friction coefficient")
    tangential_stiffness: float | None = Field(default=None, gt=0, description="stick spring, N/m")
    tangential_damping: float | None = Field(default=None, ge=0, description="stick damper, N s/m")


class ContactParams(BaseModel):
    """Default contact parameters, with per-material-pair overrides."""

    model_config = ConfigDict(extra="forbid")

    stiffness: float = Field(default=5.0e5, gt=0, description="normal penalty stiffness, N/m")
    damping: float = Field(default=200.0, ge=0, description="normal penalty damping, N s/m")
    mu: float = Field(default=0.15, ge=0, description="Coulomb friction coefficient")
    tangential_stiffness: float | None = Field(
        default=None, gt=0, description="stick spring, N/m (default: a quarter of the normal stiffness)"
    )
    tangential_damping: float | None = Field(
        default=None, ge=0, description="stick damper, N s/m (default: a quarter of the normal damping)"
    )
    max_contacts: int = Field(default=64, ge=1, description="FCL contacts gathered per mesh pair and step")
    max_mesh_penetration: float = Field(
        default=2e-3, gt=0,
        description="FCL contacts deeper than this (m) are dropped: triangle-pair artefacts of coplanar faces, "
                    "far beyond any penalty penetration F/k")
    pairs: list[MaterialPair] = []

    def resolve(self, material_a: str | None, material_b: str | None) -> "PairCoefficients":
        """The coefficients for two materials: the matching MaterialPair overrides the defaults."""
        k, c, mu = self.stiffness, self.damping, self.mu
        kt, ct = self.tangential_stiffness, self.tangential_damping
        for p in self.pairs:
            if {p.a, p.b} == {material_a, material_b} or (p.a == material_a and p.b == material_b):
                k = p.stiffness if p.stiffness is not None else k
                c = p.damping if p.damping is not None else c
                mu = p.mu if p.mu is not None else mu
                kt = p.tangential_stiffness if p.tangential_stiffness is not None else kt
                ct = p.tangential_damping if p.tangential_damping is not None else ct
                break
        # A softer stick spring than the normal one keeps a force loop closed through several
        # sticking contacts stable at the same gain (see docs/README-contact.md).
        return PairCoefficients(k, c, mu, kt if kt is not None else k / 4, ct if ct is not None else c / 4)


@dataclass(frozen=True, slots=True)
class PairCoefficients:
    """Resolved floats for one pair of parts (what the hot path reads)."""

    stiffness: float
    damping: float
    mu: float
    tangential_stiffness: float
    tangential_damping: float
