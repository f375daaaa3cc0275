"""Run a plan's composed-skill machines, one after the other, on one simulated cell.

The executor works from the belief world model (the planner's); the simulator holds the truth. Each state's
atomic skill runs through the SkillRunner; its event picks the transition (first matching guard), whose actions
run before the next state. A machine that ends in an error state asks `recover` (the planner side) for another
machine and the state to start it at, up to `max_attempts` per task; each attempt is recorded with its reason.
Parts stay where the gripper left them, so later tasks find them there.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from skills.atomic.exceptions import SkillError
from skills.composed.exceptions import ComposedSkillError
from skills.composed.registry import STATE_TIMEOUT
from skills.composed.spec import ComposedSkillSpec, State
from skills.executor.control import Control
from skills.executor.records import RecordStream
from skills.executor.simulation import CellSim, build_sim
from skills.world import Pose, WorldModel, matrix_to_wxyz

SAMPLE_PERIOD = 0.02  # s of sim time: 50 Hz samples
LOCATE_VIEWS = 8      # camera views averaged when a part is re-localised


# the acceptance a task's pose error is checked against (issue 11: 0.05 mm and 0.1 deg)
ACCEPTANCE_TOLERANCE = {"position_m": 5e-5, "angle_rad": math.radians(0.1)}


@dataclass
class ExecutionTask:
    """One plan entry, as the executor needs it: the bound machine and what scores it."""

    task: str
    machine: ComposedSkillSpec
    moving_part: str
    fixed_part: str
    assembled: Pose = field(metadata={"doc": "the moving part's frame in the fixed part's frame, assembled (CAD)"})
    setpoint_n: float | None = None
    scored: bool = True  # False for a machine that places no part (a tool change)
    tolerance: dict[str, float] = field(default_factory=lambda: dict(ACCEPTANCE_TOLERANCE))

    def to_json(self) -> dict:
        return {"task": self.task, "machine": self.machine.model_dump(mode="json"), "moving_part": self.moving_part,
                "fixed_part": self.fixed_part, "assembled": self.assembled.model_dump(), "setpoint_n": self.setpoint_n,
                "scored": self.scored, "tolerance": self.tolerance}

    @classmethod
    def from_json(cls, d: dict) -> "ExecutionTask":
        return cls(task=d["task"], machine=ComposedSkillSpec.model_validate(d["machine"]), moving_part=d["moving_part"],
                   fixed_part=d["fixed_part"], assembled=Pose(**d["assembled"]), setpoint_n=d.get("setpoint_n"),
                   scored=d.get("scored", True), tolerance=d.get("tolerance", dict(ACCEPTANCE_TOLERANCE)))


@dataclass
class Failure:
    """What the planner side gets to choose a recovery from."""

    task: ExecutionTask
    machine: ComposedSkillSpec
    error_state: str
    reason: str
    event: str
    state: str
    attempt: int
    holding: bool
    values: dict[str, Any]


@dataclass
class Recovery:
    machine: ComposedSkillSpec
    start_state: str
    kind: str   # retry_adjusted | alternative_skill | relocalise | ...
    why: str
    locate: list[str] = field(default_factory=list)  # parts to localise with the camera before the retry


RecoverFn = Callable[[Failure], Recovery | None]


@dataclass
class TaskOutcome:
    task: str
    composed_skill: str
    status: str = "pending"  # pending | running | succeeded | failed | aborted
    state: str | None = None
    attempts: list[dict] = field(default_factory=list)
    pose_error: dict | None = None
    verified: bool | None = None  # pose_error within the task's tolerance (None: not scored, or not released)
    tolerance: dict[str, float] | None = None
    final_axial_force_n: float | None = None
    setpoint_n: float | None = None
    duration_s: float | None = None
    tool_change: "TaskOutcome | None" = None  # the tool change run just before this task, if any

    def to_json(self) -> dict:
        out = {k: getattr(self, k) for k in ("task", "status", "verified", "tolerance", "attempts", "composed_skill",
                                             "state", "pose_error", "final_axial_force_n", "setpoint_n", "duration_s")}
        return out | {"tool_change": None if self.tool_change is None else self.tool_change.to_json()}


class Aborted(Exception):
    pass


class Executor:
    def __init__(self, belief: WorldModel, tasks: list[ExecutionTask], home_q, *, seed: int = 0,
                 scenario=None, recover: RecoverFn | None = None, max_attempts: int = 3,
                 control: Control | None = None, stream: RecordStream | None = None,
                 cell_sim: CellSim | None = None, context: dict | None = None) -> None:
        self.belief = belief
        self.tasks = tasks
        self.seed = seed
        self.recover = recover
        self.max_attempts = max_attempts
        self.control = control or Control()
        self.stream = stream if stream is not None else RecordStream()
        self.context = context or {}
        frames = belief.frame_names()
        for t in tasks:
            t.machine.check_frames(frames)
            if t.machine.unbound():
                raise ComposedSkillError(f"task '{t.task}': machine '{t.machine.name}' has unbound parameter(s) "
                                         f"{', '.join(t.machine.unbound())}")
        from skills.scenario import Scenario

        self.scenario = (scenario or Scenario()).model_copy(update={"seed": seed})
        self.cs = cell_sim or build_sim(belief, home_q, scenario=self.scenario)
        self.sim, self.runner = self.cs.sim, self.cs.runner
        self.outcomes = [TaskOutcome(t.task, t.machine.name, setpoint_n=t.setpoint_n) for t in tasks]
        for i in range(1, len(tasks)):
            if tasks[i].scored and not tasks[i - 1].scored:
                self.outcomes[i].tool_change = self.outcomes[i - 1]
        self.tool: str | None = None
        self._task: str | None = None
        self._state: str | None = None
        self._every = max(1, int(round(SAMPLE_PERIOD / self.sim.cfg.dt)))
        self._n = 0
        self.status = "queued"

    def plan_outcomes(self) -> list[TaskOutcome]:
        """The outcomes of the plan's tasks (a tool change before a task is part of that task's story: its
        `tool_change`)."""
        return [o for o, t in zip(self.outcomes, self.tasks) if t.scored]

    # -- the run -----------------------------------------------------------------------------------
    def run(self) -> list[TaskOutcome]:
        self._status("running")
        self._event("execution_started", seed=self.seed, scenario=self.scenario.model_dump(mode="json"),
                    sampled=self.cs.truth.sampled, tasks=[t.to_json() for t in self.tasks], **self.context)
        final = "succeeded"
        try:
            for task, outcome in zip(self.tasks, self.outcomes):
                self._task = task.task
                if not self._run_task(task, outcome):
                    final = "failed"
                    break
        except Aborted:
            final = "aborted"
            for o in self.outcomes:
                if o.status == "running":
                    o.status = "aborted"
            self._event("aborted", held=self.sim.held, gripper=self.sim.gripper.state,
                        note="the robot stopped; the gripper holds")
        self._task = self._state = None
        self._event("execution_finished", status=final, tasks=[o.to_json() for o in self.outcomes])
        self.control.finish()
        self._status(final)
        self.stream.close()
        return self.outcomes

    def _run_task(self, task: ExecutionTask, outcome: TaskOutcome) -> bool:
        outcome.status = "running"
        t0 = self.sim.t
        machine, start, why, kind = task.machine, task.machine.initial, "the plan's machine", "plan"
        for attempt in range(1, self.max_attempts + 1):
            self._event("task_started", attempt=attempt, composed_skill=machine.name, start_state=start, why=why,
                        recovery=kind)
            end, info = self._run_machine(task, machine, start, outcome, attempt)
            outcome.attempts.append({"attempt": attempt, "composed_skill": machine.name, "start_state": start,
                                     "recovery": kind, "why": why, "end_state": end, **info})
            if end == machine.final:
                outcome.status, outcome.duration_s = "succeeded", round(self.sim.t - t0, 6)
                self._score(task, outcome)
                self._event("task_succeeded", attempt=attempt, pose_error=outcome.pose_error,
                            verified=outcome.verified, tolerance=outcome.tolerance,
                            final_axial_force_n=outcome.final_axial_force_n, duration_s=outcome.duration_s)
                return True
            failure = Failure(task, machine, end, machine.error(end).reason, info["event"], info["state"], attempt,
                              self.sim.held is not None, info)
            self._event("task_failed", attempt=attempt, error_state=end, reason=failure.reason, failed_event=failure.event,
                        failed_state=failure.state)
            if attempt == self.max_attempts or self.recover is None:
                break
            rec = self.recover(failure)
            if rec is None:
                self._event("recovery_declined", attempt=attempt, reason="the planner has no recovery for this failure")
                break
            rec.machine.check_frames(self.belief.frame_names())
            self._event("recovery", attempt=attempt + 1, kind=rec.kind, why=rec.why, composed_skill=rec.machine.name,
                        start_state=rec.start_state, locate=rec.locate)
            for part in rec.locate:
                self.relocalise(part)
            machine, start, why, kind = rec.machine, rec.start_state, rec.why, rec.kind
        outcome.status, outcome.duration_s = "failed", round(self.sim.t - t0, 6)
        return False

    def _run_machine(self, task: ExecutionTask, machine: ComposedSkillSpec, start: str, outcome: TaskOutcome,
                     attempt: int) -> tuple[str, dict]:
        overrides: dict[str, dict[str, Any]] = {}
        name = start
        last: dict[str, Any] = {"event": None, "state": None}
        visits: dict[str, int] = {}
        while name != machine.final and name not in machine.error_names:
            state = machine.state(name)
            self._state = outcome.state = name
            visits[name] = visits.get(name, 0) + 1
            self._event("state_entered", skill=state.skill, attempt=attempt, visits=visits[name])
            event, values = self._run_state(machine, state, overrides.get(name), attempt)
            values["visits"] = visits[name]
            if state.skill in ("cylinder_insert", "screw_insert") or (state.skill == "guarded_cartesian"
                                                                    and event == "contact"):
                # a state that ends on its first step logs no row (e.g. the seat push when already seated)
                outcome.final_axial_force_n = values.get("force_z", outcome.final_axial_force_n)
            self._event(event, **values)
            last = {"event": event, "state": name, **values}
            target, actions = self._transition(machine, state, event, {**machine.parameters, **values})
            for a in actions:
                self._act(machine, a, overrides)
            self._event("transition", to=target, on=event)
            self.control.transition_done()
            name = target
        self._state = outcome.state = name
        self._event("machine_ended", end_state=name, error=name in machine.error_names,
                    reason=machine.error(name).reason if name in machine.error_names else None)
        return name, last

    def _run_state(self, machine: ComposedSkillSpec, state: State, overrides: dict | None, attempt: int):
        try:
            spec = machine.atomic(state, overrides)
            compiled = self.runner.compile(spec)
        except (ComposedSkillError, SkillError) as exc:
            return "skill_error", {"t": self.sim.t, "error": str(exc), "attempt": attempt}
        result = compiled.run(duration=machine.timeout(state), on_step=self._on_step)
        if result.event == "aborted":
            raise Aborted
        event = STATE_TIMEOUT if result.event == "max_duration" else result.event
        values: dict[str, Any] = {"t": round(self.sim.t, 6), "duration": round(result.t, 6), "attempt": attempt,
                                  "outcome": result.outcome}
        if len(result.log):
            values["force_z"] = round(float(result.column("fz")[-1]), 4)
            values["depth"] = round(float(result.column("depth")[-1]), 6)
        return event, values

    def _transition(self, machine: ComposedSkillSpec, state: State, event: str, values: dict):
        for t in state.transitions:
            if t.event == event and (t.guard is None or t.guard.holds(values)):
                return t.to, t.actions
        # a failure event without a transition of its own, a skill that would not compile, or a success
        # event whose guards all failed: the state's error state
        return state.on_failure, []

    def _act(self, machine: ComposedSkillSpec, a, overrides: dict) -> None:
        if a.type == "gripper":
            (self.sim.close_gripper if a.command == "close" else self.sim.open_gripper)()
            self._event("gripper", command=a.command)
        elif a.type == "attach_tool":
            self.tool = machine.resolve(a.tool)
            self._event("tool_attached", tool=self.tool)
        elif a.type == "detach_tool":
            self._event("tool_detached", tool=machine.resolve(a.tool))
            self.tool = None
        elif a.type == "set_parameter":
            value = machine.resolve(a.value)
            overrides.setdefault(a.state, {})[a.parameter] = value
            self._event("parameter_set", target_state=a.state, parameter=a.parameter, value=value)
        else:
            self._event("log", message=a.message)

    def relocalise(self, part: str, views: int = LOCATE_VIEWS) -> None:
        """The camera's mean estimate of `part` over a few views becomes the belief of where it is."""
        before = self.runner.belief.part_pose[part].copy()
        views_T = [self.runner.locate(part) for _ in range(views)]
        T = np.mean(views_T, axis=0)
        U, _, Vt = np.linalg.svd(T[:3, :3])
        T[:3, :3] = U @ Vt  # the nearest rotation to the mean
        self.runner.belief.locate(part, T)
        self._event("relocalised", part=part, views=views, moved_m=round(float(np.linalg.norm(T[:3, 3] - before[:3, 3])), 7),
                    estimate=_pose_json(T))

    # -- per step: pause, pace, abort, samples ---------------------------------------------------------
    def _on_step(self, skill) -> bool:
        self._n += 1
        if self._n % self._every == 0:
            self._sample(skill)
        if self.control.paused and self.status != "paused" and not self.control._step_budget:
            self._status("paused")
        stop = self.control.checkpoint(self.sim.t)
        if self.status == "paused" and not stop:
            self._status("running")
        return stop

    def _sample(self, skill) -> None:
        sim = self.sim
        contacts = []
        res = sim.last_contact
        if sim.held is not None and res is not None:
            contacts = [{"point": [round(c, 6) for c in k.point], "force": [round(float(f), 4) for f in k.force]}
                        for k in res.contacts[:16]]
        setpoint = [round(float(x), 4) for x in skill.w_des] if skill.admittance else None
        self.stream.append("sample", t=round(sim.t, 6), task=self._task, state=self._state,
                           q=[round(float(x), 7) for x in sim.q], gripper_width=round(float(sim.gripper.opening), 6),
                           held=sim.held, parts={n: _pose_json(T) for n, T in sim.part_pose.items()},
                           wrench_task=[round(float(x), 4) for x in skill.ctx.w_task], setpoint=setpoint,
                           contacts=contacts)

    # -- scoring: the one place that compares truth and belief -----------------------------------------
    def _score(self, task: ExecutionTask, outcome: TaskOutcome) -> None:
        """A released part's pose error, and whether it is within the task's tolerance (assembled)."""
        if not task.scored:
            return
        outcome.pose_error, outcome.tolerance = self.pose_error(task), dict(task.tolerance)
        outcome.verified = (outcome.pose_error["position_m"] <= task.tolerance["position_m"]
                            and outcome.pose_error["angle_rad"] <= task.tolerance["angle_rad"])

    def pose_error(self, task: ExecutionTask) -> dict:
        """The moving part in the fixed part's frame (simulated truth) against its CAD assembled pose. For a
        part with a symmetry frame only the tilt of its axis counts (the turn about it is free)."""
        sim = self.sim
        rel = np.linalg.inv(sim.part_pose[task.fixed_part]) @ sim.part_pose[task.moving_part]
        want = task.assembled.matrix()
        d = float(np.linalg.norm(rel[:3, 3] - want[:3, 3]))
        part = self.belief.part(task.moving_part)
        if part.symmetry_frame:
            _, local = self.belief.frame_owner(part.symmetry_frame)
            axis = local.matrix()[:3, 2]
            c = float(np.clip((rel[:3, :3] @ axis) @ (want[:3, :3] @ axis), -1.0, 1.0))
            ang = math.acos(c)
        else:
            R = want[:3, :3].T @ rel[:3, :3]
            ang = math.acos(float(np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)))
        return {"position_m": d, "angle_rad": ang}

    # -- records ---------------------------------------------------------------------------------------
    def _event(self, event: str, **values: Any) -> None:
        self.stream.event(self.sim.t, self._task, self._state, event, values)

    def _status(self, status: str) -> None:
        self.status = status
        self.stream.status(status)


def _pose_json(T: np.ndarray) -> dict:
    return {"xyz": [round(float(c), 7) for c in T[:3, 3]], "wxyz": [round(c, 7) for c in matrix_to_wxyz(T[:3, :3])]}


def state_sequence(records: list[dict]) -> list[tuple]:
    """(task, state, event) of every state's ending event: what a replay must reproduce."""
    return [(r["task"], r["state"], r["values"]["to"]) for r in records
            if r["kind"] == "event" and r["event"] == "transition"]


def replay(records: list[dict], belief: WorldModel, home_q, recover: RecoverFn | None = None) -> list[tuple]:
    """Re-run an execution from its log (the machines, seed and scenario its first event carries); its state
    sequence."""
    from skills.scenario import Scenario

    start = next(r for r in records if r["kind"] == "event" and r["event"] == "execution_started")
    tasks = [ExecutionTask.from_json(t) for t in start["values"]["tasks"]]
    ex = Executor(belief, tasks, home_q, seed=start["values"]["seed"], recover=recover,
                  scenario=Scenario.model_validate(start["values"]["scenario"]))
    ex.run()
    return state_sequence(ex.stream.snapshot())

