"""The GUI panels: plan sequence, state machine, events, force/torque plots, controls and playback.

The text of each panel comes from a pure `*_markdown` function of the view state, so it can be tested
without a browser; `Panels` only owns the viser handles (shared by every client, so they stay in sync).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import viser

from skills.viewer.state import PLOT_WINDOW_S, ViewState

SPEEDS = {"1x": 1.0, "5x": 5.0, "max": 0.0}   # 0 = as fast as possible (the executor's convention)
PLAYBACK_SPEEDS = {"0.25x": 0.25, "1x": 1.0, "5x": 5.0, "20x": 20.0}
STATUS_MARK = {"pending": "·", "running": "▶", "succeeded": "✔", "failed": "✘", "aborted": "■"}
FORCE_SERIES = (("Fx", "#d62728"), ("Fy", "#2ca02c"), ("Fz", "#1f77b4"))
TORQUE_SERIES = (("Tx", "#d62728"), ("Ty", "#2ca02c"), ("Tz", "#1f77b4"))
SETPOINT_COLOR = "#000000"
CURSOR_COLOR = "#ff7f0e"


def plan_markdown(state: ViewState) -> str:
    rows = ["| | task | skill | status | attempts |", "|---|---|---|---|---|"]
    order = state.plan.sequence or list(state.tasks)
    for name in order + [n for n in state.tasks if n not in order]:
        view = state.tasks.get(name)
        if view is not None:
            rows.append(f"| {STATUS_MARK.get(view.status, '?')} | {name} | {view.skill} | {view.status} | {view.attempts} |")
    return "\n".join(rows)


def state_machine_markdown(state: ViewState) -> str:
    """The current task's composed skill, its states in order, the active one highlighted."""
    task = state.plan.task(state.task)
    if task is None:
        return f"**Active state:** `{state.state or '-'}`"
    lines = [f"**{task.name}** · {task.skill}", "", f"**Active state:** `{state.state or '-'}`", ""]
    states = list(task.states)
    if state.state is not None and state.state not in states:
        states.append(state.state)
    for s in states:
        if s != state.state:
            lines.append(f"- {s}")
            continue
        out = [f"{t.event} → {t.target}" for t in task.transitions if t.source == s]
        lines.append(f"- ▶ **{s}**" + (f" ({', '.join(out)})" if out else ""))
    return "\n".join(lines)


def status_markdown(state: ViewState, label: str, playback: bool = False) -> str:
    held = f" · holding {state.held}" if state.held else ""
    mode = "**playback** · recorded " if playback else ""
    return f"**{label}** · {mode}status **{state.status}** · t = {state.t:.2f} s{held}"


def events_markdown(state: ViewState) -> str:
    if not state.events:
        return "_no events yet_"
    lines = []
    for t, task, st, name, values in reversed(state.events):
        extra = ", ".join(f"{k}={_short(v)}" for k, v in list(values.items())[:3])
        lines.append(f"- `{t:7.2f}` {task or ''} {('/' + st) if st else ''} **{name}** {extra}".rstrip())
    return "\n".join(lines)


def _short(v: object) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)[:24]


def plot_data(history: list, now: float, cursor: float | None = None) -> tuple[tuple[np.ndarray, ...], ...]:
    """(force data, torque data) for the two uPlots: t, three components, the setpoint(s) and a cursor line
    (two extra points at the cursor time, 0 and 1 on its own full-height scale). NaN is a gap (no setpoint,
    or off the cursor); uPlot's auto-ranging cannot take NaN, so `y_range` gives each plot its range."""
    hist = list(history)
    t = np.array([h[0] for h in hist] or [now], dtype=float)
    w = np.array([h[1] for h in hist] or [[0.0] * 6], dtype=float)
    sp = np.array([h[2] if h[2] is not None else [np.nan] * 6 for h in hist] or [[np.nan] * 6], dtype=float)
    out = []
    for comps, sp_cols in (((0, 1, 2), (2,)), ((3, 4, 5), (3, 4))):
        cols = [w[:, k] for k in comps] + [sp[:, k] for k in sp_cols]
        cur = np.full_like(t, np.nan)
        tt = t
        if cursor is not None:
            i = int(np.searchsorted(t, cursor))
            tt = np.insert(t, [i, i], [cursor, cursor])
            cols = [np.insert(c, [i, i], np.nan) for c in cols]
            cur = np.insert(cur, [i, i], [0.0, 1.0])
        out.append((tt, *cols, cur))
    return tuple(out)


def y_range(data: tuple[np.ndarray, ...]) -> list[float]:
    """The finite range of a plot's y series (not x, not the cursor), padded by 10 %."""
    values = np.concatenate([np.asarray(c, dtype=float) for c in data[1:-1]])
    values = values[np.isfinite(values)]
    lo, hi = (float(values.min()), float(values.max())) if values.size else (-1.0, 1.0)
    pad = max(0.1 * (hi - lo), 0.5)
    return [lo - pad, hi + pad]


def _scales(x: list[float], y: list[float]) -> dict:
    # the cursor line has a scale of its own, 0..1 = the plot's height
    return {"x": {"time": False, "auto": False, "range": x}, "y": {"auto": False, "range": y},
            "cursor": {"auto": False, "range": [0.0, 1.0]}}


@dataclass
class Controls:
    """What the buttons do (the viewer wires them to the selected run)."""

    select: Callable[[str], None]
    command: Callable[[str], None]            # start | pause | resume | step | abort
    speed: Callable[[float], None]
    scrub: Callable[[float], None]
    play: Callable[[bool], None]
    playback_speed: Callable[[float], None]
    show_frames: Callable[[str, bool], None]


def _series(items, setpoints: list[str]) -> tuple[dict, ...]:
    out = [{"label": "t [s]"}]
    out += [{"label": name, "stroke": color, "width": 1.5, "spanGaps": True} for name, color in items]
    out += [{"label": s, "stroke": SETPOINT_COLOR, "width": 1.5, "dash": [6, 4], "spanGaps": True} for s in setpoints]
    out.append({"label": "cursor", "stroke": CURSOR_COLOR, "width": 2, "spanGaps": False, "scale": "cursor"})
    return tuple(out)


class Panels:
    def __init__(self, server: viser.ViserServer, controls: Controls) -> None:
        gui = server.gui
        self.server = server
        gui.configure_theme(control_width="large")
        self.run = gui.add_dropdown("Run", ("-",), initial_value="-")
        self.run.on_update(lambda e: controls.select(self.run.value))
        self.status = gui.add_markdown("_no run selected_")
        with gui.add_folder("Controls"):
            buttons = gui.add_button_group("Execution", ("start", "pause", "resume", "step", "abort"))
            buttons.on_click(lambda e: controls.command(e.target.value))
            self.buttons = buttons
            self.speed = gui.add_dropdown("Speed", tuple(SPEEDS), initial_value="1x")
            self.speed.on_update(lambda e: controls.speed(SPEEDS[self.speed.value]))
        with gui.add_folder("Playback"):
            self.scrubber = gui.add_slider("Time [s]", min=0.0, max=1.0, step=0.02, initial_value=0.0, disabled=True)
            self.scrubber.on_update(lambda e: controls.scrub(float(self.scrubber.value)) if e.client is not None else None)
            self.play = gui.add_button("Play / pause", disabled=True)
            self.play.on_click(lambda e: controls.play(True))
            self.playback_speed = gui.add_dropdown("Playback speed", tuple(PLAYBACK_SPEEDS), initial_value="1x")
            self.playback_speed.on_update(lambda e: controls.playback_speed(PLAYBACK_SPEEDS[self.playback_speed.value]))
        with gui.add_folder("Frames", expand_by_default=False):
            for kind, on in (("feature", False), ("grasp", True), ("task", True)):
                box = gui.add_checkbox(f"{kind} frames", initial_value=on)
                box.on_update(lambda e, kind=kind, box=box: controls.show_frames(kind, box.value))
        with gui.add_folder("Plan"):
            self.plan = gui.add_markdown("")
        with gui.add_folder("State machine"):
            self.machine = gui.add_markdown("")
        with gui.add_folder("Force / torque (task frame)"):
            force, torque = plot_data_empty()
            self.force = gui.add_uplot(force, _series(FORCE_SERIES, ["Fz set"]), title="force [N]",
                                       scales=_scales([0.0, PLOT_WINDOW_S], y_range(force)), aspect=2.0)
            self.torque = gui.add_uplot(torque, _series(TORQUE_SERIES, ["Tx set", "Ty set"]), title="torque [Nm]",
                                        scales=_scales([0.0, PLOT_WINDOW_S], y_range(torque)), aspect=2.0)
        with gui.add_folder("Events"):
            self.events = gui.add_markdown("")

    def set_runs(self, labels: list[str], selected: str | None) -> None:
        self.run.options = tuple(labels) or ("-",)
        if selected is not None and self.run.value != selected:
            self.run.value = selected

    def set_playback(self, enabled: bool, start: float = 0.0, end: float = 1.0, value: float | None = None) -> None:
        self.scrubber.disabled = not enabled
        self.play.disabled = not enabled
        if enabled:
            self.scrubber.min, self.scrubber.max = start, max(end, start + 0.02)
        if value is not None:
            self.scrubber.value = min(max(value, self.scrubber.min), self.scrubber.max)

    def render(self, state: ViewState, label: str, window: tuple[list, float, float] | None = None,
               cursor: float | None = None) -> None:
        """`window` = (history, t0, t1) for the plots; by default the state's own last seconds."""
        with self.server.atomic():
            self.status.content = status_markdown(state, label, playback=cursor is not None)
            self.plan.content = plan_markdown(state)
            self.machine.content = state_machine_markdown(state)
            self.events.content = events_markdown(state)
            history, t0, t1 = window or (list(state.history), state.t - PLOT_WINDOW_S, state.t)
            force, torque = plot_data(history, state.t, cursor)
            for handle, data in ((self.force, force), (self.torque, torque)):
                y = _scales([t0, max(t1, t0 + 1e-3)], y_range(data))
                if handle.scales != y:
                    handle.scales = y
                handle.data = data


def plot_data_empty() -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    z = np.zeros(2)
    return (np.array([0.0, 1.0]), z, z, z, z, z), (np.array([0.0, 1.0]), z, z, z, z, z, z)
