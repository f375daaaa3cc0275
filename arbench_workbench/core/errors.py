"""The exceptions and problem reports of the ARBench core."""
from __future__ import annotations

from dataclasses import dataclass


class AnnotationError(Exception):
    """A selection or annotation that cannot be made; the message says why, naming the part and element."""


@dataclass(frozen=True)
class Problem:
    """One finding of `validate` or `rebind`: severity is "error" or "warning"; object is a document object name."""

    severity: str
    object: str
    message: str

    def __str__(self) -> str:
        return "{}: {}: {}".format(self.severity, self.object, self.message)
