"""The insertion trial against physics: the admittance law sets the speed, a hand error beyond the chamfer's
capture fails, and a trial is a pure function of its input."""
import pytest

from assembly_service.campaigns.insertion import START_GAP, chamfer, run_insertion
from assembly_service.campaigns.spec import Geometry, Perturbation, TrialInput
from skills.atomic.library import FORCE_GAINS

PIN = Geometry(name="pin", length_mm=30, diameter_mm=12, clearance_mm=0.1)


def _trial(force: float, seed: int = 1, hand_mm: float = 0.0, **kw) -> TrialInput:
    return TrialInput(index=0, kind="insertion", seed=seed, perturbation=Perturbation(**kw),
                      params={"geometry": PIN.model_dump(), "insertion_force": force, "dither_amplitude": 0.0,
                              "hand_error_mm": hand_mm, "timeout_s": 6.0})


@pytest.mark.parametrize("force", [-20.0, -40.0])
def test_the_peg_moves_in_at_the_admittance_speed(force):
    """v = K_f (F - F_des): with little drag in a 0.1 mm clearance the time to seat is the travel over K_f |F|."""
    record = run_insertion(_trial(force))
    task = record.tasks[0]
    assert record.success and task.status == "succeeded" and task.trace is None
    travel = START_GAP + PIN.length_mm / 1000  # the tip from 2 mm above the mouth to the bottom
    assert task.duration_s == pytest.approx(travel / (FORCE_GAINS[2] * abs(force)), rel=0.2)
    assert task.pose_error.angle_rad < 0.01 and task.pose_error.position_m < 0.0025


def test_a_hand_error_beyond_the_chamfer_fails_with_a_force_trace():
    c = chamfer(PIN) * 1000
    record = run_insertion(_trial(-30.0, hand_mm=6 * c))  # lateral error far beyond what the chamfer catches
    assert record.perturbation_size_mm > 2 * c
    assert not record.success and record.event is not None
    task = record.tasks[0]
    assert task.trace is not None and len(task.trace.t) == len(task.trace.fz) > 10 and task.trace.setpoint == -30.0


def test_a_trial_is_a_pure_function_of_its_input():
    a = run_insertion(_trial(-30.0, seed=5, hand_mm=0.3, mu_scale=0.3))
    b = run_insertion(_trial(-30.0, seed=5, hand_mm=0.3, mu_scale=0.3))
    c = run_insertion(_trial(-30.0, seed=6, hand_mm=0.3, mu_scale=0.3))
    assert a.model_dump() == b.model_dump()
    assert a.sampled != c.sampled and 0.7 <= a.sampled["mu_factor"] <= 1.3
