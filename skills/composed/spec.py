"""Composed skills as data: a finite state machine whose states run one atomic skill each (rFSM-like).

A state names an atomic skill of `registry.ATOMIC_SKILLS` and binds its builder's keyword arguments; any
value may be "$name" to read a machine parameter, which the planner binds per task. Transitions fire on the
skill's events (with an optional guard on the event's values or the machine's parameters) and carry actions.
Every failure event without a transition of its own goes to the state's `on_failure` error state. The model
validates itself when loaded: unknown skills, events, parameters, states, unreachable states and states with
no way to the final state are rejected with a message that names them.
"""
from __future__ import annotations

import inspect
import re
from collections import deque
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator

from skills.atomic.spec import AtomicSkillSpec
from skills.composed.exceptions import ComposedSkillError
from skills.composed.registry import ATOMIC_SKILLS, ROBOT_FRAMES
from skills.world import Pose

SCHEMA_VERSION = "1.0"
_REF = re.compile(r"^\$([A-Za-z_][A-Za-z0-9_]*)$")
Name = Annotated[str, Field(pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")]
Value = float | int | bool | str | list[float] | dict[str, Any] | None


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Guard(_M):
    """`variable op value`; the variable is a value of the event (e.g. `t`, `attempt`, `visits`) or a machine
    parameter; the value may be "$name", a machine parameter (e.g. a loop's `visits < $max_strokes`)."""

    variable: Name
    op: Literal["<", "<=", ">", ">=", "==", "!="]
    value: float | bool | str

    def holds(self, values: dict[str, Any]) -> bool:
        ref = _REF.match(self.value) if isinstance(self.value, str) else None
        if self.variable not in values or (ref and ref.group(1) not in values):
            return False
        a, b = values[self.variable], (values[ref.group(1)] if ref else self.value)
        return {"<": lambda: a < b, "<=": lambda: a <= b, ">": lambda: a > b, ">=": lambda: a >= b,
                "==": lambda: a == b, "!=": lambda: a != b}[self.op]()


class Action(_M):
    """What a transition does as it fires: the gripper, a tool, a later state's parameter, or a log line."""

    type: Literal["gripper", "attach_tool", "detach_tool", "set_parameter", "log"]
    command: Literal["open", "close"] | None = Field(default=None, description="gripper")
    tool: str | None = Field(default=None, description="attach_tool / detach_tool: the tool's name (or $param)")
    state: Name | None = Field(default=None, description="set_parameter: the state whose parameter is set")
    parameter: Name | None = Field(default=None, description="set_parameter: the builder keyword set")
    value: Value = Field(default=None, description="set_parameter: the new value (or $param)")
    message: str | None = Field(default=None, description="log")

    @model_validator(mode="after")
    def _fields(self) -> "Action":
        need = {"gripper": ("command",), "attach_tool": ("tool",), "detach_tool": ("tool",),
                "set_parameter": ("state", "parameter"), "log": ("message",)}[self.type]
        missing = [f for f in need if getattr(self, f) is None]
        if missing:
            raise ValueError(f"a {self.type} action needs {', '.join(missing)}")
        return self


class Transition(_M):
    event: Name = Field(description="the atomic skill's event that fires it")
    to: Name
    guard: Guard | None = None
    actions: list[Action] = []


class State(_M):
    name: Name
    skill: str = Field(description="an atomic skill of skills.composed.registry.ATOMIC_SKILLS")
    description: str = ""
    parameters: dict[str, Value] = Field(default={}, description="the skill builder's keyword arguments")
    timeout: float | str = Field(default=30.0, description="s (or $param): the state fails with state_timeout after it")
    transitions: list[Transition] = []
    on_failure: Name = Field(description="the error state of every failure event without its own transition")


class ErrorState(_M):
    name: Name
    reason: str = Field(min_length=1)


class ComposedSkillSpec(_M):
    schema_version: Literal["1.0"] = SCHEMA_VERSION
    name: Name
    description: str = ""
    parameters: dict[str, Value] = Field(default={}, description="machine parameters; null = to be bound")
    initial: Name
    final: Name = Field(default="done", description="the success state (terminal)")
    states: list[State] = Field(min_length=1)
    error_states: list[ErrorState] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self) -> "ComposedSkillSpec":
        problems = structural_problems(self)
        if problems:
            raise ValueError(f"composed skill '{self.name}': " + "; ".join(problems))
        return self

    # -- lookups -----------------------------------------------------------------------------------
    def state(self, name: str) -> State:
        for s in self.states:
            if s.name == name:
                return s
        raise KeyError(name)

    @property
    def error_names(self) -> set[str]:
        return {e.name for e in self.error_states}

    def error(self, name: str) -> ErrorState:
        return next(e for e in self.error_states if e.name == name)

    # -- binding -----------------------------------------------------------------------------------
    def bind(self, values: dict[str, Any]) -> "ComposedSkillSpec":
        """A copy with these machine parameters set; an unknown name is an error."""
        unknown = sorted(set(values) - set(self.parameters))
        if unknown:
            raise ComposedSkillError(f"composed skill '{self.name}': unknown parameter(s) {', '.join(unknown)} "
                                     f"(it has {', '.join(sorted(self.parameters)) or 'none'})")
        return self.model_copy(update={"parameters": {**self.parameters, **values}}, deep=True)

    def unbound(self) -> list[str]:
        return sorted(k for k, v in self.parameters.items() if v is None)

    def check_frames(self, frames: set[str]) -> None:
        """Every frame argument names a robot frame or a frame of `frames` (the world's); raises naming it."""
        bad = []
        for s in self.states:
            entry = ATOMIC_SKILLS[s.skill]
            for key in entry.frame_arguments:
                f = self.resolve(s.parameters.get(key))
                if isinstance(f, str) and f not in frames and f not in ROBOT_FRAMES:
                    bad.append(f"state '{s.name}': {key} frame '{f}' is not a frame of the world")
        if bad:
            raise ComposedSkillError(f"composed skill '{self.name}': " + "; ".join(bad))

    def arguments(self, state: State | str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
        """A state's builder arguments with every $name resolved against the machine parameters."""
        s = self.state(state) if isinstance(state, str) else state
        raw = {**s.parameters, **(overrides or {})}
        return {k: self.resolve(v) for k, v in raw.items()}

    def resolve(self, v: Any) -> Any:
        if isinstance(v, str) and (m := _REF.match(v)):
            if self.parameters.get(m.group(1)) is None:
                raise ComposedSkillError(f"composed skill '{self.name}': parameter ${m.group(1)} is not bound")
            return self.parameters[m.group(1)]
        return v

    def atomic(self, state: State | str, overrides: dict[str, Any] | None = None) -> AtomicSkillSpec:
        """The state's atomic skill spec: its builder called with the resolved arguments."""
        s = self.state(state) if isinstance(state, str) else state
        args = {k: (Pose(**v) if isinstance(v, dict) and set(v) == {"xyz", "wxyz"} else v)
                for k, v in self.arguments(s, overrides).items() if v is not None}
        entry = ATOMIC_SKILLS[s.skill]
        if "name" in inspect.signature(entry.build).parameters:
            args["name"] = s.name
        try:
            return entry.build(**args)
        except (TypeError, ValueError) as exc:
            raise ComposedSkillError(f"composed skill '{self.name}', state '{s.name}': {exc}") from exc

    def timeout(self, state: State) -> float:
        return float(self.resolve(state.timeout))


def _refs(v: Any) -> list[str]:
    if isinstance(v, str) and (m := _REF.match(v)):
        return [m.group(1)]
    if isinstance(v, dict):
        return [r for x in v.values() for r in _refs(x)]
    if isinstance(v, list):
        return [r for x in v for r in _refs(x)]
    return []


def structural_problems(spec: ComposedSkillSpec) -> list[str]:
    """Everything wrong with a machine's structure, each naming the state, skill, event or parameter."""
    out: list[str] = []
    states = {s.name: s for s in spec.states}
    errors = {e.name for e in spec.error_states}
    names = [s.name for s in spec.states] + sorted(errors) + [spec.final]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        out.append(f"state name(s) {', '.join(dup)} used twice")
    if spec.initial not in states:
        out.append(f"initial state '{spec.initial}' is not a state")
    targets = set(states) | errors | {spec.final}
    for s in spec.states:
        entry = ATOMIC_SKILLS.get(s.skill)
        if entry is None:
            out.append(f"state '{s.name}': unknown skill '{s.skill}' (known: {', '.join(ATOMIC_SKILLS)})")
            continue
        unknown = sorted(set(s.parameters) - entry.arguments())
        if unknown:
            out.append(f"state '{s.name}': unknown parameter(s) {', '.join(unknown)} of skill '{s.skill}' "
                       f"(it takes {', '.join(sorted(entry.arguments()))})")
        missing = sorted(entry.required() - set(s.parameters))
        if missing:
            out.append(f"state '{s.name}': skill '{s.skill}' needs {', '.join(missing)}")
        for r in _refs(s.parameters) + _refs(s.timeout):
            if r not in spec.parameters:
                out.append(f"state '{s.name}': ${r} is not a parameter of the machine")
        if s.on_failure not in errors:
            out.append(f"state '{s.name}': on_failure '{s.on_failure}' is not an error state")
        for t in s.transitions:
            if t.event not in entry.events:
                out.append(f"state '{s.name}': skill '{s.skill}' raises no event '{t.event}' "
                           f"(it raises {', '.join(entry.events)})")
            if t.to not in targets:
                out.append(f"state '{s.name}': transition on '{t.event}' goes to unknown state '{t.to}'")
            elif t.event in entry.failures and t.to not in errors:
                out.append(f"state '{s.name}': failure event '{t.event}' must lead to an error state, not '{t.to}'")
            for a in t.actions:
                if a.type == "set_parameter":
                    tgt = states.get(a.state)
                    if tgt is None:
                        out.append(f"state '{s.name}': set_parameter names unknown state '{a.state}'")
                    elif tgt.skill in ATOMIC_SKILLS and a.parameter not in ATOMIC_SKILLS[tgt.skill].arguments():
                        out.append(f"state '{s.name}': set_parameter: '{a.parameter}' is not a parameter of "
                                   f"state '{a.state}' ({tgt.skill})")
                for r in _refs(a.value) + _refs(a.tool):
                    if r not in spec.parameters:
                        out.append(f"state '{s.name}': action ${r} is not a parameter of the machine")
            for r in _refs(t.guard.value if t.guard else None):
                if r not in spec.parameters:
                    out.append(f"state '{s.name}': guard value ${r} is not a parameter of the machine")
            if t.guard is not None and t.guard.variable not in spec.parameters and t.guard.variable not in EVENT_VALUES:
                out.append(f"state '{s.name}': guard variable '{t.guard.variable}' is neither an event value "
                           f"({', '.join(EVENT_VALUES)}) nor a machine parameter")
    if out:
        return out
    successors = {n: _successors(s) for n, s in states.items()}
    reached, todo = {spec.initial}, deque([spec.initial])
    while todo:
        for nxt in successors.get(todo.popleft(), ()):
            if nxt not in reached:
                reached.add(nxt)
                todo.append(nxt)
    for n in states:
        if n not in reached:
            out.append(f"state '{n}' is unreachable from '{spec.initial}'")
    if spec.final not in reached:
        out.append(f"the final state '{spec.final}' is unreachable from '{spec.initial}'")
    to_final = {spec.final}
    changed = True
    while changed:
        changed = False
        for n, succ in successors.items():
            if n not in to_final and succ & to_final:
                to_final.add(n)
                changed = True
    for n in states:
        if n in reached and n not in to_final:
            out.append(f"state '{n}' has no way out to the final state '{spec.final}'")
    return out


def _successors(s: State) -> set[str]:
    return {t.to for t in s.transitions} | {s.on_failure}


# the values every event carries, which guards may test (besides the machine's parameters)
# `visits`: how often the machine has entered this state in this attempt (1 on the first entry): a loop's counter
EVENT_VALUES = ("t", "duration", "attempt", "visits", "depth", "force_z")
