"""Errors of the executor."""


class ExecutionError(RuntimeError):
    """An execution that cannot start: the message names the task, machine or part."""


class ControlConflict(RuntimeError):
    """A control command that does not fit the execution's state (pause when paused, step when running...)."""
