"""The workbench package's exceptions; the CLI turns them into messages and exit codes."""

from __future__ import annotations


class WorkbenchError(Exception):
    """Base of every error raised by the workbench package."""


class UsageError(WorkbenchError):
    """A command-line option or argument is wrong; the message names it."""


class LayoutError(WorkbenchError):
    """A workspace layout file is malformed; the message gives its place in the file."""


class RecordingError(WorkbenchError):
    """A recording could not be written, read or viewed."""
