"""Validate agrees with the service's loader: every package that Validate passes, the loader accepts.

Each mutation is something a user can do to a sample in FreeCAD (rename, delete, hide, move, edit a property
in the property view, annotate again); the mutated model is validated, and when Validate finds no error it
is exported and loaded by `assembly_service.package.loader`, which must accept it.
"""
from __future__ import annotations

import pytest

from tests.workbench.conftest import open_sample

pytestmark = pytest.mark.freecad


def _obj(doc, name):
    found = doc.getObject(name) or next((o for o in doc.Objects if o.Label == name), None)
    assert found is not None, name
    return found


def _again(doc, fc):
    """Insert the small rotor into its bore once more, through the core (which must refuse it)."""
    t = _obj(doc, "insert_littlerotor")
    fc.core.make_task("insert", t.MovingFrame.Part, t.MovingFrame.SubElement, t.FixedFrame.Part,
                      t.FixedFrame.SubElement, name="insert_again")


def _move(doc, name, dx=0.0, dz=0.0):
    part = _obj(doc, name)
    pl = part.Placement
    part.Placement = type(pl)(pl.Base + type(pl.Base)(dx, 0, dz), pl.Rotation)


MUTATIONS = {
    "unchanged": lambda doc, fc: None,
    "a part label that is no valid name": lambda doc, fc: setattr(_obj(doc, "lid"), "Label", "the lid"),
    "a frame label taking a part's name": lambda doc, fc: setattr(_obj(doc, "lid_bottom"), "Label", "housing"),
    "a part label taking a frame's name": lambda doc, fc: setattr(_obj(doc, "lid"), "Label", "lid_grasp"),
    "two parts exported under one name": lambda doc, fc: (setattr(_obj(doc, "lid"), "Label", "the lid"),
                                                          setattr(_obj(doc, "fixture"), "Label", "lid")),
    "two frames exported under one name": lambda doc, fc: (setattr(_obj(doc, "lid_grasp"), "Label", "a grasp"),
                                                           setattr(_obj(doc, "lid_bottom"), "Label", "lid_grasp")),
    "a part label with unicode": lambda doc, fc: setattr(_obj(doc, "small_rotor"), "Label", "Läufer"),
    "a task's frame deleted": lambda doc, fc: doc.removeObject(_obj(doc, "housing_small_bore").Name),
    "a task frame deleted": lambda doc, fc: doc.removeObject(_obj(doc, "place_lid_task").Name),
    "a grasp frame deleted": lambda doc, fc: doc.removeObject(_obj(doc, "lid_grasp").Name),
    "a moved part deleted": lambda doc, fc: doc.removeObject(_obj(doc, "big_rotor").Name),
    "an unannotated part hidden": lambda doc, fc: setattr(_obj(doc, "fixture"), "Visibility", False),
    "an annotated part hidden": lambda doc, fc: setattr(_obj(doc, "lid"), "Visibility", False),
    "a moved part marked fixed": lambda doc, fc: setattr(_obj(doc, "small_rotor_frame"), "Fixed", True),
    "a negative density": lambda doc, fc: setattr(_obj(doc, "lid_frame"), "Density", -5.0),
    "a precedence cycle": lambda doc, fc: setattr(_obj(doc, "insert_littlerotor"), "After", [_obj(doc, "place_lid")]),
    "a precedence on a frame": lambda doc, fc: setattr(_obj(doc, "place_lid"), "After", [_obj(doc, "lid_grasp")]),
    "two tasks moving one part": lambda doc, fc: setattr(_obj(doc, "insert_bigrotor"), "MovingFrame",
                                                         _obj(doc, "small_rotor_body")),
    "the same insert made again": _again,
    "a grasp frame of another part": lambda doc, fc: setattr(_obj(doc, "place_lid"), "GraspFrame",
                                                             _obj(doc, "small_rotor_grasp")),
    "a symmetry about another part's frame": lambda doc, fc: setattr(
        next(o for o in doc.Objects if fc.core.is_arbench_object(o, "symmetry")), "Frame", _obj(doc, "lid_bottom")),
    "a rotor moved off its bore's axis": lambda doc, fc: _move(doc, "small_rotor", 1.0),
    "the lid lifted off the housing": lambda doc, fc: _move(doc, "lid", dz=5.0),
    "a frame offset": lambda doc, fc: fc.core.set_frame_offset(_obj(doc, "small_rotor_grasp"), (0, 0, 5, 0, 0, 30)),
}


def _loader_verdict(path) -> str:
    """"accepted", or what the loader said."""
    from assembly_service.package.errors import PackageError
    from assembly_service.package.loader import UploadLimits, load_package, read_zip

    limits = UploadLimits()
    try:
        load_package(read_zip(path.read_bytes(), limits), limits)
    except PackageError as exc:
        return "refused: {}".format(exc)
    return "accepted"


@pytest.mark.parametrize("mutation", list(MUTATIONS))
def test_validate_passes_only_what_the_loader_accepts(fc, tmp_path, mutation):
    doc = open_sample(fc, "compressor")
    try:
        try:
            MUTATIONS[mutation](doc, fc)
        except fc.core.AnnotationError:
            pass  # the core refused the user's action: nothing was made
        doc.recompute()
        errors = [p for p in fc.core.validate(doc) if p.severity == "error"]
        if errors:
            with pytest.raises(fc.core.AnnotationError):
                fc.core.export_package(doc, str(tmp_path / "pkg.zip"), as_zip=True)
            assert not (tmp_path / "pkg.zip").exists()
            return
        fc.core.export_package(doc, str(tmp_path / "pkg.zip"), as_zip=True)
    finally:
        fc.App.closeDocument(doc.Name)
    assert _loader_verdict(tmp_path / "pkg.zip") == "accepted", mutation
