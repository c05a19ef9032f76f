"""The interpreter's exceptions."""

from __future__ import annotations


class InterpreterError(Exception):
    """Base of every error raised by the interpreter package."""
