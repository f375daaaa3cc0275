"""Errors raised by the contact model."""
from __future__ import annotations


class ContactError(ValueError):
    """Bad contact-model input; the message names the part, frame or parameter at fault."""
