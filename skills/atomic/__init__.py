"""Atomic skills: declarative specs, the skill library, and the runner that executes one in the sim."""
from skills.atomic.exceptions import SkillError
from skills.atomic.runner import LOG_COLUMNS, SkillResult, SkillRunner
from skills.atomic.spec import AtomicSkillSpec, FrameRef

__all__ = ["AtomicSkillSpec", "FrameRef", "LOG_COLUMNS", "SkillError", "SkillResult", "SkillRunner"]
