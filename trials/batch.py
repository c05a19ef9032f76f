"""Many runs at once: the lockstep kernel (``trials.lockstep_runs``: every run of a maneuver
in one numpy fleet) where it covers the job and pays, else scalar robots on a process pool
over the machine's cores (``engine``, :data:`trials.lockstep_runs.ENGINES`).

Each run draws only from its own Generator (seeded by (seed, maneuver, run index)), so the
results do not depend on the engine, on how runs are split over workers or in which order
they finish. Telemetry is kept only for the first ``record_first`` runs of each job (the
runs whose trajectories are plotted or recorded); the rest run with ``record=False``.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from dataclasses import dataclass
from types import TracebackType
from typing import Any

from robot.profile import RobotProfile
from robot.sonar import Obstacles
from trials.maneuvers import load_maneuver
from trials.simrun import MAX_RUN_S, RunResult, run_sim

Progress = Callable[[int, int], None]
"""progress(runs_done, runs_total), called in the calling process."""

SERIAL_BELOW = 16
"""Jobs with fewer runs in all than this run in the calling process (no pool start-up)."""


@dataclass(frozen=True)
class Job:
    """``n`` runs of one maneuver on one profile; ``label`` names the job in the results."""

    label: str
    profile: RobotProfile
    maneuver: str
    n: int
    seed: int
    record_first: int = 0
    obstacles: Obstacles | None = None  # what the sonar sees, in the maneuver's frame
    max_s: float = MAX_RUN_S  # simulated seconds a run may wait for rest before it fails
    driven_m: float = 0.0  # metres the robot's wheels rolled before run 0 (wear)
    run_m: float = 0.0  # metres they roll in each run: run i starts at driven_m + i * run_m

    def driven_before(self, i: int) -> float:
        """Metres the wheels rolled before run ``i`` of this job (``robot.wear``)."""
        return self.driven_m + i * self.run_m


def _run_chunk(job: Job, start: int, stop: int) -> list[tuple[str, list[RunResult]]]:
    maneuver = load_maneuver(job.maneuver)
    return [(job.label, [run_sim(job.profile, maneuver, job.seed, i,
                                 record=i < job.record_first, obstacles=job.obstacles,
                                 max_s=job.max_s, driven_m=job.driven_before(i))
                         for i in range(start, stop)])]


def default_workers() -> int:
    """Worker processes: one per core the process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _chunks(jobs: Sequence[Job], workers: int) -> list[tuple[Job, int, int]]:
    total = sum(j.n for j in jobs)
    size = max(1, min(250, total // (workers * 6) or 1))
    out = []
    for job in jobs:
        for start in range(0, job.n, size):
            out.append((job, start, min(job.n, start + size)))
    return out


PR_SET_PDEATHSIG = 1
"""prctl option: the signal this process gets when its parent dies (Linux)."""

HELD_SIGNALS: frozenset[int] = frozenset(
    int(getattr(signal, name)) for name in ("SIGINT", "SIGTERM", "SIGHUP")
    if hasattr(signal, name))
"""Signals held back while the pool forks its workers (:func:`_signals_held`)."""


@contextlib.contextmanager
def _signals_held() -> Iterator[None]:
    """Hold Ctrl-C, SIGTERM and SIGHUP back within the block; one that came is acted on as
    the block ends. A fork runs the parent's after-fork hooks (logging's lock release), and
    Python prints and swallows an exception raised there: a SIGTERM turned KeyboardInterrupt
    that landed in one was lost and the trial ran on. Held, it arrives in ordinary code. The
    workers inherit the held mask and release it themselves (:func:`_worker_start`). Does
    nothing where ``pthread_sigmask`` is missing."""
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not POSIX
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, HELD_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _worker_start(parent_pid: int) -> None:
    """In each worker, first: Ctrl-C is the parent's to handle (a terminal sends it to every
    process of the group; a worker would print a traceback), SIGTERM ends the worker at once
    (the handler a fork inherits would turn it into a traceback too), and on Linux the worker
    is sent SIGTERM when its parent dies, however it dies, so that no worker runs on for
    good. The worker is forked with those signals held (:func:`_signals_held`); it lets them
    through once its own handlers are in place, so one sent meanwhile acts as these say."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if hasattr(signal, "SIGHUP"):
        signal.signal(signal.SIGHUP, signal.SIG_DFL)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, HELD_SIGNALS)
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
            if os.getppid() != parent_pid:  # the parent died before prctl: go too
                os._exit(1)


class WorkerPool(ProcessPoolExecutor):
    """A process pool whose workers end with the work: leaving its ``with`` block on an
    exception (Ctrl-C, SIGTERM as KeyboardInterrupt, an error) ends the workers at once
    instead of waiting for what they are running and what is queued. Its workers are forked
    (within :meth:`submit`) with the ending signals held, so none is lost in a fork."""

    def submit(self, fn: Callable[..., Any], /, *args: Any, **kwargs: Any) -> Future[Any]:
        with _signals_held():
            return super().submit(fn, *args, **kwargs)

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> bool | None:
        if exc_type is not None:
            self.terminate()
            return None
        return super().__exit__(exc_type, exc, tb)

    def terminate(self) -> None:
        """Drop the queued work, end every worker (SIGTERM) and wait for them to go."""
        processes = list((getattr(self, "_processes", None) or {}).values())
        self.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            with contextlib.suppress(OSError, AttributeError, ValueError):
                process.terminate()
        for process in processes:
            with contextlib.suppress(OSError, AttributeError, ValueError, AssertionError):
                process.join(timeout=5.0)
        # Wait for the pool's manager thread to close its wake-up pipe now: left running, it
        # may close the pipe while the interpreter's exit hook writes to it (CPython 3.11:
        # "OSError: Bad file descriptor" in threading._shutdown after a Ctrl-C).
        manager = getattr(self, "_executor_manager_thread", None)
        if manager is not None:
            manager.join(timeout=5.0)


def make_pool(workers: int | None = None) -> WorkerPool:
    """A process pool to reuse over many :func:`run_jobs` calls (fork where available); its
    workers leave Ctrl-C to the parent and end when the parent does (:class:`WorkerPool`)."""
    method = "fork" if "fork" in multiprocessing.get_all_start_methods() else None
    return WorkerPool(max_workers=workers or default_workers(),
                      mp_context=multiprocessing.get_context(method),
                      initializer=_worker_start, initargs=(os.getpid(),))


def run_jobs(jobs: Sequence[Job], *, workers: int | None = None,
             progress: Progress | None = None, pool: ProcessPoolExecutor | None = None,
             engine: str = "auto") -> dict[str, list[RunResult]]:
    """Run every job; results by job label, each list in run order. ``pool``: an executor
    from :func:`make_pool` to use instead of starting one. ``engine``: ``auto`` (the kernel
    where it covers the maneuver and pays), ``scalar`` or ``batch``
    (:func:`trials.lockstep_runs.split_jobs`)."""
    from trials.lockstep_runs import pieces, run_piece, split_jobs, twin_jobs

    labels = [j.label for j in jobs]
    if len(set(labels)) != len(labels):
        raise ValueError("job labels must be unique")
    workers = default_workers() if workers is None else max(1, workers)
    kernel_jobs, scalar_jobs = split_jobs(jobs, engine)
    tasks: list[tuple[Callable[..., list[tuple[str, list[RunResult]]]], tuple[object, ...]]]
    simulated, twins = twin_jobs(kernel_jobs)  # runs of the same simulation: run once
    tasks = [(run_piece, (piece, {j.label: twins[j.label] for j, _, _ in piece
                                  if j.label in twins}))
             for piece in pieces(simulated, workers)]
    tasks += [(_run_chunk, (job, start, stop)) for job, start, stop in _chunks(scalar_jobs,
                                                                             workers)]
    total = sum(j.n for j in jobs)
    results: dict[str, list[RunResult]] = {j.label: [] for j in jobs}
    done = 0

    def take(parts: list[tuple[str, list[RunResult]]]) -> None:
        nonlocal done
        for label, runs in parts:
            results[label].extend(runs)
            done += len(runs)
        if progress:
            progress(done, total)

    scalar_runs = sum(j.n for j in scalar_jobs)
    serial = len(tasks) <= 1 or (pool is None and (workers == 1 or (
        not kernel_jobs and scalar_runs < SERIAL_BELOW)))
    if serial:
        for fn, args in tasks:
            take(fn(*args))
    else:
        for job in jobs:  # parse in the parent once: forked workers inherit the cache
            load_maneuver(job.maneuver)
        own = pool is None
        executor = make_pool(workers) if pool is None else pool
        pending: set[Any] = set()
        try:
            pending = {executor.submit(fn, *args) for fn, args in tasks}
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    take(fut.result())
        except BaseException:
            if own and isinstance(executor, WorkerPool):
                executor.terminate()  # Ctrl-C, SIGTERM: the workers go now, not when done
            else:
                for fut in pending:
                    fut.cancel()
            raise
        if own:
            executor.shutdown(cancel_futures=True)
    for runs in results.values():
        runs.sort(key=lambda r: r.run)
    return results
