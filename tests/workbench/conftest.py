"""Fixtures of the workbench tests: real FreeCAD, imported headless into the test process."""
from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

REPO = Path(__file__).resolve().parents[2]
SAMPLES = REPO / "cad_samples"


@pytest.fixture(scope="session")
def fc(freecad):
    """FreeCAD, Part and the ARBench core, with FreeCAD's Mod folder importable (PartDesign)."""
    mod = os.path.join(freecad.getResourceDir(), "Mod")
    if mod not in sys.path:
        sys.path.append(mod)
    if str(SAMPLES) not in sys.path:
        sys.path.append(str(SAMPLES))
    import Part

    from arbench_workbench import core

    return SimpleNamespace(App=freecad, Part=Part, core=core, V=freecad.Vector)


@pytest.fixture
def doc(fc):
    d = fc.App.newDocument("arbench_test")
    yield d
    fc.App.closeDocument(d.Name)


def open_sample(fc, name: str):
    return fc.App.openDocument(str(SAMPLES / name / "{}.FCStd".format(name)))


def load_generator(name: str):
    """A sample's generator module, imported without running it."""
    spec = importlib.util.spec_from_file_location("cad_samples.{}.generate".format(name),
                                                  SAMPLES / name / "generate.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def add_part(fc, doc, name, shape, placement=None):
    obj = doc.addObject("Part::Feature", name)
    obj.Shape = shape
    if placement is not None:
        obj.Placement = placement
    doc.recompute()
    return obj


def local_name(fc, obj, kind, predicate) -> str:
    """The one sub-element of obj's shape (in its part frame) for which predicate holds."""
    from arbench_workbench.core import geometry

    shape = geometry.local_shape(obj)
    items = {"Vertex": shape.Vertexes, "Edge": shape.Edges, "Face": shape.Faces}[kind]
    hits = ["{}{}".format(kind, i + 1) for i, e in enumerate(items) if predicate(e)]
    assert len(hits) == 1, hits
    return hits[0]


def assert_pose(fc, placement, origin, z=None, x=None, tol=1e-6):
    """The placement's origin and (optionally) z and x axes equal the hand-computed values."""
    o = placement.Base
    assert (o - fc.V(*origin)).Length < tol, (tuple(o), origin)
    rot = placement.Rotation
    if z is not None:
        got = rot.multVec(fc.V(0, 0, 1))
        assert (got - fc.V(*z)).Length < tol, (tuple(got), z)
    if x is not None:
        got = rot.multVec(fc.V(1, 0, 0))
        assert (got - fc.V(*x)).Length < tol, (tuple(got), x)
