"""Memory and session time of a program that polls a robot for an hour of session time.

    python benchmarks/bench_session_memory.py [--hours 1] [--save FILE.rrd]

The program is issue 14's: ``LOGON 1`` / ``10 GGET 1`` / ``GOTO 10`` (the natural way to
wait for a robot), on a simulated robot, run through `workbench run`'s own code
(``workbench.runner.make_session``, ``workbench.running.carry_out``) until ``--max-s``
stops it. Prints the resident memory (RSS, from /proc) after the first minute of session
time and at the end, their ratio (target: within 10%), the RSS at every tenth of the run and
the ratio of the end to the half-way mark (growth in the steady state: a buffer that fills
once in the first wall seconds shows in the first ratio, a leak in both), the GGET replies the
program got, and the session seconds per wall second. Each GGET takes the time its exchange takes at
9600 baud (``protocol.line_time``: 16.5 ms, which ends at the robot's second 10 ms tick), so
an hour of session time is 180,000 replies.
With ``--save`` the session is recorded too (the recorder's memory then counts).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

POLL = "LOGON 1\n10 GGET 1\nGOTO 10\n"
FIRST_S = 60.0
"""Session time at which the first RSS is read (everything is warmed up by then)."""


def rss_mb() -> float:
    """This process's resident memory now, MB (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/statm") as fh:
            pages = int(fh.read().split()[1])
    except OSError:
        return 0.0
    return pages * os.sysconf("SC_PAGE_SIZE") / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--hours", type=float, default=1.0, help="session hours to run")
    parser.add_argument("--save", type=Path, default=None, help="also record to this .rrd")
    args = parser.parse_args()
    os.environ.setdefault("RERUN_ANALYTICS", "false")

    from workbench.programs import load_program
    from workbench.runner import make_session
    from workbench.running import Replies, carry_out

    max_s = args.hours * 3600.0
    with tempfile.TemporaryDirectory() as tmp:
        program = Path(tmp) / "poll.rob"
        program.write_text(POLL)
        session = make_session([], profile="ideal", seed=0, max_s=max_s,
                               record=args.save is not None)
        replies = Replies()
        session.listeners.append(replies)
        first: dict[str, float] = {}
        tenths: list[float] = []  # RSS, MB, at each tenth of max_s

        def sample(s: object) -> None:
            if not first and session.now_s >= FIRST_S:
                first.update(rss_mb=rss_mb(), wall=time.perf_counter())
            if session.now_s >= (len(tenths) + 1) * max_s / 10.0:
                tenths.append(rss_mb())

        session.step_hooks.append(sample)
        recorder = None
        if args.save is not None:
            from workbench.recording.recorder import SessionRecorder

            recorder = SessionRecorder.open(save=args.save, name="poll")
            recorder.attach(session)
        start = time.perf_counter()
        failure = carry_out(session, load_program(program))
        wall = time.perf_counter() - start
        end_rss = rss_mb()
        if recorder is not None:
            recorder.close()
    print(f"polling loop, {args.hours:g} h of session time: ended with: {failure}")
    print(f"  session time {session.now_s:.1f} s in {wall:.1f} s wall "
          f"({session.now_s / wall:.0f}x real time), {replies.total} GGET replies "
          f"({replies.total / session.now_s:.1f} per session second)")
    print(f"  RSS after {FIRST_S:g} s of session time {first.get('rss_mb', 0.0):.1f} MB, "
          f"at the end {end_rss:.1f} MB: ratio {end_rss / first.get('rss_mb', end_rss):.3f} "
          "(target <= 1.10)")
    if len(tenths) >= 5:
        half = tenths[4]
        print(f"  RSS at each tenth: {' '.join(f'{m:.1f}' for m in tenths)} MB; "
              f"end / half-way {end_rss / half:.3f}")
    print(f"  load: {os.getloadavg()[0]:.2f} (1-minute average)")


if __name__ == "__main__":
    main()
