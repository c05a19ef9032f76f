"""The recording options that `run`, `console` and `trial` share (typer annotations), and
the one call that turns them into a recorder."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from workbench.recording import DEFAULT_CONNECT_URL

if TYPE_CHECKING:
    from workbench.recording.recorder import SessionRecorder

SaveOption = Annotated[Path | None, typer.Option(
    "--save", help="Record the session to this Rerun file (.rrd).", metavar="FILE.rrd")]
SpawnOption = Annotated[bool, typer.Option(
    "--spawn", help="Stream the session to a new Rerun viewer.")]
ConnectOption = Annotated[str | None, typer.Option(
    "--connect", is_flag=False, flag_value=DEFAULT_CONNECT_URL, metavar="[URL]",
    help=f"Stream the session to a running Rerun viewer (default {DEFAULT_CONNECT_URL}).")]


def recorder_from_options(save: Path | None, spawn: bool, connect: str | None,
                          name: str | None = None) -> SessionRecorder | None:
    """A recorder for the options given, or None when none asks for one (raises
    ``RecordingError`` when a file can't be written or no viewer listens)."""
    if save is None and not spawn and connect is None:
        return None
    from workbench.recording.recorder import SessionRecorder, connect_url  # numpy: lazily

    return SessionRecorder.open(save=save, spawn=spawn,
                                connect=None if connect is None else connect_url(connect),
                                name=name)
