"""Stability after each step: which parts need holding, with the cell's gravity."""
from __future__ import annotations

from assembly_service.planning import default_cell, make_plan, precedence_graph
from tests.planning.builders import box_part, package, place_task


def _side_block():
    base, base_mesh = box_part("base", (-0.1, -0.1, -0.01), (0.1, 0.1, 0.0), fixed=True)
    plate, plate_mesh = box_part("plate", (-0.05, -0.05, 0.0), (0.0, 0.05, 0.01))
    block, block_mesh = box_part("block", (0.0, -0.01, 0.0), (0.02, 0.01, 0.01))  # against the plate's +x side
    t_plate, f_plate = place_task("place_plate", "plate", "base", (0.0, 0.0, -1.0))
    t_block, f_block = place_task("place_block", "block", "plate", (-1.0, 0.0, 0.0))
    pkg = package("side", [base, plate, block], [t_plate, t_block], f_plate + f_block)
    return pkg, {"base": base_mesh, "plate": plate_mesh, "block": block_mesh}


def test_a_part_on_a_wall_needs_holding_to_the_end():
    pkg, meshes = _side_block()
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes))
    s = plan.stability
    assert s.up == [0.0, 0.0, 1.0]
    assert [(p.part, p.held_by, p.seat_tilt_deg) for p in s.parts] == [("plate", "seat", 0.0),
                                                                     ("block", "nothing", 90.0)]
    assert [st.needs_holding for st in s.steps] == [[], ["block"]]
    assert s.needs_holding == ["block"] and all(st.unsupported == [] for st in s.steps)
    assert any("part 'block' needs holding from step 2 ('place_block') to the end" in w for w in plan.warnings)


def test_gravity_of_the_cell_decides_what_is_up():
    pkg, meshes = _side_block()
    cell = default_cell()
    cell.gravity = [-9.81, 0.0, 0.0]  # the cell lies on its side: +x is up
    plan = make_plan(pkg, meshes, precedence_graph(pkg, meshes), cell=cell)
    assert plan.stability.up == [1.0, 0.0, 0.0]
    assert {p.part: p.held_by for p in plan.stability.parts} == {"plate": "nothing", "block": "seat"}
    assert plan.stability.needs_holding == ["plate"]


def test_a_part_hanging_under_a_ceiling_is_held_until_a_later_part_traps_it():
    ceiling, ceiling_mesh = box_part("ceiling", (-0.1, -0.1, 0.03), (0.1, 0.1, 0.04), fixed=True)
    wall, wall_mesh = box_part("wall", (-0.1, -0.1, -0.05), (-0.05, 0.1, 0.03), fixed=True)
    tile, tile_mesh = box_part("tile", (-0.02, -0.02, 0.02), (0.02, 0.02, 0.03))  # pressed up against the ceiling
    prop, prop_mesh = box_part("prop", (-0.05, -0.01, 0.0), (0.0, 0.01, 0.02))  # against the wall, under the tile
    t_tile, f_tile = place_task("place_tile", "tile", "ceiling", (0.0, 0.0, 1.0))
    t_prop, f_prop = place_task("place_prop", "prop", "wall", (-1.0, 0.0, 0.0))
    pkg = package("ceiling", [ceiling, wall, tile, prop], [t_tile, t_prop], f_tile + f_prop)
    meshes = {"ceiling": ceiling_mesh, "wall": wall_mesh, "tile": tile_mesh, "prop": prop_mesh}
    g = precedence_graph(pkg, meshes)
    assert [(e.before, e.after, e.reason, e.blocking_part) for e in g.edges] == [
        ("place_tile", "place_prop", "blocking", "prop")]
    plan = make_plan(pkg, meshes, g)
    held = {p.part: (p.held_by, p.seat_tilt_deg, p.trapped_by, p.held_from, p.held_until) for p in plan.stability.parts}
    assert held == {"tile": ("nothing", 180.0, "prop", 0, 0), "prop": ("nothing", 90.0, None, 1, None)}
    assert [st.needs_holding for st in plan.stability.steps] == [["tile"], ["prop"]]
