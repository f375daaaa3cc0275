"""`arbench bench control` runs its real paths and prints the keys other tools read (timings are not judged)."""
from skills import bench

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
    if strict():  # CI: the figures must come from the compiled contact kernel
        assert out["contact_kernel"] == "compiled"
