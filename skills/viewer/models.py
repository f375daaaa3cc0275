"""What the service hands the viewer about a plan: per task its skill, states and the frames to draw."""
from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Transition(_Model):
    source: str
    event: str
    target: str


class TaskSummary(_Model):
    name: str
    skill: str = Field(description="the composed skill, e.g. grasp_and_insert")
    part: str | None = Field(default=None, description="the moving part")
    states: list[str] = Field(default_factory=list, description="the composed skill's states, in order")
    transitions: list[Transition] = []
    axis_frame: str | None = Field(default=None, description="frame whose z is the insertion axis (the hole's)")
    depth: float = Field(default=0.0, ge=0, description="insertion depth along the axis, m")
    reason: str | None = Field(default=None, description="why this skill was chosen")


class PlanSummary(_Model):
    plan_id: str | None = None
    sequence: list[str] = []
    tasks: list[TaskSummary] = []

    def task(self, name: str | None) -> TaskSummary | None:
        return next((t for t in self.tasks if t.name == name), None)

    def merged(self, found: list[TaskSummary]) -> "PlanSummary":
        """This summary with what an execution's records say of each task's machine (theirs first where
        this one has nothing: states, transitions, skill); tasks only the records know are appended."""
        tasks = []
        by_name = {t.name: t for t in found}
        for mine in self.tasks:
            theirs = by_name.pop(mine.name, None)
            if theirs is not None:
                mine = mine.model_copy(update={"states": mine.states or theirs.states,
                                               "transitions": mine.transitions or theirs.transitions,
                                               "skill": theirs.skill if mine.skill in ("", "?") else mine.skill})
            tasks.append(mine)
        tasks += list(by_name.values())
        return self.model_copy(update={"tasks": tasks, "sequence": self.sequence or [t.name for t in tasks]})


def summaries_from_execution(tasks: list[dict]) -> list[TaskSummary]:
    """Task summaries from the executor's `execution_started` event (each task with its bound machine as a
    plain dict: name, initial, final, states with their transitions)."""
    out = []
    for task in tasks:
        machine = task.get("machine") or {}
        states = [s["name"] for s in machine.get("states", [])]
        if machine.get("final") and machine["final"] not in states:
            states.append(machine["final"])
        transitions = [Transition(source=s["name"], event=tr["event"], target=tr["to"])
                       for s in machine.get("states", []) for tr in s.get("transitions", [])]
        out.append(TaskSummary(name=task["task"], skill=machine.get("name", "?"), part=task.get("moving_part"),
                               states=states, transitions=transitions))
    return out
