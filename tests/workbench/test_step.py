"""Real CAD: STEP assemblies written by FreeCAD's own exporter (AP203 and AP214, App::Part containers, links,
a link array, B-spline cylinders split in halves), imported headless, suggested, exported and planned."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.workbench import cad_models
from tests.workbench.conftest import REPO, SAMPLES, open_sample

pytestmark = pytest.mark.freecad
SCHEMES = {"AP203": "CONFIG_CONTROL_DESIGN", "AP214IS": "AUTOMOTIVE_DESIGN"}


@pytest.fixture(scope="session")
def step_files(freecadcmd, tmp_path_factory) -> dict:
    """{(scheme, model name): path}, written by FreeCAD's STEP exporter in a HOME of their own (the scheme is a
    preference read when Part loads, and FreeCAD saves preferences on exit)."""
    out = {}
    for scheme in SCHEMES:
        folder = tmp_path_factory.mktemp("step_" + scheme)
        env = dict(os.environ, HOME=str(folder / "home"), ARBENCH_REPO=str(REPO), ARBENCH_STEP_SCHEME=scheme,
                   ARBENCH_STEP_OUT=str(folder))
        code = "exec(open({!r}).read())".format(str(Path(cad_models.__file__)))
        proc = subprocess.run([freecadcmd, "-c", code], env=env, capture_output=True, text=True, timeout=300)
        written = sorted(folder.glob("*.st*p"))
        assert len(written) == 5, proc.stdout[-3000:] + proc.stderr[-3000:]
        for path in written:
            out[scheme, path.name.rsplit(".", 1)[0]] = path
    return out


@pytest.fixture
def imported(fc, step_files):
    docs = []

    def load(scheme: str, name: str):
        doc = fc.core.import_step(str(step_files[scheme, name]))
        docs.append(doc)
        return doc

    yield load
    for doc in docs:
        fc.App.closeDocument(doc.Name)


def _parts(fc, doc) -> dict:
    from arbench_workbench.core import parts

    return {p.Label: p for p in parts.assembly_parts(doc)}


def test_the_exporter_writes_both_schemes_and_b_spline_cylinders(step_files):
    for (scheme, name), path in step_files.items():
        text = path.read_text()
        assert SCHEMES[scheme] in text.split("FILE_SCHEMA", 1)[1][:80], (scheme, name)
    nurbs = step_files["AP214IS", "bolted_nurbs"].read_text()
    assert "B_SPLINE_SURFACE" in nurbs and "CYLINDRICAL_SURFACE" not in nurbs
    assert "CYLINDRICAL_SURFACE" in step_files["AP203", "bolted"].read_text()


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", ["bolted", "bolted_nurbs"])
def test_import_makes_the_leaf_solids_the_parts_named_after_their_products(fc, imported, scheme, name):
    doc = imported(scheme, name)
    parts = _parts(fc, doc)
    assert sorted(parts) == sorted(cad_models.EXPECTED_PARTS)  # no container, each array element its own part
    from arbench_workbench.core import parts as part_tree

    for label, origin in cad_models.EXPECTED_PARTS.items():
        base = part_tree.global_placement(parts[label]).Base
        assert (base - fc.V(*origin)).Length < 1e-6, (label, base)
    assert all(o.TypeId == "Part::Feature" for o in parts.values())
    summary = fc.core.scale_summary(doc, doc.Name)
    assert summary["warning"] == ""


@pytest.mark.parametrize("scheme", SCHEMES)
@pytest.mark.parametrize("name", ["bolted", "bolted_nurbs"])
def test_suggest_offers_one_pair_per_physical_fit_and_one_task_per_bolt(fc, imported, scheme, name):
    doc = imported(scheme, name)
    fits = fc.core.suggest_fits(doc)
    pairs = [(s.moving_part.Label, s.fixed_part.Label) for s in fits]
    assert len(pairs) == len(set(pairs)), pairs  # split half-cylinders are one feature: no pair twice
    tasks = {s.moving_part.Label: (s.fixed_part.Label, s.hole_on, s.ticked) for s in fits if s.role == "task"}
    assert tasks == {  # a bolt into the longest fit of the stack it passes through; a nut, a washer onto its end
        "BOLT": ("PLATE", "fixed", True), "BOLT_2": ("PLATE", "fixed", True),
        "NUT": ("BOLT", "moving", True), "NUT_2": ("BOLT_2", "moving", True),
        "WASHER_3": ("BOLT", "moving", True), "WASHER_4": ("BOLT_2", "moving", True)}
    liaisons = {(s.moving_part.Label, s.fixed_part.Label) for s in fits if s.role == "liaison"}
    # the washers under the heads cannot get onto the bolts past the plates: the bolts go through them
    assert liaisons == {("BOLT", "BRACKET"), ("BOLT_2", "BRACKET"), ("BOLT", "WASHER"), ("BOLT_2", "WASHER_2")}
    assert all(not s.ticked for s in fits if s.role == "liaison")
    for s in fits:
        assert s.fit_error < 1e-6  # B-spline or not, these are cylinders
        assert s.clearance == pytest.approx(0.5 if s.hole_diameter > 8.2 else 0.1, abs=1e-6)


def test_split_halves_are_one_feature_and_b_splines_fit_a_cylinder(fc, imported):
    from arbench_workbench.core import suggest

    parts = _parts(fc, imported("AP214IS", "bolted_nurbs"))
    holes = suggest.features(parts["PLATE"])
    assert [len(g) for g in holes] == [2, 2]  # two holes, each written as two half faces
    assert all(s.prim.type == "cylinder" and s.prim.radius == pytest.approx(4.2, abs=1e-9) for g in holes for s in g)
    shank = [g for g in suggest.features(parts["BOLT"]) if g[0].prim.radius == pytest.approx(3.95)]
    assert len(shank) == 1 and len(shank[0]) == 2
    surface = shank[0][0].shape.Faces[int(shank[0][0].subname[4:]) - 1].Surface
    assert type(surface).__name__ == "BSplineSurface"


def test_a_mis_scaled_model_is_reported(fc, imported):
    doc = imported("AP214IS", "bolted_x25.4")
    summary = fc.core.scale_summary(doc, doc.Name)
    assert summary["suspect_factor"] == pytest.approx(25.4)
    assert "25.4x too large" in summary["warning"] and summary["smallest_cylinder_mm"] == pytest.approx(200.66)


@pytest.mark.parametrize("sample", ["compressor", "peg_board"])
def test_the_samples_through_step_keep_their_parts_placements_and_insert_pairs(fc, imported, sample):
    from arbench_workbench.core import parts as part_tree

    doc = imported("AP203", sample)
    original = open_sample(fc, sample)
    try:
        want = {p.Label: part_tree.global_placement(p) for p in part_tree.assembly_parts(original)}
        inserts = {(t.MovingFrame.Part.Label, t.FixedFrame.Part.Label) for t in original.Objects
                   if fc.core.is_arbench_object(t, "task") and t.TaskType in ("insert", "screw")}
    finally:
        fc.App.closeDocument(original.Name)
    got = _parts(fc, doc)
    assert sorted(got) == sorted(want)
    for label, pl in want.items():
        assert (part_tree.global_placement(got[label]).Base - pl.Base).Length < 1e-6
    found = {(s.moving_part.Label, s.fixed_part.Label) for s in fc.core.suggest_insert_tasks(doc) if s.ticked}
    assert found == inserts


def test_links_and_a_link_array_are_parts_at_their_global_placement(fc, doc):
    """The GUI's way: App::Link instances and a link array, with frames and tasks on them."""
    from arbench_workbench.core import parts as part_tree

    cad_models.build_bolted(doc)
    parts = part_tree.assembly_parts(doc, visible_only=True)
    kinds = sorted(p.TypeId for p in parts)
    assert kinds == ["App::Link"] * 2 + ["App::LinkElement"] * 4 + ["Part::Feature"] * 4
    assert doc.getObject("WASHER") not in parts and doc.getObject("ASSEMBLY") not in parts
    link = doc.getObject("BOLT_LINK")
    assert (part_tree.global_placement(link).Base - fc.V(90, 30, cad_models.TOP)).Length < 1e-9
    elements = doc.getObject("WASHERS").ElementList
    assert [tuple(part_tree.global_placement(e).Base) for e in elements] == [
        (30, 30, 18), (90, 30, 18), (30, 30, -1.6), (90, 30, -1.6)]
    shank = next(s for s in fc.core.suggest_fits(doc) if s.moving_part == link and s.role == "task")
    frame = fc.core.make_feature_frame(link, shank.moving_subname)
    assert (frame.Placement.Base - fc.V(90, 30, cad_models.TOP - cad_models.SHANK_L)).Length < 1e-6  # the tip
    task = fc.core.make_suggested_task(shank)
    assert task.Problem == "" and task.InsertionLength == pytest.approx(cad_models.PLATE_T)
    assert tuple(task.AssemblyDirection) == pytest.approx((0, 0, -1))
    assert [p for p in fc.core.validate(doc) if p.severity == "error"] == []


def _plan(package_dir: Path):
    from assembly_service.planning import make_plan, precedence_graph
    from assembly_service.planning.loading import load_package_dir

    pkg, meshes = load_package_dir(package_dir)
    return pkg, make_plan(pkg, meshes, precedence_graph(pkg, meshes))


def test_a_linked_model_exports_and_plans(fc, doc, tmp_path):
    cad_models.build_bolted(doc)
    fc.core.fix_base_part(doc)
    made = [fc.core.make_suggested_task(s) for s in fc.core.suggest_fits(doc) if s.role == "task" and s.ticked]
    assert made
    content = fc.core.export_package(doc, str(tmp_path / "pkg"))
    assert len(content["parts"]) == 10
    pkg, plan = _plan(tmp_path / "pkg")
    assert sorted(plan.sequence) == sorted(t.Label for t in made)


def test_arbench_export_step_with_suggest_writes_a_package_the_planner_plans(freecadcmd, step_files, tmp_path):
    env = dict(os.environ, ARBENCH_FREECADCMD=freecadcmd, HOME=str(tmp_path / "home"))
    main = "import sys; from assembly_service.cli import main; sys.exit(main(sys.argv[1:]))"
    out = tmp_path / "bolted"
    proc = subprocess.run([sys.executable, "-c", main, "export", str(step_files["AP214IS", "bolted_nurbs"]), "-o",
                           str(out), "--suggest", "--json"], cwd=REPO, env=env, capture_output=True, text=True,
                          timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    result = json.loads(proc.stdout)
    assert sorted(result["part_names"]) == sorted(cad_models.EXPECTED_PARTS)
    assert result["scale"]["file_unit"] == "mm" and result["scale"]["warning"] == ""
    report = json.loads((out / "suggest.json").read_text())
    assert report == result["suggest"] and report["fixed_part"] == "BRACKET"
    assert sorted(report["created"]) == sorted("insert_" + p for p in cad_models.EXPECTED_PARTS
                                               if p not in ("PLATE", "BRACKET", "WASHER", "WASHER_2"))
    assert report["failed"] == [] and report["ambiguous"] == []
    assert {(x["moving_part"], x["fixed_part"]) for x in report["liaisons"]} == {
        ("BOLT", "BRACKET"), ("BOLT_2", "BRACKET"), ("BOLT", "WASHER"), ("BOLT_2", "WASHER_2")}
    pkg, plan = _plan(out)
    assert sorted(plan.sequence) == sorted(report["created"])
    assert pkg.source.model == "bolted_nurbs.step"
    for entry in plan.entries:
        assert entry.application_parameters is not None
