"""Recording files on disk: which ones may be read, and how one is written so that an
interruption never leaves a broken or empty file under the name asked for.

Reading: only a regular file (not a device such as ``/dev/zero``, a pipe or a socket), not
empty, at most :data:`MAX_RECORDING_BYTES` long, that begins with a Rerun file header
(``RRF``). These checks read four bytes and never block, so a bad name is refused at once;
decoding what passes is left to a child process (:mod:`workbench.recording.isolated`).

Writing: rerun writes to ``NAME.partial.rrd`` beside the file asked for; when the recording
is closed (its footer written) the partial file is flushed to disk and renamed over
``NAME.rrd`` in one step. A run that is killed leaves ``NAME.rrd`` as it was (absent, or the
good recording of an earlier run) and its data in ``NAME.partial.rrd``, which ``replay`` and
``view`` still read up to its last whole message (a session recorded in a child process,
:mod:`workbench.recording.forked`, has the child close that file whole when the session's
process dies: :meth:`AtomicRecordingFile.leave`). While a run writes the partial file it holds
an exclusive lock on it, so two runs saving to the same name do not write one file at once.

Making the file durable at the end costs time in proportion to what is not yet on disk (about
7 ms for the 18 MB of a long session here); so while the session runs, each batch sent asks
a thread of the file's own to write what rerun has written so far to disk
(:meth:`AtomicRecordingFile.sync_soon`), and the last ``fsync`` has only the last batch left.
"""

from __future__ import annotations

import contextlib
import os
import stat
import threading
from pathlib import Path

from workbench.errors import RecordingError

MAX_RECORDING_BYTES = 4 * 1024**3
"""The largest recording ``replay`` and ``view`` read (4 GiB: about two days of a robot driving
without a stop, at some 200 bytes per recorded tick)."""

RRD_MAGIC = b"RRF"
"""A Rerun file begins with ``RRF`` and a format digit (``RRF2`` for rerun 0.41)."""

PARTIAL_SUFFIX = ".partial.rrd"


def check_readable(path: Path, max_bytes: int = MAX_RECORDING_BYTES) -> int:
    """The size in bytes of ``path`` when it may be read as a recording; otherwise
    :class:`RecordingError` with one line that names the file and says why not."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError:
        raise RecordingError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise RecordingError(f"{path}: is a directory, not a recording file") from None
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise RecordingError(f"{path}: is a directory, not a recording file")
        if not stat.S_ISREG(info.st_mode):
            raise RecordingError(f"{path}: not a regular file (a device, pipe or socket); "
                                 "a recording is read only from a regular file")
        if info.st_size == 0:
            raise RecordingError(f"{path}: empty file (0 bytes), not a recording")
        if info.st_size > max_bytes:
            raise RecordingError(f"{path}: {info.st_size} bytes, more than the "
                                 f"{max_bytes} bytes a recording may have")
        head = os.read(fd, len(RRD_MAGIC) + 1)
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    finally:
        os.close(fd)
    if not head.startswith(RRD_MAGIC):
        raise RecordingError(f"{path}: not a Rerun recording (it does not begin with a Rerun "
                             "file header)")
    return int(info.st_size)


def partial_path(target: Path) -> Path:
    """Where a recording for ``target`` is written until it is whole:
    ``run.rrd`` -> ``run.partial.rrd`` (``out.data`` -> ``out.data.partial.rrd``)."""
    stem = target.name[: -len(".rrd")] if target.name.endswith(".rrd") else target.name
    return target.with_name(stem + PARTIAL_SUFFIX)


class AtomicRecordingFile:
    """The partial file a recording is written to, and its renaming over the target.

    :meth:`open` checks that ``target`` can be written, creates and locks the partial file
    and returns it (give its :attr:`partial` to rerun's file sink); :meth:`commit` (after
    rerun has flushed and closed it) makes it durable and renames it to ``target``.
    """

    def __init__(self, target: Path) -> None:
        self.target = target
        self.partial = partial_path(target)
        self._fd: int | None = None
        self._syncer: threading.Thread | None = None
        self._sync_wanted = threading.Event()
        self._stopping = False

    @classmethod
    def open(cls, target: Path) -> AtomicRecordingFile:
        """Check ``target`` and take the partial file; :class:`RecordingError` when the
        recording cannot be saved there (a directory, no such directory, no permission,
        another run saving to the same name)."""
        out = cls(target)
        if target.is_dir():
            raise RecordingError(f"{target}: is a directory, not a recording file")
        parent = target.parent if str(target.parent) else Path(".")
        if not parent.is_dir():
            raise RecordingError(f"{target}: cannot save the recording: no directory {parent}")
        try:
            fd = os.open(out.partial, os.O_WRONLY | os.O_CREAT, 0o644)
        except OSError as exc:
            raise RecordingError(f"{target}: cannot save the recording: "
                                 f"{exc.strerror or exc}") from None
        if not _lock(fd):
            os.close(fd)
            raise RecordingError(f"{target}: another run is saving a recording to this name "
                                 f"now ({out.partial} is locked)")
        os.ftruncate(fd, 0)  # what a killed run left there; rerun writes it anew
        out._fd = fd
        return out

    @classmethod
    def adopt(cls, target: Path, fd: int) -> AtomicRecordingFile:
        """The partial file of ``target`` already opened and locked by another process,
        which sent its descriptor ``fd`` (:meth:`hand_over`): this one writes and commits
        it."""
        out = cls(target)
        out._fd = fd
        return out

    def fileno(self) -> int:
        """The partial file's descriptor (to send to the process that will write it)."""
        if self._fd is None:
            raise ValueError(f"{self.partial}: not open")
        return self._fd

    def hand_over(self) -> None:
        """Let go of the partial file once its descriptor went to another process (which
        holds the lock with it now): closed here, neither renamed nor deleted."""
        if self._fd is not None:
            fd, self._fd = self._fd, None
            os.close(fd)

    def sync_soon(self) -> None:
        """Have what was written so far go to disk, on a thread of its own (the caller does
        not wait; a request while one is under way is served when it ends), so that
        :meth:`commit` has little left to write."""
        if self._fd is None:
            return
        if self._syncer is None:
            self._syncer = threading.Thread(target=self._sync_loop, args=(self._fd,),
                                            name="recording-sync", daemon=True)
            self._syncer.start()
        self._sync_wanted.set()

    def _sync_loop(self, fd: int) -> None:
        while True:
            self._sync_wanted.wait()
            if self._stopping:
                return
            self._sync_wanted.clear()
            with contextlib.suppress(OSError):
                os.fdatasync(fd)

    def _stop_syncing(self) -> None:
        """End the sync thread (after the sync under way, if any)."""
        if self._syncer is not None:
            self._stopping = True
            self._sync_wanted.set()
            self._syncer.join()
            self._syncer = None

    def commit(self) -> None:
        """Flush the partial file to disk and rename it over the target; the lock goes
        with it. :class:`RecordingError` (the partial file kept) when the rename fails."""
        self._finish(rename=True)

    def leave(self) -> None:
        """Flush the partial file to disk and let go of it without renaming it (the run it
        recorded died: its data stays in the partial file, whole, and the target as it
        was)."""
        self._finish(rename=False)

    def _finish(self, *, rename: bool) -> None:
        if self._fd is None:
            return
        self._stop_syncing()
        fd, self._fd = self._fd, None
        try:
            with contextlib.suppress(OSError):
                os.fsync(fd)
            if not rename:
                return
            try:
                os.replace(self.partial, self.target)
            except OSError as exc:
                raise RecordingError(
                    f"{self.target}: could not put the recording in place "
                    f"({exc.strerror or exc}); it is in {self.partial}") from None
            _sync_directory(self.target.parent)
        finally:
            os.close(fd)

    def discard(self) -> None:
        """Give up the partial file without touching the target (nothing was recorded)."""
        if self._fd is None:
            return
        self._stop_syncing()
        fd, self._fd = self._fd, None
        with contextlib.suppress(OSError):
            self.partial.unlink()
        os.close(fd)


def _lock(fd: int) -> bool:
    """An exclusive, non-blocking lock on ``fd``; True when taken (or when the platform has
    no ``fcntl``)."""
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX
        return True
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return False
    return True


def _sync_directory(directory: Path) -> None:
    """Make a rename in ``directory`` durable (best effort)."""
    try:
        fd = os.open(directory if str(directory) else ".", os.O_RDONLY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(fd)
    finally:
        os.close(fd)
