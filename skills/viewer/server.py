"""The viewer: one viser server that follows a run live or plays a finished one back.

The service hands it, per execution, a `RunHandle`: the belief world model, a plan summary, an iterator
factory over the execution's records (from the start, then live) and the execution's control callables.
The viewer never runs anything itself. Its scene and panels are server-wide, so every client shows the
same run at the same moment.
"""
from __future__ import annotations

import threading
import time
from dataclasses import dataclass
from typing import Any, Callable, Iterator

import viser

from skills.robot import load_robot
from skills.viewer.models import PlanSummary
from skills.viewer.panels import Controls, Panels
from skills.viewer.scene import SceneView
from skills.viewer.state import Timeline, ViewState
from skills.world import WorldModel

PLAYBACK_BEFORE_S, PLAYBACK_AFTER_S = 4.0, 1.0   # the plots' window around the playback cursor
RENDER_HZ = 12.0   # scene and panel updates a second (records arrive at up to 50 Hz of sim time, or faster)


@dataclass
class RunHandle:
    """One execution as the viewer sees it."""

    id: str
    label: str
    world: WorldModel
    plan: PlanSummary
    records: Callable[[], Iterator[dict[str, Any]]]   # from the first record, then live until the run ends
    control: Callable[[str], None] | None = None       # pause | resume | step | abort
    set_speed: Callable[[float], None] | None = None   # 1, 5, or 0 = as fast as possible


class Viewer:
    """`Viewer(host, port)` serves at `url`; `add_run` makes runs pickable; `select` shows one."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0,
                 start: Callable[[str], str | None] | None = None) -> None:
        self.server = viser.ViserServer(host=host, port=port, label="arbench", verbose=False)
        self._start = start
        self._lock = threading.RLock()
        self.runs: dict[str, RunHandle] = {}
        self.selected: RunHandle | None = None
        self.state: ViewState | None = None
        self.timeline: Timeline | None = None
        self._generation = 0
        self._playing = False
        self._playback_speed = 1.0
        self._closed = False
        self._cursor = 0.0
        self.scene = SceneView(self.server, load_robot())
        self.panels = Panels(self.server, Controls(
            select=self._select_label, command=self.command, speed=self.speed, scrub=self.scrub,
            play=lambda _: self.toggle_play(), playback_speed=self._set_playback_speed,
            show_frames=self.scene.show_frames))
        threading.Thread(target=self._playback_loop, name="viewer-playback", daemon=True).start()

    @property
    def url(self) -> str:
        host = self.server.get_host()
        return f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{self.server.get_port()}/"

    def close(self) -> None:
        self._generation += 1
        self._closed = True
        self.server.stop()

    # -- runs -----------------------------------------------------------------------------------
    def add_run(self, run: RunHandle, select: bool = True) -> None:
        with self._lock:
            self.runs[run.id] = run
            self.panels.set_runs([r.label for r in self.runs.values()],
                                 self.selected.label if self.selected and not select else None)
        if select:
            self.select(run.id)

    def select(self, run_id: str) -> None:
        """Show a run: follow it live while it produces records; when it ends, it becomes playable."""
        with self._lock:
            run = self.runs[run_id]
            if self.selected is run:
                return
            self._generation += 1
            self.selected, self._playing, self.timeline = run, False, None
            self.state = ViewState(run.plan)
            self.scene.load_world(run.world, run.plan)
            self.panels.set_runs([r.label for r in self.runs.values()], run.label)
            self.panels.set_playback(False)
            generation = self._generation
        threading.Thread(target=self._follow, args=(run, generation), name=f"viewer-{run.id}", daemon=True).start()

    def _select_label(self, label: str) -> None:
        run = next((r for r in self.runs.values() if r.label == label), None)
        if run is not None:
            self.select(run.id)

    def _follow(self, run: RunHandle, generation: int) -> None:
        """Consume the run's records; render at most RENDER_HZ; on the last one, switch to playback."""
        records: list[dict[str, Any]] = []
        next_render = 0.0
        for record in run.records():
            if generation != self._generation:
                return
            records.append(record)
            with self._lock:
                self.state.apply(record)
                now = time.monotonic()
                if now >= next_render or record.get("kind") != "sample":
                    self._render(self.state)
                    next_render = now + 1.0 / RENDER_HZ
        with self._lock:
            if generation != self._generation:
                return
            self._render(self.state)
            self.timeline = Timeline(run.plan, records)
            self._cursor = self.timeline.end
            self.panels.set_playback(True, self.timeline.start, self.timeline.end, self._cursor)

    def _render(self, state: ViewState, cursor: float | None = None) -> None:
        """The scene and panels at `state`; in playback the plots show the seconds around the cursor."""
        self.scene.render(state)
        window = None
        if cursor is not None and self.timeline is not None:
            t0, t1 = cursor - PLAYBACK_BEFORE_S, cursor + PLAYBACK_AFTER_S
            window = (self.timeline.history(t0, t1), t0, t1)
        self.panels.render(state, self.selected.label if self.selected else "", window, cursor)

    # -- controls -------------------------------------------------------------------------------
    def command(self, name: str) -> None:
        run = self.selected
        if name == "start":
            if self._start is not None and run is not None:
                new_id = self._start(run.id)
                if new_id is not None and new_id in self.runs:
                    self.select(new_id)
            return
        if run is not None and run.control is not None and self.timeline is None:
            run.control(name)

    def speed(self, value: float) -> None:
        run = self.selected
        if run is not None and run.set_speed is not None and self.timeline is None:
            run.set_speed(value)

    # -- playback -------------------------------------------------------------------------------
    def scrub(self, t: float) -> None:
        with self._lock:
            if self.timeline is None:
                return
            self._cursor = t
            self._render(self.timeline.at(t), cursor=t)

    def toggle_play(self) -> None:
        with self._lock:
            if self.timeline is None:
                return
            if not self._playing and self._cursor >= self.timeline.end:
                self._cursor = self.timeline.start
            self._playing = not self._playing

    def _set_playback_speed(self, value: float) -> None:
        self._playback_speed = value

    def _playback_loop(self) -> None:
        period = 1.0 / RENDER_HZ
        while not self._closed:
            time.sleep(period)
            with self._lock:
                if not self._playing or self.timeline is None:
                    continue
                self._cursor = min(self._cursor + period * self._playback_speed, self.timeline.end)
                self._playing = self._cursor < self.timeline.end
                self.panels.set_playback(True, self.timeline.start, self.timeline.end, self._cursor)
                self._render(self.timeline.at(self._cursor), cursor=self._cursor)
