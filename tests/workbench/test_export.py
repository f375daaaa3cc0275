"""The package export: validates against the schema, re-exports byte-identically, meshes fit the clearances."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.workbench.conftest import REPO, SAMPLES, open_sample

SAMPLE_NAMES = ("compressor", "peg_board", "belt_drive")


def _files(root: Path) -> dict:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _cli(freecadcmd: str, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, ARBENCH_FREECADCMD=freecadcmd)
    main = "import sys; from assembly_service.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", main, "export", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("sample", SAMPLE_NAMES)
def test_arbench_export_reproduces_the_committed_package_byte_for_byte(freecadcmd, tmp_path, sample):
    out = tmp_path / "package"
    model = SAMPLES / sample / "{}.FCStd".format(sample)
    first = _cli(freecadcmd, str(model), "-o", str(out))
    assert first.returncode == 0, first.stderr
    assert "liaison" in first.stdout
    committed = _files(SAMPLES / sample / "package")
    assert _files(out) == committed
    again = _cli(freecadcmd, str(model), "-o", str(out), "--json")  # re-export over the old package
    assert again.returncode == 0, again.stderr
    assert json.loads(again.stdout)["ok"] is True
    assert _files(out) == committed


def test_arbench_export_reports_failures(freecadcmd, tmp_path):
    missing = _cli(freecadcmd, str(tmp_path / "nope.FCStd"), "-o", str(tmp_path / "out"))
    assert missing.returncode == 1 and "does not exist" in missing.stderr
    (tmp_path / "busy").mkdir()
    (tmp_path / "busy" / "notes.txt").write_text("mine")
    refused = _cli(freecadcmd, str(SAMPLES / "compressor" / "compressor.FCStd"), "-o", str(tmp_path / "busy"))
    assert refused.returncode == 1 and "is not an assembly package" in refused.stderr
    assert (tmp_path / "busy" / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("sample", SAMPLE_NAMES)
def test_committed_packages_validate_against_the_schema(sample):
    from assembly_service.package.models import AssemblyPackage

    data = json.loads((SAMPLES / sample / "package" / "assembly.json").read_text())
    try:
        import jsonschema
    except ImportError:
        jsonschema = None
    if jsonschema is not None:
        schema = json.loads((REPO / "schemas" / "assembly.schema.json").read_text())
        jsonschema.validate(data, schema)
    package = AssemblyPackage.model_validate(data)
    for part in package.parts:
        stl = SAMPLES / sample / "package" / part.mesh
        assert stl.is_file()
        import hashlib

        assert hashlib.sha256(stl.read_bytes()).hexdigest() == part.mesh_sha256
    assert package.tessellation.linear_deflection <= package.tessellation.smallest_clearance / 10 + 1e-15


def _load(sample):
    from assembly_service.package.models import AssemblyPackage

    root = SAMPLES / sample / "package"
    return root, AssemblyPackage.model_validate_json((root / "assembly.json").read_text())


@pytest.mark.parametrize("sample", SAMPLE_NAMES)
def test_meshes_are_closed_in_metres_in_the_part_frame(sample):
    import trimesh

    root, package = _load(sample)
    for part in package.parts:
        mesh = trimesh.load(root / part.mesh)
        assert mesh.is_watertight, part.name
        assert mesh.volume == pytest.approx(part.volume, rel=2e-3), part.name
        chord = package.tessellation.linear_deflection + 1e-9  # the polygon lies inside the circle by up to this
        assert mesh.bounds[0] == pytest.approx(part.bounding_box.min, abs=chord)
        assert mesh.bounds[1] == pytest.approx(part.bounding_box.max, abs=chord)
        if part.mass is not None:
            assert part.mass == pytest.approx(part.volume * part.material.density)


def _ring_sections(vertices: np.ndarray, center_xy, radius: float) -> int:
    """How many distinct angles the mesh vertices on a cylinder of this radius have: its polygon's sections."""
    d = vertices[:, :2] - np.asarray(center_xy)
    on = np.abs(np.hypot(d[:, 0], d[:, 1]) - radius) < 1e-7
    return len(np.unique(np.round(np.arctan2(d[on, 1], d[on, 0]), 7)))


def _fcl_object(root, part, offset=(0.0, 0.0, 0.0)):
    import fcl
    import trimesh

    mesh = trimesh.load(root / part.mesh)
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.faces))
    model.addSubModel(mesh.vertices, mesh.faces)
    model.endModel()
    transform = fcl.Transform(np.array(part.placement.wxyz), np.array(part.placement.xyz) + np.array(offset))
    return fcl.CollisionObject(model, transform), mesh


@pytest.mark.parametrize("sample, task", [("peg_board", "insert_peg_6"), ("compressor", "insert_bigrotor"),
                                          ("compressor", "insert_littlerotor")])
def test_peg_in_its_bore_does_not_falsely_collide_at_the_design_clearance(sample, task):
    import fcl

    root, package = _load(sample)
    t = package.task(task)
    peg, hole = package.part(t.moving_part), package.part(t.fixed_part)
    c = t.parameters.clearance
    lift = (0.0, 0.0, 1e-5)  # off the hole's floor, so that only the lateral clearance is tested
    fixed, hole_mesh = _fcl_object(root, hole)
    moving, peg_mesh = _fcl_object(root, peg, lift)
    assert not fcl.collide(fixed, moving, fcl.CollisionRequest(), fcl.CollisionResult())
    pushed, _ = _fcl_object(root, peg, (0.75 * c, 0.0, 1e-5))  # 1.5 radial clearances sideways: it must hit
    assert fcl.collide(fixed, pushed, fcl.CollisionRequest(), fcl.CollisionResult())
    # same number of sections on peg and bore, and the chord error is below a tenth of the clearance
    hole_frame = package.frame(t.fixed_frame)
    hole_center = np.array(hole_frame.primitive.center[:2])
    n_peg = _ring_sections(peg_mesh.vertices, (0.0, 0.0), t.parameters.peg_diameter / 2)
    n_hole = _ring_sections(hole_mesh.vertices, hole_center, t.parameters.hole_diameter / 2)
    assert n_peg == n_hole > 3
    for radius, n in ((t.parameters.peg_diameter / 2, n_peg), (t.parameters.hole_diameter / 2, n_hole)):
        assert radius * (1 - math.cos(math.pi / n)) < c / 10


def test_zip_export_is_deterministic_and_matches_the_folder(fc, tmp_path):
    doc = open_sample(fc, "peg_board")
    try:
        content = fc.core.export_package(doc, str(tmp_path / "a"), as_zip=True)
        fc.core.export_package(doc, str(tmp_path / "b.zip"), as_zip=True)
        fc.core.export_package(doc, str(tmp_path / "folder"))
    finally:
        fc.App.closeDocument(doc.Name)
    a, b = (tmp_path / "a.zip").read_bytes(), (tmp_path / "b.zip").read_bytes()
    assert a == b
    with zipfile.ZipFile(tmp_path / "a.zip") as z:
        zipped = {n: z.read(n) for n in z.namelist()}
    assert zipped == _files(tmp_path / "folder")
    assert json.loads(zipped["assembly.json"]) == content
    assert content["tessellation"]["smallest_clearance"] == pytest.approx(2e-5)
    screw = next(t for t in content["tasks"] if t["type"] == "screw")
    assert screw["parameters"] == {"type": "screw", "nominal_diameter": 0.008, "pitch": 0.00125,
                                   "engagement_length": 0.016, "travel": 0.016}


def test_export_of_a_small_document_in_si_units(fc, doc, tmp_path):
    V, Part, core = fc.V, fc.Part, fc.core
    plate = doc.addObject("Part::Feature", "plate")
    plate.Shape = Part.makeBox(40, 40, 10, V(-20, -20, 0)).cut(Part.makeCylinder(2.55, 8, V(0, 0, 2)))
    pin = doc.addObject("Part::Feature", "pin")
    pin.Shape = Part.makeCylinder(2.5, 20)
    pin.Placement = fc.App.Placement(V(100, 200, 302), fc.App.Rotation(V(0, 0, 1), 90))
    doc.recompute()
    core.make_part_frame(plate, fixed=True, material="steel", density=8000)
    hole = [f"Face{i + 1}" for i, f in enumerate(plate.Shape.Faces) if isinstance(f.Surface, Part.Cylinder)][0]
    # move the pin into the hole, then annotate it
    pin.Placement = fc.App.Placement(V(0, 0, 2), fc.App.Rotation(V(0, 0, 1), 90))
    task = core.make_task("insert", pin, "Face1", plate, hole, name="insert_pin")
    assert task.Clearance == pytest.approx(0.1)
    core.set_symmetry(pin, "axisymmetric")  # about the pin's own part frame
    content = core.export_package(doc, str(tmp_path / "pkg"))
    from assembly_service.package.models import AssemblyPackage

    package = AssemblyPackage.model_validate(content)
    assert package.part("pin").symmetry.frame == "pin_frame"
    assert package.frame("pin_frame").role == "part" and package.frame("pin_frame").pose.xyz == [0, 0, 0]
    assert "plate_frame" not in {f.name for f in package.frames}
    pin_entry = next(p for p in content["parts"] if p["name"] == "pin")
    assert pin_entry["placement"]["xyz"] == [0.0, 0.0, 0.002]
    assert pin_entry["placement"]["wxyz"] == pytest.approx([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])
    assert pin_entry["volume"] == pytest.approx(math.pi * 0.0025 ** 2 * 0.02, rel=1e-9)
    assert "mass" not in pin_entry and pin_entry["fixed"] is False
    plate_entry = next(p for p in content["parts"] if p["name"] == "plate")
    assert plate_entry["fixed"] is True and plate_entry["material"] == {"name": "steel", "density": 8000.0}
    assert plate_entry["mass"] == pytest.approx(8000 * plate_entry["volume"])
    ixx = plate_entry["inertia"][0][0]
    assert 0 < ixx < plate_entry["mass"] * (0.04 ** 2 + 0.01 ** 2) / 12 * 1.01
    t = content["tasks"][0]
    assert t["parameters"]["clearance"] == pytest.approx(1e-4) and t["parameters"]["insertion_length"] == pytest.approx(0.008)
    assert t["assembly_direction"] == [0.0, 0.0, -1.0]
    assert "grasp_frame" not in t  # no grasp frame: a warning, not an error
    assert any("no grasp frame" in p.message for p in core.validate(doc))
    assert content["tessellation"]["linear_deflection"] == pytest.approx(1e-5)


def test_arbench_export_uses_its_own_core_over_an_older_copy_in_freecads_mod_folder(freecadcmd, tmp_path):
    from assembly_service.cli.install_workbench import install

    data_home = tmp_path / "xdg"
    installed = install(data_home / "FreeCAD" / "Mod", copy=True)
    export_py = Path(installed) / "core" / "export.py"
    assert export_py.is_file()
    export_py.write_text(export_py.read_text().replace('EXPORTER = "arbench_workbench 0.1.0"',
                                                       'EXPORTER = "a stale copy"'))
    env = dict(os.environ, ARBENCH_FREECADCMD=freecadcmd, XDG_DATA_HOME=str(data_home), HOME=str(tmp_path))
    main = "import sys; from assembly_service.cli import main; sys.exit(main(sys.argv[1:]))"
    out = tmp_path / "package"
    proc = subprocess.run([sys.executable, "-c", main, "export", str(SAMPLES / "compressor" / "compressor.FCStd"),
                           "-o", str(out)], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert json.loads((out / "assembly.json").read_text())["source"]["exporter"] == "arbench_workbench 0.1.0"


@pytest.mark.parametrize("sample", SAMPLE_NAMES)
def test_the_generator_rebuilds_the_committed_sample(freecadcmd, tmp_path, sample):
    """The samples are reproducible: the generator gives the committed package again (only the hash of the
    new .FCStd differs, since FreeCAD stamps the save time into it)."""
    env = dict(os.environ, ARBENCH_SAMPLE_OUT=str(tmp_path))
    proc = subprocess.run([freecadcmd, str(SAMPLES / sample / "generate.py")], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert (tmp_path / "package" / "assembly.json").is_file(), proc.stdout[-2000:] + proc.stderr[-2000:]
    fresh, committed = _files(tmp_path / "package"), _files(SAMPLES / sample / "package")
    new_json, old_json = json.loads(fresh.pop("assembly.json")), json.loads(committed.pop("assembly.json"))
    assert fresh == committed  # the meshes, byte for byte
    new_json["source"].pop("sha256")
    old_json["source"].pop("sha256")
    assert new_json == old_json


def test_unannotated_visible_solids_are_exported_too(fc, doc, tmp_path):
    V, Part, core = fc.V, fc.Part, fc.core
    plate = doc.addObject("Part::Feature", "plate")
    plate.Shape = Part.makeBox(40, 40, 10, V(-20, -20, 0)).cut(Part.makeCylinder(2.55, 8, V(0, 0, 2)))
    pin = doc.addObject("Part::Feature", "pin")
    pin.Shape = Part.makeCylinder(2.5, 20, V(0, 0, 2))
    wall = doc.addObject("Part::Feature", "wall")  # no annotation, but in the way
    wall.Shape = Part.makeBox(5, 40, 30, V(30, -20, 0))
    tool = doc.addObject("Part::Box", "tool")  # consumed by the cut below: not a part
    tool.Length = 5
    body = doc.addObject("Part::Cut", "block")
    body.Base, body.Tool = doc.addObject("Part::Box", "raw"), tool
    body.Placement = fc.App.Placement(V(-80, 0, 0), fc.App.Rotation())
    doc.recompute()
    core.make_part_frame(plate, fixed=True)
    hole = next(f"Face{i + 1}" for i, f in enumerate(plate.Shape.Faces) if isinstance(f.Surface, Part.Cylinder))
    core.make_task("insert", pin, "Face1", plate, hole)
    content = core.export_package(doc, str(tmp_path / "pkg"))
    assert [p["name"] for p in content["parts"]] == ["plate", "pin", "wall", "block"]
    assert any(p.object == "wall" and "has no part frame" in p.message for p in core.validate(doc))


def test_parts_inside_an_app_part_container_are_placed_in_the_assembly_frame(fc, doc, tmp_path):
    V, Part, core = fc.V, fc.Part, fc.core
    group = doc.addObject("App::Part", "cell")
    group.Placement = fc.App.Placement(V(100, 0, 0), fc.App.Rotation(V(0, 0, 1), 90))
    plate = doc.addObject("Part::Feature", "plate")
    plate.Shape = Part.makeBox(40, 40, 10, V(-20, -20, 0)).cut(Part.makeCylinder(2.55, 8, V(0, 0, 2)))
    group.addObject(plate)
    pin = doc.addObject("Part::Feature", "pin")  # outside the container, placed where the hole is
    pin.Shape = Part.makeCylinder(2.5, 20)
    pin.Placement = fc.App.Placement(V(100, 0, 2), fc.App.Rotation())
    doc.recompute()
    hole = next(f"Face{i + 1}" for i, f in enumerate(plate.Shape.Faces) if isinstance(f.Surface, Part.Cylinder))
    task = core.make_task("insert", pin, "Face1", plate, hole, name="insert_pin")
    assert task.Clearance == pytest.approx(0.1) and task.InsertionLength == pytest.approx(8.0)
    assert [o.Name for o in doc.Objects if "Touched" in o.State and o.Name in ("plate", "pin", "cell")] == []
    content = core.export_package(doc, str(tmp_path / "pkg"))
    placement = next(p for p in content["parts"] if p["name"] == "plate")["placement"]
    assert placement["xyz"] == pytest.approx([0.1, 0.0, 0.0])
    assert placement["wxyz"] == pytest.approx([math.cos(math.pi / 4), 0, 0, math.sin(math.pi / 4)])
    frame = doc.getObject(task.FixedFrame.Name)
    assert (frame.Placement.Base - V(100, 0, 10)).Length < 1e-9  # drawn at the hole's mouth, in the assembly


def test_zip_and_folder_modes_follow_the_umask(fc, tmp_path):
    doc = open_sample(fc, "peg_board")
    old = os.umask(0o027)
    try:
        fc.core.export_package(doc, str(tmp_path / "pkg.zip"), as_zip=True)
        fc.core.export_package(doc, str(tmp_path / "pkg"))
    finally:
        os.umask(old)
        fc.App.closeDocument(doc.Name)
    assert (tmp_path / "pkg.zip").stat().st_mode & 0o777 == 0o640  # not mkstemp's 0600
    assert (tmp_path / "pkg").stat().st_mode & 0o777 == 0o750
