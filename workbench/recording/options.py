"""The recording options that `run`, `console` and `trial` share (typer annotations), and
the one call that turns them into a recorder.

`--connect` is a flag (the local viewer) and `--connect-url URL` names another: typer 0.29
has no options with an optional value (its ``flag_value`` is deprecated and ignored, so
`--connect [URL]` would swallow the next option as the URL).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated, overload

import typer

from workbench.recording import DEFAULT_CONNECT_URL

if TYPE_CHECKING:
    from workbench.recording.forked import ForkedRecorder
    from workbench.recording.recorder import SessionRecorder
    from workbench.session import Session

SaveOption = Annotated[Path | None, typer.Option(
    "--save", help="Record the session to this Rerun file (.rrd).", metavar="FILE.rrd")]
SpawnOption = Annotated[bool, typer.Option(
    "--spawn", help="Stream the session to a new Rerun viewer.")]
ConnectOption = Annotated[bool, typer.Option(
    "--connect", help=f"Stream the session to the Rerun viewer running at "
                      f"{DEFAULT_CONNECT_URL} (another one: --connect-url).")]
ConnectUrlOption = Annotated[str | None, typer.Option(
    "--connect-url", metavar="URL",
    help="Stream the session to the Rerun viewer at URL (rerun+http://HOST:PORT/proxy, "
         "HOST:PORT or PORT).")]


@overload
def recorder_from_options(save: Path | None, spawn: bool, connect: bool | str | None,
                          name: str | None = None, connect_url: str | None = None,
                          session: None = None) -> SessionRecorder | None: ...


@overload
def recorder_from_options(save: Path | None, spawn: bool, connect: bool | str | None,
                          name: str | None = None, connect_url: str | None = None, *,
                          session: Session) -> SessionRecorder | ForkedRecorder | None: ...


def recorder_from_options(save: Path | None, spawn: bool, connect: bool | str | None,
                          name: str | None = None, connect_url: str | None = None,
                          session: Session | None = None
                          ) -> SessionRecorder | ForkedRecorder | None:
    """A recorder for the options given, or None when none asks for one (raises
    ``RecordingError`` when a file can't be written or no viewer listens). ``connect`` is
    the flag (True: the local viewer) or, for callers with their own option, a URL.
    Given the ``session`` it will record, a session saved to a file alone is recorded in a
    child process where it can be (:mod:`workbench.recording.forked`)."""
    url = connect_url or (connect if isinstance(connect, str) and connect else None) or (
        DEFAULT_CONNECT_URL if connect is True else None)
    if save is None and not spawn and url is None:
        return None
    if save is not None and session is not None:
        from workbench.recording.forked import forked_recorder_for

        forked = forked_recorder_for(save, session, viewer=spawn or url is not None, name=name)
        if forked is not None:
            return forked
    from workbench.recording.recorder import SessionRecorder
    from workbench.recording.sinks import connect_url as full_url

    return SessionRecorder.open(save=save, spawn=spawn,
                                connect=None if url is None else full_url(url), name=name)
