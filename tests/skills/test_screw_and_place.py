"""screw_insert (thread search, turn-in, cross-thread) and the place_lid chain (guarded placement)."""
import math

import numpy as np
import pytest

from skills.atomic import library as L
from skills.atomic.sequence import grasp_specs, run_chain
from skills.sim.cell import CAP, compressor_cell, make_cell_sim, screw_cell
from skills.scenario import Scenario
from skills.world import Pose


KW = {"max_axis_offset": 0.005}  # the cap's 3 mm thread chamfers let it walk 3.5 mm while shallow


def _turn(angle: float) -> Pose:
    return Pose(xyz=[0, 0, 0], wxyz=[math.cos(angle / 2), 0, 0, math.sin(angle / 2)])


def _screw_run(tmp_path_factory, grasp_tilt: float):
    cell = screw_cell(tmp_path_factory.mktemp("screw"))
    # the bolt stands tilted on the shelf, which the robot does not know: it is grasped tilted
    tilt = Pose(xyz=[0, 0, 0], wxyz=[math.cos(grasp_tilt / 2), math.sin(grasp_tilt / 2), 0, 0])
    cs = make_cell_sim(cell, scenario=Scenario(offsets={"bolt": tilt}))
    chain = run_chain(cs.runner, grasp_specs(cell.world, "bolt_grasp") + [
        L.move_cartesian("block_hole", L.above(0.01), frame="bolt_tip", symmetric=True, name="prehole")])
    assert chain[-1].ok
    # the wrist turns less than a revolution: wind joint 7 back first (a hex head grasps at any angle)
    chain += run_chain(cs.runner, [L.move_cartesian("@start", _turn(-2.2 - cs.sim.q[6]), frame="bolt_tip",
                                                    angular_speed=1.0, name="wind_wrist")])
    # the hole's thread start lies 0.1 turn back from the screw's start (a reverse turn must find it)
    thread = cs.contact.pairs[0]
    T_hole = cs.sim.part_pose["block"] @ cell.world.frame_owner("block_hole")[1].matrix()
    T_tip = cs.sim.part_pose["bolt"] @ cell.world.frame_owner("bolt_tip")[1].matrix()
    T = np.linalg.inv(T_hole) @ T_tip
    thread.thread_start = 2 * math.pi * (-math.atan2(T[1, 0], T[0, 0]) / (2 * math.pi) - 0.1)
    thread.reset()
    chain += run_chain(cs.runner, [L.guarded_cartesian(frame="bolt_tip", force_threshold=3.0, max_travel=0.02)])
    assert chain[-1].ok, chain[-1]
    res = cs.runner.run(L.screw_insert("bolt_tip", "block_hole", CAP["pitch"], CAP["engagement"], **KW))
    return cs, thread, res


def test_screw_insert_finds_the_thread_start_and_turns_in(tmp_path_factory):
    cs, thread, res = _screw_run(tmp_path_factory, 0.0)
    assert (res.event, res.outcome) == ("engaged", "success")
    assert thread.engaged and not thread.cross_threaded
    wz = res.column("wz")
    assert wz.min() < -1.9 and wz.max() > 1.9           # a reverse turn, then the turn in
    depth = res.column("depth")
    i_rev = int(np.argmax(wz > 1.0))                    # first forward-turning step
    assert depth[i_rev] - depth[0] > 0.3 * CAP["pitch"]  # the engagement drop happened during the search
    assert cs.sim.violations() == []


def test_screw_insert_reports_cross_thread_on_a_tilted_grasp(tmp_path_factory):
    cs, thread, res = _screw_run(tmp_path_factory, math.radians(5.0))
    assert (res.event, res.outcome) == ("cross_thread", "failure")
    assert thread.cross_threaded
    assert abs(res.column("tz")).max() > 0.4


@pytest.fixture(scope="module")
def lid_run():
    cell = compressor_cell()
    cs = make_cell_sim(cell)
    place = cell.places["place_lid"]
    chain = run_chain(cs.runner, grasp_specs(cell.world, place.grasp_frame) + [
        L.move_cartesian(place.seat_frame, L.above(0.02), frame=place.task_frame, name="preplace"),
        L.guarded_cartesian(frame=place.task_frame, max_travel=0.04, name="place")])
    return cs, place, chain


def test_place_lid_contacts_the_housing_with_a_guarded_move(lid_run):
    cs, place, chain = lid_run
    assert [(r.skill, r.event) for r in chain][-2:] == [("preplace", "reached"), ("place", "contact")]
    lid_bottom = cs.sim.part_pose["lid"] @ cs.sim.world.frame_owner(place.task_frame)[1].matrix()
    seat = cs.sim.part_pose["housing"] @ cs.sim.world.frame_owner(place.seat_frame)[1].matrix()
    assert abs(lid_bottom[2, 3] - seat[2, 3]) < 5e-4   # seated on the housing's top face
    assert np.linalg.norm(lid_bottom[:2, 3] - seat[:2, 3]) < 1e-3
    assert np.linalg.norm(cs.sim.wrench_world[:3]) > 10.0    # the event fired at the paper's 10 N
    assert np.linalg.norm(chain[-1].log[-1, 8:11]) < 10.0    # ... on the first step beyond it
    assert cs.sim.violations() == []
