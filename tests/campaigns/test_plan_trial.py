"""The plan trial runs the plan's machines through the executor under a scenario draw, and records them."""
import pytest

from assembly_service.campaigns.robustness import capture_spec, figures, robustness_spec
from assembly_service.campaigns.spec import Perturbation, TrialInput
from assembly_service.campaigns.trials import run_trial


def _lid(seed: int, **ranges) -> TrialInput:
    return TrialInput(index=0, kind="plan", seed=seed, perturbation=Perturbation(**ranges),
                      params={"assembly": "compressor", "tasks": ["place_lid"]})


@pytest.fixture(scope="module")
def lid_record():
    return run_trial(_lid(4, presentation_mm=1.0, presentation_deg=1.0, mu_scale=0.3))


def test_the_lid_is_placed_under_a_presentation_error(lid_record):
    assert lid_record.success and lid_record.event is None
    [task] = lid_record.tasks
    assert task.task == "place_lid" and task.status == "succeeded" and task.attempts[0].ok
    assert task.pose_error.position_m < 2e-3 and task.peak_force_n > 5.0  # it was set down on the housing
    assert task.verified == (task.pose_error.position_m <= 5e-5 and task.pose_error.angle_rad <= 1.7453e-3)
    lid = lid_record.sampled["parts"]["lid"]
    # the size is the lateral presentation error of the parts the trial moved: here the lid's
    assert lid_record.perturbation_size_mm == pytest.approx((lid["dx_m"] ** 2 + lid["dy_m"] ** 2) ** 0.5 * 1000)
    assert 0 < lid_record.perturbation_size_mm <= 2 ** 0.5


def test_a_plan_trial_is_a_pure_function_of_its_input(lid_record):
    again = run_trial(_lid(4, presentation_mm=1.0, presentation_deg=1.0, mu_scale=0.3))
    assert again.model_dump() == lid_record.model_dump()


def test_robustness_specs_and_figures(lid_record):
    spec = robustness_spec("compressor", 3, Perturbation(presentation_mm=1, mu_scale=0.3), seed=2)
    assert [t.params for t in spec.expand()] == [{"assembly": "compressor"}] * 3
    sweep = capture_spec("compressor", 2, Perturbation(presentation_mm=1), seed=2)
    assert [t.params["presentation_mm"] for t in sweep.expand()] == [0, 1, 2, 3, 4] * 2
    failed = lid_record.model_copy(update={"success": False, "event": "insertion_failed"})
    doc = figures([lid_record, failed], Perturbation(presentation_mm=1, mu_scale=0.3))
    assert (doc["runs"], doc["successes"], doc["success_rate"]) == (2, 1, 0.5)
    assert doc["by_event"] == {"insertion_failed": 1} and doc["perturbation"]["mu_scale"] == 0.3
    assert 0 < doc["wilson95_low"] < 0.5
    # verification counts the succeeded runs whose parts all ended within tolerance; the pose errors, every
    # succeeded task (the failed copy kept its task)
    assert doc["verified"]["runs"] == 1 and doc["verified"]["verified"] == int(lid_record.tasks[0].verified)
    lid = doc["pose_error_mm"]["place_lid"]
    assert lid["n"] == 2 and lid["max"] == pytest.approx(lid_record.tasks[0].pose_error.position_m * 1000, abs=1e-4)


def test_the_little_rotor_goes_in_under_the_draw_that_jammed_it():
    """Robustness trial 0 at 1 mm / 1 deg / mu +-30 %: the rotor 0.59 mm off on its shelf, steel on aluminium mu x0.74.
    The camera's 0.2 mm height noise once reached the belief of where the rotor sat in the fingers: seated in truth,
    it looked 0.2 mm short of its seat (tolerance 0.05 mm), so `jammed` fired on the dither torque at the bottom."""
    rec = run_trial(TrialInput(index=0, kind="plan", seed=2968811710,
                               perturbation=Perturbation(presentation_mm=1.0, presentation_deg=1.0, mu_scale=0.3),
                               params={"assembly": "compressor", "tasks": ["insert_littlerotor"]}))
    [task] = rec.tasks
    assert rec.sampled["parts"]["small_rotor"]["dy_m"] == pytest.approx(-5.85e-4, abs=1e-6)  # the failing draw
    assert task.status == "succeeded" and [a.ok for a in task.attempts] == [True]  # first attempt, no recovery
    assert task.pose_error.position_m < 1e-4  # at its CAD seat, to the contact's compliance


def test_the_nominal_lid_is_placed_where_the_arm_was_sent():
    """A Place has no chamfer to centre it (2 mm clearance over the rotor tops): the lid lands where the stand-off move
    left it. That move once ended at its generic 0.5 mm 'reached' tolerance, and the lid lay 0.5 mm off."""
    rec = run_trial(TrialInput(index=0, kind="plan", seed=0, perturbation=Perturbation(),
                               params={"assembly": "compressor", "tasks": ["place_lid"], "localise": False}))
    [task] = rec.tasks
    assert task.status == "succeeded" and task.pose_error.position_m < 1.5e-4
