"""The protocol package's exceptions."""

from __future__ import annotations


class ProtocolError(Exception):
    """Base of every error raised by the protocol package."""
