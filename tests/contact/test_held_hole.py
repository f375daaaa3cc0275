"""A held part with the hole: a plate with a chamfered through hole lowered over a fixed pin (as the
lid goes over the rotor shafts). The analytic pair flips its normals onto the held plate and agrees
with FCL on the same meshes; the plate's chamfer centres it and it slides down the pin."""
from __future__ import annotations

import numpy as np
import pytest

from skills.contact import ContactModel, ContactParams
from skills.contact import testbed as tb

from .driver import AdmittanceDriver


@pytest.fixture(scope="module")
def pin_world(tmp_path_factory):
    return tb.pin_and_plate(tmp_path_factory.mktemp("pin"))


def plate_at(height: float, x: float = 0.0) -> np.ndarray:
    """The plate's pose with its underside `height` above the pin tip, offset by x."""
    T = np.eye(4)
    T[:3, 3] = (x, 0.0, tb.PIN["length"] + height)
    return T


def test_held_hole_wall_contact_pushes_the_plate_as_fcl_does(pin_world):
    analytic = ContactModel(pin_world, ContactParams(stiffness=1e5), [tb.pin_pair()])
    meshes = ContactModel(pin_world, ContactParams(stiffness=1e5, max_contacts=10000))
    for m in (analytic, meshes):
        m.set_held("plate")
    # the plate 10 mm down the pin, shifted +x by 0.25 mm: the pin bears on the hole's −x wall
    T = plate_at(-0.01, 2.5e-4)
    a = analytic.step(T, np.zeros(6), 1e-3)
    f = meshes.step(T, np.zeros(6), 1e-3)
    assert {c.source.split("/")[-1] for c in a.contacts} == {"wall", "peg_side"}
    depth = 2.5e-4 - (tb.PIN["hole_radius"] - tb.PIN["radius"])
    assert all(c.depth == pytest.approx(depth, rel=1e-6) for c in a.contacts)
    assert a.force[0] < 0 and f.force[0] < 0          # the pin pushes the plate back towards −x, centring it
    assert np.allclose(a.force[1:], 0.0, atol=1e-9)
    (fc,) = f.contacts
    assert fc.depth == pytest.approx(depth, rel=0.25)  # FCL's merged depth includes its edge artefacts
    assert np.dot(fc.normal, (-1.0, 0.0, 0.0)) > 0.99


def test_plate_chamfer_centres_it_over_the_pin_and_it_slides_down(pin_world):
    model = ContactModel(pin_world, ContactParams(stiffness=1e5), [tb.pin_pair()])
    model.set_held("plate")
    T_task = np.diag([1.0, -1.0, -1.0, 1.0])  # on the plate's underside, z down
    drv = AdmittanceDriver(model, plate_at(0.002, 1.5e-3), T_task, gains=[1e-3, 1e-3, 1e-3, 0, 0, 0],
                           setpoint=[0, 0, -15.0, 0, 0, 0], keep_results=True)
    drv.run(1.2)
    touched = {c.source.split("/")[-1] for r in drv.trace.results for c in r.contacts}
    assert "chamfer" in touched or "peg_chamfer" in touched
    assert drv.T[2, 3] < tb.PIN["length"] - 0.01                    # well down the pin
    assert abs(drv.T[0, 3]) <= tb.PIN["hole_radius"] - tb.PIN["radius"] + 1e-6   # centred within the clearance
    assert np.allclose(drv.trace.wrench_task[-1], 0.0, atol=1e-6)   # sliding freely once centred
