"""Fixtures for the contact-model tests: the committed compressor package and synthetic geometry."""
from __future__ import annotations

import numpy as np
import pytest

from skills.contact import ContactModel, ContactParams, MaterialPair
from skills.contact import testbed as tb

AWAY = np.eye(4)
AWAY[:3, 3] = (0.0, 1.0, 0.5)  # where the lid waits, out of every insertion's way


@pytest.fixture(scope="session")
def package():
    """(world, insert tasks by part) of the committed compressor package."""
    if not (tb.PACKAGE_DIR / "assembly.json").exists():
        pytest.fail(f"the compressor package is missing at {tb.PACKAGE_DIR}")
    return tb.package_world()


def rotor_model(package, part: str, mu: float | None = None, stiffness: float = 5e5, **pair_kw):
    """A contact model holding `part`, with the lid moved away; mu overrides steel/aluminium."""
    world, inserts = package
    pair = tb.package_pair(inserts[part], **pair_kw) if pair_kw else tb.package_pair(inserts[part])
    pairs = [MaterialPair(a="steel", b="aluminium", mu=mu)] if mu is not None else []
    model = ContactModel(world, ContactParams(stiffness=stiffness, pairs=pairs), [pair])
    model.set_part_pose("lid", AWAY)
    model.set_held(part)
    return model, pair


@pytest.fixture(scope="session")
def plate_world(tmp_path_factory):
    return tb.plate_and_block(tmp_path_factory.mktemp("plate"))
