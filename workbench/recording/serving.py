"""The recording child's side (:mod:`workbench.recording.forked`): a
:class:`~workbench.recording.recorder.SessionRecorder` attached to a
:class:`~workbench.recording.mirror.MirrorSession`, fed message by message.

Per recording the child says exactly two things: its answer to ``open``, and then either its
answer to ``close`` or, as soon as something went wrong, ``("failed", message)`` (the
recording is then closed as far as it goes, and later messages for it are ignored).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import Any

from workbench.errors import WorkbenchError
from workbench.recording.mirror import Batch, MirrorSession, SessionStart

Answer = tuple[str, Any]


class Job:
    """One recording in the making."""

    def __init__(self, save: str, recording_id: str | None, name: str | None) -> None:
        from workbench.recording.recorder import SessionRecorder

        self.recorder = SessionRecorder.open(save=save, recording_id=recording_id, name=name)
        self.mirror: MirrorSession | None = None

    def attach(self, start: SessionStart) -> None:
        self.mirror = MirrorSession.of(start)
        self.recorder.attach(self.mirror)  # type: ignore[arg-type]

    def batch(self, batch: Batch) -> None:
        assert self.mirror is not None, "a batch before attach"
        self.mirror.apply(batch)

    def close(self, batch: Batch | None) -> None:
        if batch is not None:
            self.batch(batch)
        self.recorder.close()


class Serving:
    """The job under way, and what the messages (:data:`HANDLERS`) do to it."""

    def __init__(self) -> None:
        self.job: Job | None = None

    def handle(self, kind: str, payload: Any) -> Answer | None:
        """Act on one message; the answer to send, if any."""
        handler = HANDLERS.get(kind)
        if handler is None:
            return self._fail(f"the recording process got a message it does not know: {kind!r}")
        try:
            return handler(self, payload)
        except WorkbenchError as exc:
            return self._fail(str(exc))
        except Exception as exc:  # anything else: said, not a dead child
            return self._fail(f"the recording process failed: {type(exc).__name__}: {exc}")

    def _open(self, job: Any) -> Answer:
        self.abandon()  # a recording its parent left without closing
        self.job = Job(job.save, job.recording_id, job.name)
        return ("ok", None)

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
    "close": Serving._close}
"""What each kind of message does (:class:`~workbench.recording.forked.RecordingServer`)."""
