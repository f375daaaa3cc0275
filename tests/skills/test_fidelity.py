"""Issue 9's fidelity targets through the full robot: seated means seated, jams and tips are caught within a
second, drag follows μ × the wall's normal force, unstable gains are refused or rescaled, a presentation error
leads to the event the run raises. Each `arbench bench fidelity` key is checked here (no timing)."""
import numpy as np
import pytest

from skills import fidelity as F
from skills.atomic.sequence import grasp_specs, insert_specs, run_chain
from skills.sim.cell import TABLE_II, compressor_cell, make_cell_sim
from skills.sim.grasp import GraspModel


@pytest.fixture(scope="module")
def cell():
    return compressor_cell()


@pytest.fixture(scope="module", params=F.ROTORS)
def seated(request, cell):
    return F.seat(cell, request.param)


def test_inserted_means_seated_at_the_cad_pose(seated):
    assert seated["event"] == "inserted"
    assert seated["position_error_mm"] <= 0.05      # the part against the housing, at the CAD assembled pose
    assert seated["angle_error_deg"] <= 0.1
    assert seated["force_error_pct"] <= 10.0         # the axial force held in band through the seating hold


def test_a_seat_the_part_cannot_reach_is_not_inserted(cell):
    """Asked for a seat 0.3 mm deeper than the CAD's, the rotor bottoms out and is never `inserted`."""
    task = cell.insert_for("small_rotor")
    cs = make_cell_sim(cell)
    tab = TABLE_II["small_rotor"]
    res = run_chain(cs.runner, grasp_specs(cell.world, task.grasp_frame) + insert_specs(
        task.task_frame, task.hole_frame, task.seat_depth + 3e-4, tab["insertion_force"], tab["dither_amplitude"],
        timeout=16.0))
    assert res[-1].skill == "cylinder_insert" and res[-1].event != "inserted" and not res[-1].ok


def test_the_drag_is_mu_times_the_wall_normal_force(cell):
    """Pressed against the wall, the rotor drags μ times the wall's normal force (Coulomb), for small and large μ."""
    out = F.drag_over_mu_wall(cell, (0.05, 0.4), seconds=2.0)
    assert all(0.95 <= r <= 1.05 for r, _ in out), out
    assert out[1][1] > 6 * out[0][1]  # the drag itself scales with μ (8x here), not a constant


@pytest.fixture(scope="module")
def tips(cell):
    return {k: F.tip_detect(cell, rotational_stiffness=k) for k in ("grasp", 0.0)}


def test_the_hole_2mm_off_is_caught_within_a_second(tips):
    """The rotor lands on the housing's top face. Held by the grasp's stiffness (the default) it cannot
    advance and jams; turning freely (K_θ = 0) it tips, and the event says so. Each within 1 s of first contact."""
    assert (tips["grasp"]["skill"], tips["grasp"]["event"]) == ("cylinder_insert", "jammed")
    assert (tips[0.0]["skill"], tips[0.0]["event"]) == ("cylinder_insert", "tipped")
    assert all(t["seconds"] <= 1.0 for t in tips.values())


def test_unstable_gains_are_refused_naming_the_values_or_rescaled_without_exploding(cell):
    out = F.unstable_gains(cell, seconds=0.6)
    msg = out["refuse"]["message"]
    assert out["refuse"]["refused"] and "K = 0.0005" in msg and "k = 1e+07" in msg and "dt = 0.002" in msg
    r = out["rescale"]
    assert r["adjustments"] and r["adjustments"][0]["kind"] == "gains_rescaled"
    assert r["adjustments"][0]["bound"] == pytest.approx(10.0) and r["adjustments"][0]["scale"] == pytest.approx(0.05)
    assert r["finite"] and r["peak_force_n"] < 150.0
    assert out["unchecked"]["peak_force_n"] > 3 * r["peak_force_n"]  # the same run unchecked does go unstable
    assert F.unstable_gains_handled(out)


def test_a_3mm_presentation_error_ends_in_an_event_read_from_the_run(cell):
    out = F.presentation_event(cell)
    assert out["skill"] == "cylinder_insert" and out["outcome"] == "failure"
    assert out["event"] in {"jammed", "tipped", "stalled"}


def test_the_grasp_model_follows_from_the_gripper_parameters():
    g = GraspModel(grip_force=300.0, finger_friction=0.25, finger_span=0.05, pad_stiffness=1.2e6)
    assert g.rotational_stiffness == pytest.approx(1.2e6 * 0.05 ** 2 / 6)   # two pads, k·span²/12 each
    assert g.slip_torque == pytest.approx(0.25 * 300.0 * 0.05 / 2)          # 2 pads · μF at span/4


class OversizeStub:
    def __init__(self, depth_mm, **kw):
        self.depth_mm, self.kw = depth_mm, kw


def test_an_oversize_peg_stops_within_a_millimetre_at_the_cell_stiffness():
    """oversize_depth_mm: the contact layer's push at the stiffness the cell gives the rotor on the housing."""
    run = F.push_oversize_peg(oversize=1e-5, force=-33.5, seconds=5.0, stiffness=F.ROTOR_SEAT_STIFFNESS)
    assert run.depth_mm <= 1.0 and run.final_speed < 1e-4


def test_the_bench_reports_every_documented_key(cell, seated, tips, monkeypatch):
    """`run` wires the measurements above into the documented keys (each measured for real in this module)."""
    gains = F.unstable_gains(cell, seconds=0.3)
    monkeypatch.setattr(F, "seat", lambda cell, part: seated)
    monkeypatch.setattr(F, "drag_over_mu_wall", lambda cell, mus: [(1.0, 9.0)] * len(mus))
    monkeypatch.setattr(F, "tilted_grasp_drag", lambda cell: -9.0)
    monkeypatch.setattr(F, "tip_detect", lambda cell: tips["grasp"])
    monkeypatch.setattr(F, "unstable_gains", lambda cell: gains)
    monkeypatch.setattr(F, "presentation_event", lambda cell: {"skill": "cylinder_insert", "event": "jammed",
                                                               "outcome": "failure"})
    monkeypatch.setattr(F, "push_oversize_peg", lambda **kw: OversizeStub(depth_mm=0.2, **kw))
    out = F.run(lambda line: None)
    assert out["oversize_depth_mm"] == 0.2
    assert out["seat_position_error_mm"] == pytest.approx(seated["position_error_mm"], abs=1e-4)
    assert out["seat_angle_error_deg"] == pytest.approx(seated["angle_error_deg"], abs=1e-4)
    assert out["seat_force_error_pct"] == pytest.approx(seated["force_error_pct"], abs=1e-4)
    assert out["drag_over_mu_wall"] == [1.0] * len(F.MUS) and out["drag_over_mu_wall_mu"] == list(F.MUS)
    assert out["tip_detect_s"] == pytest.approx(tips["grasp"]["seconds"], abs=1e-3)
    assert out["unstable_gains_handled"] is True
    assert out["presentation_3mm_event"] == "jammed"
    assert out["paper4_drag_n"] == 10.0 and out["tilted_grasp_drag_n"] == -9.0


def test_the_seat_is_the_cad_assembled_pose(cell):
    """The seat the skills and the scoring use, from the world's mates, against the package's own placements."""
    import json

    from skills.sim.cell import REPO_ROOT
    from skills.world import pose_matrix

    doc = json.loads((REPO_ROOT / "cad_samples" / "compressor" / "package" / "assembly.json").read_text())
    placed = {p["name"]: pose_matrix(p["placement"]["xyz"], p["placement"]["wxyz"]) for p in doc["parts"]}
    for part in F.ROTORS:
        task = cell.insert_for(part)
        cad = np.linalg.inv(placed[task.hole_part]) @ placed[part]
        mine = task.seated_pose(cell.world)
        assert np.allclose(mine[:3, 3], cad[:3, 3], atol=1e-9)
        assert np.allclose(mine[:3, 2], cad[:3, 2], atol=1e-9)   # the axis (the turn about it is free)
        assert task.seat_depth == pytest.approx(0.191, abs=1e-9)
