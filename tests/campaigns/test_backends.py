"""Every back end runs the same trials to the same records: serial, the local process pool, and Dask
distributed (a LocalCluster on 127.0.0.1 that the test starts and stops)."""
from concurrent.futures import ProcessPoolExecutor

import pytest

from assembly_service.campaigns.backends import SerialExecutor, open_executor
from assembly_service.campaigns.results import read
from assembly_service.campaigns.runner import run_campaign

from .conftest import small_spec

SPEC = small_spec("backends")


def _dump(records):
    return [r.model_dump(mode="json") for r in records]


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    with open_executor(workers=1) as (executor, slots):
        assert isinstance(executor, SerialExecutor) and slots == 1
        return run_campaign(SPEC, tmp_path_factory.mktemp("serial") / "r.jsonl", executor, slots, progress=False)


def test_serial_trials_seat(serial):
    assert [r.index for r in serial] == [0, 1, 2, 3]
    assert all(r.success for r in serial), [r.event for r in serial]
    assert len({r.tasks[0].duration_s for r in serial}) == 4  # each trial drew its own perturbations


def test_process_pool_gives_the_serial_records(serial, tmp_path):
    out = tmp_path / "r.jsonl"
    with open_executor(workers=2) as (executor, slots):
        assert isinstance(executor, ProcessPoolExecutor) and slots == 2
        pooled = run_campaign(SPEC, out, executor, slots, progress=False)
    assert _dump(pooled) == _dump(serial)
    head, streamed = read(out)
    assert head["digest"] == SPEC.digest() and sorted(r.index for r in streamed) == [0, 1, 2, 3]


def test_dask_local_cluster_gives_the_serial_records(serial, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  scheduler_port=0, dashboard_address=None, silence_logs=40) as cluster:
        with open_executor(scheduler=cluster.scheduler_address) as (executor, slots):
            assert slots == 2
            records = run_campaign(SPEC, tmp_path / "r.jsonl", executor, slots, progress=False)
    assert _dump(records) == _dump(serial)
