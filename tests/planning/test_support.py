"""Support precedence, linear plans, the threaded-pair exemption and the removal-path message, on small packages."""
from __future__ import annotations

import pytest
import trimesh

from assembly_service.planning import BlockedTaskError, SubassemblyError, precedence_graph
from tests.planning.builders import IDENTITY, box_part, frame, package, place_task, tag_under_bridge


def _mesh_part(name: str, mesh: trimesh.Trimesh, *, fixed: bool = False) -> dict:
    lo, hi = mesh.bounds
    return {"name": name, "mesh": f"meshes/{name}.stl", "fixed": fixed,
            "placement": {"xyz": [0.0, 0.0, 0.0], "wxyz": IDENTITY, "relative_to": "assembly"},
            "volume": float(abs(mesh.volume)), "center_of_mass": [float(c) for c in mesh.center_mass],
            "bounding_box": {"min": [float(c) for c in lo], "max": [float(c) for c in hi]}}


def _axial_task(name: str, kind: str, moving: str, fixed: str, direction, hole_on: str = "fixed", **parameters):
    frames = [frame(f"{name}_moving", moving), frame(f"{name}_fixed", fixed), frame(f"{moving}_grasp", moving, role="grasp")]
    task = {"name": name, "type": kind, "moving_part": moving, "fixed_part": fixed, "hole_on": hole_on,
            "moving_frame": f"{name}_moving", "fixed_frame": f"{name}_fixed", "task_frame": f"{name}_moving",
            "grasp_frame": f"{moving}_grasp", "assembly_direction": list(direction),
            "parameters": {"type": kind, **parameters}}
    return task, frames


def test_a_block_against_a_plate_needs_the_plate_first_though_nothing_blocks():
    base, base_mesh = box_part("base", (-0.1, -0.1, -0.01), (0.1, 0.1, 0.0), fixed=True)
    plate, plate_mesh = box_part("plate", (-0.05, -0.05, 0.0), (0.0, 0.05, 0.01))
    block, block_mesh = box_part("block", (0.0, -0.01, 0.0), (0.02, 0.01, 0.01))  # against the plate's +x side
    t_plate, f_plate = place_task("place_plate", "plate", "base", (0.0, 0.0, -1.0))
    t_block, f_block = place_task("place_block", "block", "plate", (-1.0, 0.0, 0.0))
    pkg = package("side", [base, plate, block], [t_block, t_plate], f_plate + f_block)
    g = precedence_graph(pkg, {"base": base_mesh, "plate": plate_mesh, "block": block_mesh})
    assert [(e.before, e.after, e.reason, e.supporting_part, e.blocking_part) for e in g.edges] == [
        ("place_plate", "place_block", "support", "plate", None)]
    assert g.feasible_sequences == 1  # without the support edge, either order would count
    assert "'block' goes onto 'plate', which 'place_plate' places" in g.edges[0].detail


def test_a_task_that_needs_a_subassembly_is_refused_naming_both_parts():
    pkg, meshes = tag_under_bridge()
    with pytest.raises(SubassemblyError) as info:
        precedence_graph(pkg, meshes)
    err = info.value
    assert err.parts == ["tag", "plate"] and err.task == "place_tag" and err.fixed_task == "place_plate"
    assert err.tasks == ["place_tag", "place_bridge", "place_plate"]
    assert "'tag' and 'plate' joined first as a subassembly" in str(err)


def test_user_precedence_against_a_support_edge_is_a_conflict():
    base, base_mesh = box_part("base", (-0.1, -0.1, -0.01), (0.1, 0.1, 0.0), fixed=True)
    plate, plate_mesh = box_part("plate", (-0.05, -0.05, 0.0), (0.0, 0.05, 0.01))
    block, block_mesh = box_part("block", (0.0, -0.01, 0.0), (0.02, 0.01, 0.01))
    t_plate, f_plate = place_task("place_plate", "plate", "base", (0.0, 0.0, -1.0))
    t_block, f_block = place_task("place_block", "block", "plate", (-1.0, 0.0, 0.0))
    pkg = package("side", [base, plate, block], [t_plate, t_block], f_plate + f_block,
                  precedence=[{"before": "place_block", "after": "place_plate", "reason": "user"}])
    g = precedence_graph(pkg, {"base": base_mesh, "plate": plate_mesh, "block": block_mesh})
    assert [(e.before, e.after, e.reason) for e in g.edges] == [("place_plate", "place_block", "support")]
    assert [(c.before, c.after, c.geometric_path) for c in g.conflicts] == [
        ("place_block", "place_plate", ["place_plate", "place_block"])]


def _pin_and_nut():
    """A pin standing in a fixed base, and a nut modelled at its thread's minor diameter (it overlaps the pin)."""
    base = trimesh.creation.annulus(r_min=0.0041, r_max=0.03, height=0.01)
    base.apply_translation((0, 0, -0.005))
    pin = trimesh.creation.cylinder(radius=0.004, height=0.04, sections=64)
    pin.apply_translation((0, 0, 0.01))  # z -0.01 .. 0.03
    nut = trimesh.creation.annulus(r_min=0.0033, r_max=0.0065, height=0.006, sections=64)
    nut.apply_translation((0, 0, 0.02))  # z 0.017 .. 0.023
    meshes = {"base": base, "pin": pin, "nut": nut}
    t_pin, f_pin = _axial_task("insert_pin", "insert", "pin", "base", (0.0, 0.0, -1.0), peg_diameter=0.008,
                               hole_diameter=0.0082, clearance=0.0002, insertion_length=0.01, travel=0.01)
    t_nut, f_nut = _axial_task("screw_nut", "screw", "nut", "pin", (0.0, 0.0, -1.0), hole_on="moving",
                               nominal_diameter=0.008, pitch=0.00125, engagement_length=0.006, travel=0.007)
    pkg = package("pin_nut", [_mesh_part("base", base, fixed=True), _mesh_part("pin", pin), _mesh_part("nut", nut)],
                  [t_pin, t_nut], f_pin + f_nut)
    return pkg, meshes


def test_the_threaded_pair_is_exempt_whichever_part_is_swept():
    pkg, meshes = _pin_and_nut()
    g = precedence_graph(pkg, meshes)
    # The pin's removal passes through the nut's (modelled) thread: not a blocker. The nut still needs its pin.
    assert [(e.before, e.after, e.reason, e.supporting_part) for e in g.edges] == [
        ("insert_pin", "screw_nut", "support", "pin")]
    assert pkg.task("screw_nut").hole_on == "moving"


def test_a_removal_path_into_the_mate_says_where_and_how_deep():
    # A block resting on a frame's floor, 5 mm under the frame's ledge, which overhangs it by 1 mm.
    floor = trimesh.creation.box(bounds=[(-0.05, -0.05, -0.01), (0.1, 0.05, 0.0)])
    ledge = trimesh.creation.box(bounds=[(-0.05, -0.05, 0.03), (0.021, 0.05, 0.04)])
    frame_mesh = trimesh.util.concatenate([floor, ledge])
    block, block_mesh = box_part("block", (0.02, -0.01, 0.0), (0.06, 0.01, 0.025))
    task, frames = place_task("place_block", "block", "frame", (0.0, 0.0, -1.0))
    pkg = package("ledge", [_mesh_part("frame", frame_mesh, fixed=True), block], [task], frames)
    with pytest.raises(BlockedTaskError) as info:
        precedence_graph(pkg, {"frame": frame_mesh, "block": block_mesh})
    err = info.value
    assert err.mate == "frame" and err.blockers == ["frame"]
    probe = err.mate_probe
    assert probe["contact_after"] == pytest.approx(0.005, abs=2e-4)  # 5 mm (plus the erosion of its top)
    assert probe["depth"] == pytest.approx(0.001, abs=1e-4)  # the ledge overhangs the block by 1 mm
    assert "removal path hits its own mating part 'frame' after 5.1" in str(err) and "1.00 mm deep" in str(err)
    assert "beyond the tolerance" not in str(err)
