"""Errors of the composed-skill layer."""


class ComposedSkillError(ValueError):
    """A composed skill that cannot load, bind or run: the message names the machine, state, event or frame."""
