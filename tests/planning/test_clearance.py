"""The transfer's clearance depth, checked against the meshes with FCL: from the clearance pose the moving part
can move sideways in any direction without touching what is already assembled; from the old 20 mm stand-off the
compressor's lid could not (the rotor shafts stand 40 mm above the housing)."""
from __future__ import annotations

from pathlib import Path

import fcl
import numpy as np
import pytest

from assembly_service.planning import load_package_dir, make_plan, precedence_graph
from assembly_service.planning.geometry import pose_matrix

SAMPLES = Path(__file__).resolve().parents[2] / "cad_samples"


def _placed(pkg, meshes, part):
    m = meshes[part].copy()
    m.apply_transform(pose_matrix(pkg.part(part).placement))
    return m


def _collides(mesh_a, shift, mesh_b) -> bool:
    def obj(m, t):
        bvh = fcl.BVHModel()
        bvh.beginModel(len(m.vertices), len(m.faces))
        bvh.addSubModel(np.asarray(m.vertices) + t, np.asarray(m.faces, dtype=np.int32))
        bvh.endModel()
        return fcl.CollisionObject(bvh, fcl.Transform())
    return fcl.collide(obj(mesh_a, shift), obj(mesh_b, np.zeros(3)), fcl.CollisionRequest(), fcl.CollisionResult()) > 0


@pytest.fixture(scope="module")
def compressor():
    pkg, meshes = load_package_dir(SAMPLES / "compressor" / "package")
    return pkg, meshes, make_plan(pkg, meshes, precedence_graph(pkg, meshes))


def _sideways(distance: float) -> list[np.ndarray]:
    return [distance * np.array([np.cos(a), np.sin(a), 0.0]) for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)]


def test_the_lid_passes_over_the_rotors_from_its_clearance_pose_and_not_from_the_stand_off(compressor):
    pkg, meshes, plan = compressor
    [entry] = [e for e in plan.entries if e.task == "place_lid"]
    app = entry.application_parameters
    up = -np.asarray(pkg.task("place_lid").assembly_direction, dtype=float)
    lid = _placed(pkg, meshes, "lid")
    in_place = [_placed(pkg, meshes, p) for p in ("housing", "small_rotor", "big_rotor")]
    assert app.clearance_depth > app.approach_depth
    for shift in _sideways(0.12):  # the lid's radius and more: it would have to pass the shafts
        assert not any(_collides(lid, app.clearance_depth * up + shift, other) for other in in_place)
    hits = [any(_collides(lid, app.approach_depth * up + shift, other) for other in in_place) for shift in _sideways(0.12)]
    assert sum(hits) >= 6  # from the stand-off, most ways in run into a shaft


def test_a_task_with_nothing_above_its_target_keeps_its_stand_off(compressor):
    """The first rotor: only the housing is in place, and its bore is what the rotor goes into."""
    _, _, plan = compressor
    first = plan.entries[0].application_parameters
    assert first.clearance_depth == pytest.approx(first.approach_depth)
    machine = plan.entries[0].composed_skill
    assert machine.parameters["clearance_offset"] == machine.parameters["prehole_offset"]
