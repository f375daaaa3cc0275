"""Errors of the atomic-skill layer."""


class SkillError(ValueError):
    """A skill spec that cannot run against this world: the message names the skill, frame or field."""
