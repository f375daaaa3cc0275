"""The view folded from a real simulated run's records: what the panels and the scene are told."""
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
    assert timeline.start == 0.0 and math.isclose(timeline.end, s[-1]["t"], abs_tol=0.01)


def test_the_active_state_is_highlighted_and_changes(plan, records):
    timeline = Timeline(plan, records)
    s = samples(records)
    first, last = timeline.at(s[0]["t"]), timeline.at(s[-1]["t"])
    assert "▶ **pregrasp**" in state_machine_markdown(first)
    assert "▶ **cylinder_insert**" in state_machine_markdown(last)
    assert "▶ **pregrasp**" not in state_machine_markdown(last)
    assert "| running |" in plan_markdown(first) and "| succeeded |" in plan_markdown(fold(plan, records))


def test_the_force_plot_draws_the_setpoint_only_under_force_control(plan, records):
    timeline = Timeline(plan, records)
    insert_t = next(r["t"] for r in samples(records) if r["state"] == "cylinder_insert" and r["setpoint"])
    force, torque = plot_data(timeline.history(insert_t - 2.0, insert_t + 1.0), insert_t, cursor=insert_t)
    t, fx, fy, fz, fz_set, cursor = force
    assert np.all(np.diff(t) >= 0)
    before, after = t < insert_t - 0.05, t > insert_t + 0.05
    assert np.all(np.isnan(fz_set[before])) and np.allclose(fz_set[after], -31.1)
    # the cursor: two points at the scrubber's time spanning its 0..1 scale, a gap elsewhere
    assert sorted(cursor[np.isfinite(cursor)].tolist()) == [0.0, 1.0]
    assert np.all(t[np.isfinite(cursor)] == insert_t)
    lo, hi = y_range(force)
    assert lo < -31.1 < hi and np.isfinite([lo, hi]).all()
    assert len(torque) == 7
