"""A campaign killed mid-run resumes from its results file: no finished trial lost, none run twice."""
import os
import signal
import subprocess
import sys
import time

from assembly_service.cli import main
from assembly_service.campaigns.results import read

from .conftest import small_spec

RUN = "import sys; from assembly_service.cli import main; sys.exit(main())"


def _trial_lines(path):
    return path.read_bytes().split(b"\n")[1:-1] if path.exists() else []


def test_a_killed_campaign_resumes_without_loss_or_repeat(tmp_path):
    spec = small_spec("resume", trials=4)  # 8 trials
    spec_file = tmp_path / "spec.json"
    spec_file.write_text(spec.model_dump_json())
    out = tmp_path / "r.jsonl"
    proc = subprocess.Popen([sys.executable, "-c", RUN, "campaign", "run", str(spec_file), "-o", str(out),
                             "--workers", "1", "--no-progress"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    try:
        while len(_trial_lines(out)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    before = _trial_lines(out)
    assert 2 <= len(before) < 8, proc.stderr.read().decode()
    assert main(["campaign", "run", str(spec_file), "-o", str(out), "--workers", "1", "--no-progress"]) == 0
    after = _trial_lines(out)
    assert after[:len(before)] == before  # the finished trials are kept as they were
    _, records = read(out)
    assert sorted(r.index for r in records) == list(range(8))  # each trial exactly once
    assert len(after) == 8
    # and a third run finds nothing left to do
    assert main(["campaign", "run", str(spec_file), "-o", str(out), "--workers", "1", "--no-progress"]) == 0
    assert _trial_lines(out) == after
