"""The robot only knows what it could know: skills resolve goals against the belief, never the truth.

Statically: the skill modules touch the simulator only through its sensors and commands, and import
nothing that holds the truth. Behaviourally: perturbing the truth moves no goal; localising with the
camera moves it to the truth within the camera's noise.
"""
import ast
from pathlib import Path

import numpy as np
import pytest

from skills.atomic.spec import FrameRef
from skills.scenario import Scenario
from skills.sim.cell import compressor_cell, make_cell_sim
from skills.world import Pose

ROOT = Path(__file__).resolve().parents[2]
# what a skill may use of the simulator: encoders, F/T, gripper (its state and its own reports), the
# camera, the clock and config, the shared kinematic model, and the commands
SENSORS_AND_COMMANDS = {"q", "ft", "gripper", "gripper_signals", "camera", "cfg", "t", "robot", "step",
                        "close_gripper", "open_gripper"}
TRUTH_MODULES = ("skills.scenario", "skills.sim.truth", "skills.contact", "skills.sim.cell")
SKILL_FILES = ["skills/atomic/runner.py", "skills/atomic/library.py", "skills/atomic/spec.py",
               "skills/atomic/belief.py", "skills/atomic/sequence.py"]


def _skill_files() -> list[Path]:
    composed = sorted((ROOT / "skills" / "composed").rglob("*.py"))  # the composed skills, once they exist
    return [ROOT / f for f in SKILL_FILES] + composed


def sim_reads(source: str) -> set[str]:
    """Attributes read off anything called `sim` (a name or an attribute)."""
    found = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Attribute):
            v = node.value
            if (isinstance(v, ast.Name) and v.id == "sim") or (isinstance(v, ast.Attribute) and v.attr == "sim"):
                found.add(node.attr)
    return found


def truth_imports(source: str) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(source)):
        names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                 else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
        found.update(n for n in names if n.startswith(TRUTH_MODULES))
    return found


@pytest.mark.parametrize("path", _skill_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_skills_reach_the_simulator_only_through_sensors(path):
    src = path.read_text()
    assert sim_reads(src) <= SENSORS_AND_COMMANDS, f"{path.name} reads {sorted(sim_reads(src) - SENSORS_AND_COMMANDS)}"
    assert not truth_imports(src), f"{path.name} imports {sorted(truth_imports(src))}"


def test_the_checker_sees_a_read_of_the_truth():
    probe = "def f(self, sim):\n    a = self.sim.part_pose['x']\n    b = sim.world.parts\n    c = sim.q\n"
    assert sim_reads(probe) == {"part_pose", "world", "q"}
    assert truth_imports("from skills.sim.truth import build_simulator\nimport skills.contact.model\n") == {
        "skills.sim.truth", "skills.contact.model"}


@pytest.fixture(scope="module")
def cell():
    return compressor_cell()


HOLE = "housing_big_bore"


def _hole_goal(cs):
    return cs.runner.goal_matrix(FrameRef(frame=HOLE), None)


def test_a_perturbed_truth_moves_no_goal_and_the_camera_finds_it(cell):
    nominal = make_cell_sim(cell)
    off = Pose(xyz=[0.003, -0.002, 0.0], wxyz=[1.0, 0.0, 0.0, 0.0])
    moved = make_cell_sim(cell, scenario=Scenario(offsets={"housing": off, "big_rotor": off}))
    assert np.linalg.norm(moved.sim.part_pose["housing"][:3, 3] - nominal.sim.part_pose["housing"][:3, 3]) > 3e-3
    assert np.allclose(_hole_goal(moved), _hole_goal(nominal), atol=1e-12)  # the goal follows the belief
    for cs in (nominal, moved):  # a grasp goal too
        cs.goal = cs.runner.goal_matrix(FrameRef(frame="big_rotor_grasp"), None)
    assert np.allclose(moved.goal, nominal.goal, atol=1e-12)
    estimate = moved.runner.locate("housing")
    truth = moved.sim.part_pose["housing"]
    noise = moved.sim.cfg.camera.position_noise
    assert np.linalg.norm(estimate[:3, 3] - truth[:3, 3]) < 5 * noise * np.sqrt(3)
    shift = _hole_goal(moved)[:3, 3] - _hole_goal(nominal)[:3, 3]
    assert np.linalg.norm(shift - truth[:3, :3] @ [0.003, -0.002, 0.0]) < 1e-3  # 3.6 mm moved, to camera noise


def test_locating_a_part_on_its_support_takes_only_its_in_plane_pose(cell):
    """A rotor standing on its shelf can be off in x, y and its turn about z, never in height or tilt: the camera's
    height and tilt noise (0.2 mm, 2 mrad) must not reach the belief, or the seat depth is misjudged by more than
    the 0.05 mm seat tolerance and the part is tilted towards Whitney's wedging angle c/mu (0.0016/mu)."""
    cs = make_cell_sim(cell)
    before = cs.runner.belief.part_pose["small_rotor"].copy()
    tilt = np.array([[1, 0, 0], [0, np.cos(0.005), -np.sin(0.005)], [0, np.sin(0.005), np.cos(0.005)]])
    yaw = np.array([[np.cos(0.01), -np.sin(0.01), 0], [np.sin(0.01), np.cos(0.01), 0], [0, 0, 1]])
    offset = np.eye(4)
    offset[:3, :3] = tilt @ yaw
    offset[:3, 3] = [4e-4, -3e-4, 5e-4]  # 0.5 mm high
    cs.runner.belief.locate("small_rotor", before @ offset)
    after = np.linalg.inv(before) @ cs.runner.belief.part_pose["small_rotor"]
    assert np.allclose(after[:3, 3], [4e-4, -3e-4, 0.0], atol=1e-12)  # in plane, at its believed height
    assert after[2, 2] == pytest.approx(1.0, abs=1e-12)  # upright
    assert np.arctan2(after[1, 0], after[0, 0]) == pytest.approx(0.01, abs=2e-4)  # the turn about z is taken
