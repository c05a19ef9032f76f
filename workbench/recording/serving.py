"""The recording child's side (:mod:`workbench.recording.forked`): a
:class:`~workbench.recording.recorder.SessionRecorder` attached to a
:class:`~workbench.recording.mirror.MirrorSession`, fed message by message.

Per recording the child says exactly one thing: its answer to ``close`` or, as soon as
something went wrong (from ``open`` on), ``("failed", message)`` (the recording is then
closed as far as it goes, under its partial name, and later messages for it are ignored).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from workbench.errors import RecordingError, WorkbenchError
from workbench.recording.mirror import Batch, MirrorSession, SessionStart

Answer = tuple[str, Any]


class Job:
    """One recording in the making."""

    def __init__(self, save: str, fd: int, recording_id: str | None, name: str | None
                 ) -> None:
        from workbench.recording.files import AtomicRecordingFile
        from workbench.recording.recorder import SessionRecorder

        file = AtomicRecordingFile.adopt(Path(save), fd)
        try:
            self.recorder = SessionRecorder.open(file=file, recording_id=recording_id,
                                                 name=name)
        except BaseException:
            file.discard()
            raise
        self.mirror: MirrorSession | None = None

    def attach(self, start: SessionStart) -> None:
        self.mirror = MirrorSession.of(start)
        self.recorder.attach(self.mirror)  # type: ignore[arg-type]

    def batch(self, batch: Batch) -> None:
        assert self.mirror is not None, "a batch before attach"
        self.mirror.apply(batch)

    def close(self, batch: Batch | None) -> None:
        if batch is not None and self.mirror is not None:
            self.mirror.apply(batch, step=False)  # sent by close's own flush
        self.recorder.close()


class Serving:
    """The job under way, and what the messages (:data:`HANDLERS`) do to it."""

    def __init__(self) -> None:
        self.job: Job | None = None
        self._fds: list[int] = []  # those of the message being handled

    def handle(self, kind: str, payload: Any, fds: list[int]) -> Answer | None:
        """Act on one message (``fds``: the file descriptors it came with, taken over); the
        answer to send, if any."""
        handler = HANDLERS.get(kind)
        if handler is None or (fds and kind != "open"):
            for fd in fds:
                os.close(fd)
            return self._fail(f"the recording process got a message it does not know: {kind!r}")
        self._fds = fds
        try:
            return handler(self, payload)
        except WorkbenchError as exc:
            return self._fail(str(exc))
        except Exception as exc:  # anything else: said, not a dead child
            return self._fail(f"the recording process failed: {type(exc).__name__}: {exc}")
        finally:
            for fd in self._fds:  # what the handler did not take
                os.close(fd)
            self._fds = []

    def _open(self, job: Any) -> None:
        """A new recording, to the partial file that came with the message (opened and
        locked by the session)."""
        self.abandon()  # a recording its parent left without closing
        if len(self._fds) != 1:
            raise RecordingError(f"{job.save}: the recording's file did not come with it")
        self.job = Job(job.save, self._fds.pop(), job.recording_id, job.name)

    def _attach(self, start: SessionStart) -> None:
        if self.job is not None:
            self.job.attach(start)

    def _batch(self, batch: Batch) -> None:
        if self.job is not None:
            self.job.batch(batch)

    def _close(self, batch: Batch | None) -> Answer | None:
        job, self.job = self.job, None
        if job is None:  # it failed, and said so
            return None
        job.close(batch)
        return ("ok", None)

    def _abandon(self, _: None) -> None:
        """The session gave this recording up: closed as far as it goes, not answered."""
        self.abandon()

    def _fail(self, message: str) -> Answer:
        self.abandon()
        return ("failed", message)

    def abandon(self) -> None:
        """Close the recording under way, if any, with what it has, under its partial name
        (best effort): its session went away without closing it (the session's process
        died, or a new recording began), so the file ends at the last batch it was sent,
        whole, and the file asked for stays as it was (``workbench.recording.files``)."""
        job, self.job = self.job, None
        if job is not None:
            with contextlib.suppress(Exception):  # nothing more to tell anyone
                job.recorder.close(keep_partial=True)


HANDLERS: dict[str, Callable[[Serving, Any], Answer | None]] = {
    "open": Serving._open, "attach": Serving._attach, "batch": Serving._batch,
    "close": Serving._close, "abandon": Serving._abandon}
"""What each kind of message does (:class:`~workbench.recording.forked.RecordingServer`)."""
