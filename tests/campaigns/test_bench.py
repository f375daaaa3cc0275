"""`arbench bench campaign` runs its three back ends on the same trials (figures are not judged: no timings)."""
from assembly_service.campaigns import bench


def test_the_bench_runs_every_backend_to_the_same_records():
    lines: list[str] = []
    out = bench.run(lines.append, trials=2)
    assert {"trials_per_s_serial", "trials_per_s_pool", "dask_overhead_ms_per_trial"} <= set(out)
    assert out["same_records_on_every_backend"] is True
    assert out["trials_per_s_serial"] > 0 and out["trials_per_s_pool"] > 0
    assert any("Dask LocalCluster" in line for line in lines)
