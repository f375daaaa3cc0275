"""Scenarios: the truth drawn from the belief, deterministic in the seed, and the simulator built from it."""
import json
import math

import numpy as np
import pytest

from skills.contact import ContactParams
from skills.robot import load_robot
from skills.scenario import PerturbationRanges, Scenario, pair_key, planar_offset, sample_truth
from skills.sim.cell import compressor_cell
from skills.sim.truth import build_simulator
from skills.world import Pose

RANGES = PerturbationRanges(presentation_mm=3, presentation_deg=2, fixed_part_mm=1, fixed_part_deg=0.5,
                            grasp_slip_mm=0.5, mu_scale=0.3, stiffness_scale=0.2, ft_bias_n=0.5, ft_bias_nm=0.05)


@pytest.fixture(scope="module")
def world():
    return compressor_cell(with_pairs=False).world


def _poses(truth):
    return {p.name: p.pose.matrix() for p in truth.world.parts}


def test_the_same_seed_gives_the_same_truth_and_another_seed_another(world):
    a, b = (sample_truth(world, Scenario(seed=7, ranges=RANGES)) for _ in range(2))
    c = sample_truth(world, Scenario(seed=8, ranges=RANGES))
    assert a.model_dump() == b.model_dump()
    assert a.sampled != c.sampled
    json.dumps(a.sampled)  # campaign records store it as JSON


def test_no_ranges_and_no_offsets_is_the_belief_itself(world):
    truth = sample_truth(world, Scenario(seed=3))
    for p in world.parts:
        assert np.allclose(_poses(truth)[p.name], p.pose.matrix(), atol=1e-12)
    assert truth.ft_bias == [0.0] * 6 and truth.contact.stiffness_scale == 1.0
    assert all(v == [0.0, 0.0, 0.0] for v in truth.grasp_slip.values())


def test_draws_stay_in_their_ranges_and_move_only_what_they_name(world):
    fixed = {p.name for p in world.parts if p.fixed}
    for seed in range(20):
        truth = sample_truth(world, Scenario(seed=seed, ranges=PerturbationRanges(presentation_mm=3, presentation_deg=2)))
        for p in world.parts:
            T_off = np.linalg.inv(p.pose.matrix()) @ _poses(truth)[p.name]
            if p.name in fixed:
                assert np.allclose(T_off, np.eye(4), atol=1e-12)
                continue
            assert abs(T_off[2, 3]) < 1e-12 and np.max(np.abs(T_off[:2, 3])) <= 3e-3
            assert np.allclose(T_off[:3, 2], [0, 0, 1], atol=1e-12)  # turned about its own z only
            assert abs(math.atan2(T_off[1, 0], T_off[0, 0])) <= math.radians(2) + 1e-12
    spread = [sample_truth(world, Scenario(seed=s, ranges=RANGES)).sampled["parts"]["big_rotor"]["dx_m"] for s in range(20)]
    assert max(spread) > 1.5e-3 and min(spread) < -1.5e-3  # the whole range is used, not a point


def test_turning_on_one_range_does_not_change_the_other_draws(world):
    only = sample_truth(world, Scenario(seed=5, ranges=PerturbationRanges(ft_bias_n=0.5)))
    both = sample_truth(world, Scenario(seed=5, ranges=PerturbationRanges(ft_bias_n=0.5, presentation_mm=2)))
    assert only.ft_bias == both.ft_bias


def test_explicit_offsets_are_in_the_part_frame(world):
    off = Pose(xyz=[0.002, 0.0, 0.0], wxyz=[1.0, 0.0, 0.0, 0.0])
    truth = sample_truth(world, Scenario(offsets={"housing": off}))
    belief = world.part("housing").pose.matrix()
    assert np.allclose(_poses(truth)["housing"], belief @ off.matrix(), atol=1e-12)
    with pytest.raises(ValueError, match="casing"):
        sample_truth(world, Scenario(offsets={"casing": off}))


def test_contact_changes_scale_mu_per_material_pair_and_every_stiffness(world):
    truth = sample_truth(world, Scenario(seed=2, ranges=RANGES))
    nominal = ContactParams(stiffness=1e5, mu=0.2)
    params = truth.contact_params(nominal)
    materials = sorted({p.material for p in world.parts})
    assert len(truth.contact.mu_scale) == len(materials) * (len(materials) + 1) // 2
    for a in materials:
        for b in materials:
            factor = truth.contact.mu_scale[pair_key(a, b)]
            assert 0.7 <= factor <= 1.3
            assert params.resolve(a, b).mu == pytest.approx(0.2 * factor)
            assert params.resolve(a, b).stiffness == pytest.approx(1e5 * truth.contact.stiffness_scale)
    assert truth.contact.stiffness_scale != 1.0


def test_the_simulator_holds_the_truth_its_bias_and_its_slip(world):
    cell = compressor_cell(with_pairs=False)
    truth = sample_truth(cell.world, Scenario(seed=1, ranges=RANGES, offsets={
        "housing": Pose(xyz=[0.002, 0.0, 0.0], wxyz=[1.0, 0.0, 0.0, 0.0])}))
    sim = build_simulator(load_robot(), truth, cell.home_q, contact_params=ContactParams(stiffness=1e5))
    for name, T in _poses(truth).items():
        assert np.allclose(sim.part_pose[name], T)
        assert np.allclose(sim.contact.part_pose(name), T)
    sim.step(np.zeros(7))
    assert np.allclose(sim.ft, truth.ft_bias)  # nothing held: the reading is the bias
    # close on the small rotor's grasp frame: the part sits in the fingers off by the drawn slip
    grasp = next(f for f in cell.world.part("small_rotor").frames if f.role == "grasp")
    sim.part_pose["small_rotor"] = sim.T_world_tcp @ np.linalg.inv(grasp.pose.matrix() @ grasp.tcp_offset())
    sim.close_gripper()
    while sim.gripper.state != "closed":
        sim.step(np.zeros(7))
    assert sim.held == "small_rotor"
    T_tcp_part = np.linalg.inv(sim.T_world_tcp) @ sim.part_pose["small_rotor"]
    nominal = np.linalg.inv(grasp.pose.matrix() @ grasp.tcp_offset())
    slip = truth.grasp_slip["small_rotor"]
    assert np.allclose(T_tcp_part[:3, 3] - nominal[:3, 3], slip, atol=1e-12) and np.linalg.norm(slip) > 0


def test_planar_offset_is_a_turn_about_z():
    T = planar_offset(0.001, -0.002, math.pi / 2)
    assert np.allclose(T[:3, 3], [0.001, -0.002, 0]) and np.allclose(T[:3, 0], [0, 1, 0])


def test_the_cells_camera_draws_its_noise_from_the_scenario_seed(world):
    """A campaign's trials differ in their camera noise as in everything else (a camera seeded 0 in every trial
    put every trial's lid the same 0.094 mm off)."""
    from skills.executor.simulation import build_sim

    def first_view(seed):
        cs = build_sim(world, compressor_cell(with_pairs=False).home_q, scenario=Scenario(seed=seed))
        return cs.sim.camera.observe("lid")[:3, 3] - cs.truth.world.part("lid").pose.matrix()[:3, 3]

    a, b, c = first_view(1), first_view(1), first_view(2)
    assert np.array_equal(a, b) and not np.allclose(a, c)
    assert 0 < np.linalg.norm(a) < 5 * 2e-4 * 3 ** 0.5  # the camera's own noise, 0.2 mm per axis
