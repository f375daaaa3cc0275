"""The belt_drive through the executor: through-insertions seat at their travel, holes on the moving part."""
from __future__ import annotations

import numpy as np
import pytest

from skills.executor.simulation import mate_pair


def test_through_shaft_is_bound_to_its_travel_not_its_engagement(belt_drive_planned):
    pkg, plan, world, _ = belt_drive_planned
    entry = next(e for e in plan.entries if e.task == "insert_shaft")
    prm = pkg.task("insert_shaft").parameters
    assert (prm.insertion_length, prm.travel) == (0.03, 0.065)  # the sample's through-shaft
    insert = entry.composed_skill.atomic("insert")
    # the insertion succeeds within its tolerance of the travel, never at the 30 mm engagement
    depth = next(m for m in insert.monitors if m.event == "inserted")
    # (seated: the task frame, the chamfer above the tip, at the travel below the mouth)
    assert np.isclose(insert.parameters["seat_depth"], 0.065 - prm.peg_chamfer)
    assert insert.parameters["seat_depth"] > prm.insertion_length + 0.02
    # the assembled pose has the shaft's tip face exactly the travel below the bearing's mouth
    assert np.isclose(-entry.application_parameters.assembled_pose.xyz[2] + prm.peg_chamfer, prm.travel)
    mate = next(m for m in world.mates if m.name == "insert_shaft")
    assert mate.depth == 0.065 and mate_pair(mate).hole_depth == 0.065
    assert depth.frame == entry.application_parameters.task_frame


def test_hole_on_the_moving_part_swaps_the_pair(belt_drive_planned):
    _, _, world, _ = belt_drive_planned
    pulley = next(m for m in world.mates if m.name == "insert_drive_pulley")
    pair = mate_pair(pulley)
    assert pulley.hole_on == "moving"
    assert (pair.peg_part, pair.hole_part) == ("shaft", "drive_pulley")
    assert (pair.peg_frame, pair.hole_frame) == (pulley.fixed_frame, pulley.moving_frame)
    fixed = mate_pair(next(m for m in world.mates if m.name == "insert_shaft"))
    assert (fixed.peg_part, fixed.hole_part) == ("shaft", "bearing")


def test_arbench_plan_picks_up_the_cell_beside_the_sample(tmp_path):
    from assembly_service.cli.plan import ClientError, cell_request
    from assembly_service.planning import CellConfig
    from tests.execution.conftest import BELT_DRIVE, PACKAGE

    cell = CellConfig.model_validate(cell_request(BELT_DRIVE / "package", None)["cell"])
    assert cell.name == "belt_drive_cell"
    assert cell_request(PACKAGE, None) == {}  # the compressor has none: the planner's default cell
    (tmp_path / "bad.yaml").write_text("- not a cell\n")
    with pytest.raises(ClientError, match="bad.yaml"):
        cell_request(PACKAGE, tmp_path / "bad.yaml")


def test_the_belt_drive_cell_presents_every_loose_part(belt_drive_planned):
    pkg, plan, _, _ = belt_drive_planned
    loose = {p.name for p in pkg.parts if not p.fixed}
    assert {p.part for p in plan.cell.presentations} == loose
    assert plan.cell.fallback_presentation is None


def test_the_pin_goes_through_its_panel_and_the_spacer_onto_the_pin(belt_drive_planned):
    """Executed: a through-insertion seated at its travel (the idler pin, 45 mm through a 10 mm panel) and a hole
    on the moving part (the spacer slides onto the pin), each at its CAD pose with the axial force at the seat."""
    from assembly_service.execution.tasks import HOME_Q
    from skills.executor import Executor

    pkg, _, world, tasks = belt_drive_planned
    run = [t for t in tasks if t.task in ("place_panel_right", "insert_idler_pin", "insert_idler_spacer")]
    ex = Executor(world, run, HOME_Q, seed=0, max_attempts=1)
    panel, pin, spacer = ex.run()
    assert [o.status for o in (panel, pin, spacer)] == ["succeeded"] * 3
    for o in (pin, spacer):
        assert o.pose_error["position_m"] < 5e-4 and o.pose_error["angle_rad"] < 0.01
        assert abs(o.final_axial_force_n) > 0.9 * abs(o.setpoint_n)  # pushed onto its seat at the setpoint
    # 35 mm further than the engagement: bound to the engagement, the pin would have stopped 35 mm out
    prm = pkg.task("insert_idler_pin").parameters
    assert prm.travel - prm.insertion_length > 0.03
