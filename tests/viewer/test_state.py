"""The view folded from a real execution's records: what the panels and the scene are told."""
from __future__ import annotations

import math

import numpy as np

from skills.viewer.panels import plot_data, plan_markdown, state_machine_markdown, y_range
from skills.viewer.state import PLOT_WINDOW_S, Timeline, fold


def samples(records):
    return [r for r in records if r["kind"] == "sample"]


def test_the_fold_ends_where_the_run_ended(plan, records):
    state = fold(plan, records)
    last = samples(records)[-1]
    assert state.status == "succeeded" and state.finished
    assert state.q == last["q"] and state.parts == last["parts"]
    assert state.tasks["insert_littlerotor"].status == "succeeded"
    assert state.tasks["insert_littlerotor"].attempts == 1
    # the plot keeps only the last seconds
    assert state.history[-1][0] - state.history[0][0] <= PLOT_WINDOW_S + 1e-9
    assert len(state.history) < len(samples(records))


def test_the_timeline_gives_the_robot_where_it_was_at_each_time(plan, records):
    timeline = Timeline(plan, records)
    s = samples(records)
    early, late = s[len(s) // 4], s[3 * len(s) // 4]
    assert timeline.at(early["t"]).q == early["q"]
    assert timeline.at(late["t"]).q == late["q"]
    assert not np.allclose(early["q"], late["q"])
    assert timeline.at(early["t"]).state == early["state"] != late["state"]
    assert timeline.start == 0.0 and math.isclose(timeline.end, records[-1].get("t", s[-1]["t"]), abs_tol=0.03)


def test_the_active_state_is_highlighted_and_changes(plan, records):
    timeline = Timeline(plan, records)
    s = samples(records)
    first, last = timeline.at(s[0]["t"]), timeline.at(s[-1]["t"])
    inserting = timeline.at(next(r["t"] for r in s if r["state"] == "insert"))
    assert "▶ **pregrasp** (reached → grasp)" in state_machine_markdown(first)
    after_insert = next(t.target for t in plan.task("insert_littlerotor").transitions
                        if t.source == "insert" and t.event == "inserted")
    assert f"▶ **insert** (inserted → {after_insert}" in state_machine_markdown(inserting)
    assert "▶ **pregrasp**" not in state_machine_markdown(last)
    # every state of the machine is listed, in order, the final one last
    machine = state_machine_markdown(first)
    names = plan.task("insert_littlerotor").states
    assert names[0] == "pregrasp" and names[-1] == "done"
    listed = [line[2:].replace("▶ ", "").split(" (")[0].strip("*") for line in machine.splitlines()
              if line.startswith("- ")]
    assert listed == names
    assert "| running |" in plan_markdown(first) and "| succeeded |" in plan_markdown(fold(plan, records))


def test_the_force_plot_draws_the_setpoint_only_under_force_control(plan, records, insertion_force):
    timeline = Timeline(plan, records)
    insert_t = next(r["t"] for r in samples(records) if r["state"] == "insert" and r["setpoint"])
    force, torque = plot_data(timeline.history(insert_t - 2.0, insert_t + 1.0), insert_t, cursor=insert_t)
    t, fx, fy, fz, fz_set, cursor = force
    assert np.all(np.diff(t) >= 0)
    before, after = t < insert_t - 0.05, t > insert_t + 0.05
    # the plan's fuzzy insertion force, drawn from the insertion on, nothing before
    assert np.all(np.isnan(fz_set[before])) and np.allclose(fz_set[after], insertion_force, atol=1e-3)
    # the cursor: two points at the scrubber's time spanning its 0..1 scale, a gap elsewhere
    assert sorted(cursor[np.isfinite(cursor)].tolist()) == [0.0, 1.0]
    assert np.all(t[np.isfinite(cursor)] == insert_t)
    lo, hi = y_range(force)
    assert lo < insertion_force < hi and np.isfinite([lo, hi]).all()
    assert len(torque) == 7
