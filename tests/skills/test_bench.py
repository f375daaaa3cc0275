"""`arbench bench control` runs its real paths and prints the keys other tools read (timings are not judged)."""
import pytest

from skills import bench
from skills.sim.cell import compressor_cell

from ..conftest import strict

DOCUMENTED = ("cylinder_insert_step_us", "baseline_step_us")


def test_control_bench_returns_the_documented_keys(monkeypatch):
    monkeypatch.setattr(bench, "STEPS", 150)      # short runs: the figures' shape is checked, not their values
    monkeypatch.setattr(bench, "RTF_SECONDS", 0.2)
    lines: list[str] = []
    out = bench.run(lines.append)
    for key in DOCUMENTED:
        assert set(out[key]) >= {"median", "p99"} and 0 < out[key]["median"] <= out[key]["p99"]
    assert out["realtime_factor"] > 0 and out["realtime_factor_python_contact"] > 0
    assert out["contact_query_us"]["median"] > 0
    assert set(out["qp_solve_us"]) >= {"daqp", "casadi_conic_qpoases"}
    assert any("pure-Python contact" in line for line in lines)
    assert out["travel_mm"]["baseline"] >= bench.MIN_TRAVEL * 1e3
    if strict():  # CI: the figures must come from the compiled contact kernel
        assert out["contact_kernel"] == "compiled"


def test_the_baseline_solves_the_same_qp_and_moves_the_part_as_far():
    """The casadi/qpOASES loop is timed as a like-for-like baseline only if it commands what DAQP does."""
    cell = compressor_cell()
    steps = 120
    _, _, ours = bench._measure(cell, "daqp", steps)
    _, _, base = bench._measure(cell, bench.BASELINE, steps)
    assert ours > bench.MIN_TRAVEL
    assert base == pytest.approx(ours, rel=1e-6)


def test_a_run_that_does_not_move_the_part_is_refused(monkeypatch):
    monkeypatch.setattr(bench, "MIN_TRAVEL", 1.0)  # 1 m in 20 steps: no insertion does that
    with pytest.raises(RuntimeError, match="moved the part"):
        bench._measure(compressor_cell(), "daqp", 20)
