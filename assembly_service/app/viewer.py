"""The browser viewer beside the API: one `skills.viewer.Viewer` fed from the service's executions.

The viewer gets, per execution, the belief world the executor runs against, a plan summary, the
execution's record iterator (`ExecutionRuns.records`: from the start, then live) and its control calls. It
never runs anything: Start asks `ExecutionRuns.start` for a new execution of the shown run's plan.
"""
from __future__ import annotations

import logging
from typing import Any

from assembly_service.db.models import ExecutionRow, PlanRow
from assembly_service.planning.plan import Plan, load_plan
from skills.executor import ControlConflict
from skills.viewer.models import PlanSummary, summaries_from_execution

log = logging.getLogger("assembly_service")
FOLLOW_TIMEOUT_S = 30.0      # a live run silent this long is left (the viewer then offers it for playback)
RECENT_EXECUTIONS = 20       # finished executions listed at start-up


def plan_summary(plan_id: str, plan: Plan) -> PlanSummary:
    """Sequence, and per task its composed skill's states and transitions and why it was chosen."""
    machines = [{"task": e.task, "moving_part": e.moving_part, "machine": e.composed_skill.model_dump(mode="json")}
                for e in plan.entries]
    found = {t.name: t for t in summaries_from_execution(machines)}
    tasks = [found[e.task].model_copy(update={"reason": e.selection.reason}) for e in plan.entries]
    return PlanSummary(plan_id=plan_id, sequence=list(plan.sequence), tasks=tasks)


class ViewerHub:
    """Owns the viewer server; `show(eid)` makes an execution pickable and shows it to every client."""

    def __init__(self, app: Any, host: str, port: int, public_url: str | None = None) -> None:
        self.runs = app.state.executions
        self.services = app.state.services
        from skills.viewer import Viewer  # noqa: PLC0415  (viser: only where a viewer is served)

        self.viewer = Viewer(host=host, port=port, start=self._start_again)
        self.url = (public_url.rstrip("/") + "/") if public_url else self.viewer.url
        for eid in self._recent():
            self._add(eid, select=False)

    def close(self) -> None:
        self.viewer.close()

    def show(self, eid: str) -> None:
        if eid not in self.viewer.runs:
            self._add(eid, select=True)
        else:
            self.viewer.select(eid)

    # -- runs ------------------------------------------------------------------------------------------
    def _recent(self) -> list[str]:
        with self.services.db.session() as session:
            rows = session.query(ExecutionRow).order_by(ExecutionRow.created_at.desc()).limit(RECENT_EXECUTIONS)
            return [r.id for r in reversed(rows.all())]

    def _add(self, eid: str, select: bool) -> None:
        with self.services.db.session() as session:
            row = session.get(ExecutionRow, eid)
            if row is None:
                raise KeyError(f"no execution '{eid}'")
            plan_row = session.get(PlanRow, row.plan_id)
            plan = load_plan(plan_row.plan)
            assembly_id, created = plan_row.assembly_id, row.created_at
        world = self.runs.world(assembly_id, plan)
        label = f"{created:%H:%M:%S} {eid[:8]}"
        from skills.viewer import RunHandle  # noqa: PLC0415

        self.viewer.add_run(RunHandle(
            id=eid, label=label, world=world, plan=plan_summary(plan_row.id, plan),
            records=lambda: self.runs.records(eid, timeout=FOLLOW_TIMEOUT_S),
            control=lambda command: self._quietly(self.runs.control, eid, command),
            set_speed=lambda speed: self._quietly(self.runs.set_speed, eid, speed)), select=select)

    def _start_again(self, eid: str) -> str | None:
        """Start: a new execution of the shown run's plan (same seed and scenario), shown live."""
        with self.services.db.session() as session:
            row = session.get(ExecutionRow, eid)
            plan_row = session.get(PlanRow, row.plan_id)
            request = dict(row.request)
        from skills.scenario import Scenario  # noqa: PLC0415

        scenario = None if request.get("scenario") is None else Scenario.model_validate(request["scenario"])
        new = self.runs.start(plan_row, int(request.get("seed", 0)), scenario, 1.0)
        self._add(new.id, select=False)
        return new.id

    @staticmethod
    def _quietly(call, *args) -> None:
        """A button pressed in a state that does not allow it (pause when paused) changes nothing."""
        try:
            call(*args)
        except ControlConflict as exc:
            log.info("viewer control refused: %s", exc)


def install_viewer(app: Any, settings: Any) -> ViewerHub:
    """Serve the viewer beside `app` (arbench serve, the demo): the hub at app.state.viewer and the
    /viewer/executions/{id} route that shows an execution and redirects the browser to the viewer."""
    from assembly_service.app.routers import viewer as viewer_routes  # noqa: PLC0415

    hub = ViewerHub(app, settings.host, settings.viewer_port, settings.viewer_url)
    app.state.viewer = hub
    app.include_router(viewer_routes.router)
    return hub


def viewer_url(request: Any, execution_id: str) -> str | None:
    """The address that opens an execution in the viewer, as the client reached the API; None without one."""
    if getattr(request.app.state, "viewer", None) is None:
        return None
    return f"{str(request.base_url).rstrip('/')}/viewer/executions/{execution_id}"


def show_in_viewer(request: Any, execution_id: str) -> None:
    hub = getattr(request.app.state, "viewer", None)
    if hub is not None:
        hub.show(execution_id)
