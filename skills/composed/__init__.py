"""Composed skills: state machines over atomic skills, as data (spec), a library of JSON machines, and drawings."""
from skills.composed.exceptions import ComposedSkillError
from skills.composed.library import get, load_json, load_spec, names
from skills.composed.spec import Action, ComposedSkillSpec, ErrorState, Guard, State, Transition

__all__ = ["Action", "ComposedSkillError", "ComposedSkillSpec", "ErrorState", "Guard", "State", "Transition", "get",
           "load_json", "load_spec", "names"]
