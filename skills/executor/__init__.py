"""The executor: a plan's composed-skill machines run one after the other on the simulated cell, with
pause/resume/step/abort, a record stream (events, 50 Hz samples, status) and recovery through a callback."""
from skills.executor.control import Control
from skills.executor.exceptions import ControlConflict, ExecutionError
from skills.executor.executor import (ExecutionTask, Executor, Failure, Recovery, TaskOutcome, replay,
                                      state_sequence)
from skills.executor.records import FINAL_STATUSES, STATUSES, JsonLinesSink, RecordStream, read_json_lines

__all__ = ["Control", "ControlConflict", "ExecutionError", "ExecutionTask", "Executor", "FINAL_STATUSES", "Failure",
           "JsonLinesSink", "Recovery", "RecordStream", "STATUSES", "TaskOutcome", "read_json_lines", "replay",
           "state_sequence"]
