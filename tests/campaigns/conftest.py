"""Small insertion campaigns for the campaign tests: short pegs that seat in about a second of sim time."""
from __future__ import annotations

import pytest

from assembly_service.campaigns.spec import CampaignSpec, Geometry, Perturbation

PIN = Geometry(name="pin", length_mm=25, diameter_mm=10, clearance_mm=0.05)
PLUG = Geometry(name="plug", length_mm=20, diameter_mm=30, clearance_mm=0.1)


def small_spec(name: str = "small", trials: int = 2, forces=(-30.0, -45.0), seed: int = 11) -> CampaignSpec:
    return CampaignSpec(name=name, kind="insertion", trials=trials, seed=seed,
                        perturbation=Perturbation(mu_scale=0.3, ft_bias_n=0.5),
                        geometries=[PIN], grid={"insertion_force": list(forces), "dither_amplitude": [0.4]},
                        params={"hand_error_mm": 0.4, "hand_error_deg": 0.4, "timeout_s": 6.0})


@pytest.fixture
def spec() -> CampaignSpec:
    return small_spec()
