"""Slow commands through a noisy line, both dialects: how many arrive altered, lost, doubled,
and how often the link gives up. Simulated line time, not wall time.

The master is the real one (MasterLink and Feeder, as `SerialRobot` drives them: the FIFO fed
as room appears, GGET polled at 10 Hz); the robot is the real RobotServant over a robot
reduced to its FIFO and modes (tests/protocol_helpers.FifoRobot: it carries out one command
per 10 ms poll, honours LOGOFF, HOLD, MANUAL and CANCEL as the executive does, and records
what it carried out). Between them the in-memory line paced to 9600 baud damages bytes in
both directions: at "1%" a byte is flipped with p=0.5%, dropped 0.25%, preceded by a garbage
byte 0.25%, and one write in 500 stalls 30 ms; "5%" is five times that.

Commands are realistic: GO and STOP to poses within 5 m with headings up to 180 degrees,
GOREL by up to 3 m and 90 degrees, exits of 0.5..5 m, SPIN up to 180 degrees, VELOCITY
200..1000 mm/s. The session rides out failed status polls as SerialRobot does
(protocol/patience.py); after a give-up (a LinkFault that reaches the session) it carries on,
as one restarted would. Commands a CANCEL forged by line noise emptied out of the FIFO are
not sent again: the master's report of it (paper only) is what is measured.

What the robot carried out is aligned with what was sent by content and order (realistic
commands do not repeat), so that lost, doubled and altered are counted exactly over the whole
run; lost commands are split into those the master reported (a forged CANCEL it told the
session of: the robot's log of what each CANCEL emptied, reported within ``REPORTED_WITHIN_S``
of line time) and those lost silently. Noise reports are split into those with a CANCEL
that emptied work, those of a rest check with a command carried out altered (within
``ALTERED_WITHIN_S``), and false alarms (neither).

Run:  python benchmarks/bench_wire_noise.py [--commands 1000000] [--jobs 2] [--every 50000]
      [--trace FROM:TO]   (benchmarks/wire_trace.py: bytes and events of a stretch, stderr)
"""

from __future__ import annotations

import argparse
import bisect
import math
import sys
import time
from collections import Counter
from collections.abc import Callable, Hashable, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from benchmarks.wire_trace import Tracer
from protocol.dialect import dialect_named
from protocol.errors import LinkFault
from protocol.faults import FaultRates, MemoryLine, VirtualClock
from protocol.feeder import Feeder
from protocol.link import LinkConfig, MasterLink
from protocol.servant import RobotServant
from protocol.translate import to_packet
from robot import commands as c
from robot.errors import CommandRefused
from tests.protocol_helpers import FifoRobot

POLL_S = 0.1
"""The master's GGET poll period (SerialRobot's 10 Hz)."""


def rates_at(percent: float) -> FaultRates:
    """Byte damage of ``percent`` % per direction, half flips, a quarter each drops and
    insertions, and a 30 ms stall per 500 writes per percent."""
    p = percent / 100.0
    return FaultRates(flip=p / 2, drop=p / 4, insert=p / 4, delay=0.002 * percent,
                      delay_s=0.03)


def realistic(rng: np.random.Generator) -> c.Command:
    """One slow command with values a robot in a room meets (wire units exactly)."""
    kind = rng.random()

    def mm(limit: int) -> float:
        return float(rng.integers(-limit, limit + 1))

    def ddeg(limit: int) -> float:
        return math.radians(float(rng.integers(-limit, limit + 1)) / 10.0)

    if kind < 0.30:
        return c.Go(mm(5000), mm(5000), ddeg(1800), float(rng.integers(500, 5001)))
    if kind < 0.60:
        return c.GoRel(mm(3000), mm(3000), ddeg(900), mm(3000))
    if kind < 0.75:
        return c.Stop(mm(5000), mm(5000), ddeg(1800))
    if kind < 0.90:
        return c.Spin(ddeg(1800))
    return c.Velocity(float(rng.integers(200, 1001)))


ALTERED_WITHIN_S = 120.0
"""A rest check's report counts as one of an altered command when the robot carried out a
command altered this long before it at most (line time)."""
REPORTED_WITHIN_S = 2.0
"""A CANCEL's losses count as reported when the master reported a forged CANCEL this soon
after it (line time): the master finds it at its next exchanges."""


class CancelLog(FifoRobot):
    """FifoRobot that keeps, for every CANCEL that emptied work out of its FIFO, when (line
    time) and what."""

    def __init__(self, clock: Callable[[], float], **kwargs: int) -> None:
        super().__init__(**kwargs)
        self.clock = clock
        self.cancels: list[tuple[float, list[c.Command]]] = []
        self.done_at: list[float] = []

    def tick(self) -> None:
        done = len(self.done)
        super().tick()
        if len(self.done) > done:
            self.done_at.append(self.clock())

    def _fast(self, cmd: c.Command) -> None:
        if isinstance(cmd, c.Cancel) and self.fifo:
            self.cancels.append((self.clock(), list(self.fifo)))
        super()._fast(cmd)


@dataclass
class Outcome:
    """What one configuration measured."""

    dialect: str
    percent: float
    commands: int = 0
    line_s: float = 0.0
    wall_s: float = 0.0
    altered: int = 0
    lost_silent: int = 0
    lost_reported: int = 0
    doubled: int = 0
    extra: int = 0
    give_ups: int = 0
    give_up_reasons: Counter[str] = field(default_factory=Counter)
    missed_polls: int = 0
    noise_reports: list[float] = field(default_factory=list)
    noise_kinds: list[str] = field(default_factory=list)
    false_alarms: int = 0
    false_kinds: Counter[str] = field(default_factory=Counter)
    rest_altered: int = 0
    false_examples: list[str] = field(default_factory=list)
    forged: Counter[str] = field(default_factory=Counter)
    faults: dict[str, int] = field(default_factory=dict)
    examples: list[str] = field(default_factory=list)
    give_up_examples: dict[str, str] = field(default_factory=dict)
    lost_examples: list[tuple[int, c.Command]] = field(default_factory=list)

    def per_million(self, n: int) -> float:
        return 1e6 * n / max(1, self.commands)

    def per_hour(self, n: int) -> float:
        return 3600.0 * n / max(1e-9, self.line_s)


def run(dialect_name: str, percent: float, n: int, seed: int, every: int = 0,
        wall_s: float = 0.0, trace: tuple[int, int] | None = None) -> Outcome:
    """Feed ``n`` realistic slow commands through a line damaged at ``percent`` %; every
    ``every`` commands (0: never) print an interim line of what the robot has carried out.
    ``wall_s`` > 0: queue no more commands after that many seconds of wall time (the figures
    then cover the commands queued by then, all of them carried out and compared)."""
    dialect = dialect_named(dialect_name)
    clock = VirtualClock()
    robot = CancelLog(clock, capacity=32, work_polls=1)
    servant = RobotServant(robot, truth=False, dialect=dialect)

    def poll(data: bytes) -> bytes:
        out = servant.poll(data)
        robot.tick()
        return out

    line = MemoryLine(poll, np.random.default_rng([seed, 1]), rates_at(percent), baud=9600,
                      quiet=lambda: not robot.fifo and servant.end.state == "idle",
                      clock=clock)
    link = MasterLink(line.name, LinkConfig(dialect=dialect), port=line,  # type: ignore[arg-type]
                      clock=line.clock, sleep=line.sleep)
    feeder = Feeder(link, max_batch=16)
    rng = np.random.default_rng([seed, 2])
    out = Outcome(dialect_name, percent)
    sent: list[c.Command] = []
    t0 = time.perf_counter()
    next_poll = 0.0
    _keep_trying(link.command, c.Logon(), out)
    next_report = every
    tracer = None if trace is None else Tracer(trace, sent, robot, line, link)
    while len(sent) < n or feeder.pending() or feeder.unsettled:
        if tracer is not None:
            tracer.check()
        if every and len(robot.done) >= next_report:
            next_report += every
            print(_interim(out, robot, line.clock.t, time.perf_counter() - t0), flush=True)
        if wall_s and time.perf_counter() - t0 > wall_s:
            n = len(sent)
        while len(feeder.outbox) < 20 and len(sent) < n:
            cmd = realistic(rng)
            feeder.outbox.append(cmd)
            sent.append(cmd)
        try:
            if not feeder.step(refresh=True):
                line.sleep(0.01)
            if line.clock.t >= next_poll:
                next_poll = line.clock.t + POLL_S
                link.patience.read(link.pose)
        except LinkFault as fault:
            if tracer is not None:
                tracer.log(f"GIVE-UP {fault.reason}: {fault}")
            _gave_up(fault, robot, feeder, link, out)
        except CommandRefused as exc:  # a forged LOGOFF the master has not undone yet
            out.give_ups += 1
            out.give_up_reasons[type(exc).__name__] += 1
            _keep_trying(link.command, c.Logon(), out)
    while robot.fifo:
        line.sleep(0.1)
    out.commands = len(sent)
    out.line_s = line.clock.t
    out.wall_s = time.perf_counter() - t0
    out.faults = dict(link.stats.faults)
    out.missed_polls = link.patience.missed
    _compare(sent, robot, out)
    if tracer is not None:
        tracer.on = True
        tracer.log(f"lost silently (sent index, command): {out.lost_examples}")
        tracer.close()
    return out


def _interim(out: Outcome, robot: FifoRobot, line_s: float, wall_s: float) -> str:
    """Progress so far: carried out, give-ups, forged CANCELs that emptied work."""
    done = len(robot.done)
    return (f"  [{out.dialect} at {out.percent:g}%: {done:,} carried out in "
            f"{line_s / 3600:.2f} h of line time, {wall_s:.0f} s wall: give-ups "
            f"{out.give_ups} ({3600.0 * out.give_ups / max(1e-9, line_s):.1f} per hour), "
            f"CANCELs that emptied work {len(getattr(robot, 'cancels', []))}, reported "
            f"{len(out.noise_reports)}]")


def _keep_trying(action: object, cmd: c.Command, out: Outcome) -> None:
    for _ in range(100):
        try:
            action(cmd)  # type: ignore[operator]
            return
        except LinkFault as fault:
            out.give_ups += 1
            out.give_up_reasons[fault.reason] += 1
    raise RuntimeError("the link never recovered")


def _gave_up(fault: LinkFault, robot: FifoRobot, feeder: Feeder, link: MasterLink,
             out: Outcome) -> None:
    out.give_ups += 1
    out.give_up_reasons[fault.reason] += 1
    out.give_up_examples.setdefault(fault.reason, f"{fault!s} (at {link.now():.1f} s)")
    if fault.reason == "noise":  # reported: what the CANCEL emptied is not sent again
        out.noise_reports.append(link.now())
        out.noise_kinds.append("rest" if "the robot rests" in str(fault) else "C seen")
    if fault.reason in ("count", "noise"):  # the session starts again from what it reads
        link.ledger.expected = None
        link.ledger.trusted = None
        link.ledger.since_idle = 0
        link.ledger.course.lost()
    if not robot.logged_on:
        _keep_trying(link.command, c.Logon(), out)


def _compare(sent: list[c.Command], robot: CancelLog, out: Outcome) -> None:
    """Carried out against sent, aligned by content and order: lost (silently, or in a
    CANCEL the master reported), doubled, altered; the A commands the robot took from noise."""
    sent_keys = [to_packet(x) for x in sent]
    aligned = align(sent_keys, [to_packet(x) for x in robot.done], kind=_code)
    out.altered = len(aligned.altered)
    out.doubled = len(aligned.doubled)
    out.extra = len(aligned.extra)
    reported = {id(cmd) for when, cmds in robot.cancels for cmd in cmds
                if any(when <= t <= when + REPORTED_WITHIN_S for t in out.noise_reports)}
    reported_keys = {to_packet(cmd) for when, cmds in robot.cancels for cmd in cmds
                     if id(cmd) in reported}
    lost = [sent_keys[i] for i in aligned.lost]
    altered_at = sorted(robot.done_at[j] for _, j in aligned.altered)
    for t, kind in zip(out.noise_reports, out.noise_kinds, strict=True):
        if any(t - REPORTED_WITHIN_S <= when <= t for when, _ in robot.cancels):
            continue
        k = bisect.bisect_right(altered_at, t)
        if kind == "rest" and k and altered_at[k - 1] >= t - ALTERED_WITHIN_S:
            out.rest_altered += 1
        else:
            out.false_alarms += 1
            out.false_kinds[kind] += 1
            if len(out.false_examples) < 3:
                out.false_examples.append(f"{kind} at {t:.1f} s")
    out.lost_reported = sum(key in reported_keys for key in lost)
    out.lost_silent = len(lost) - out.lost_reported
    out.lost_examples = [(i, sent[i]) for i in aligned.lost
                         if sent_keys[i] not in reported_keys][:20]
    for i, j in aligned.altered[:4]:
        out.examples.append(f"{sent[i]} became {robot.done[j]}")
    for cmd in robot.fast:
        if not isinstance(cmd, c.Logon):
            out.forged[cmd.mnemonic] += 1


def _code(packet: Hashable) -> Hashable:
    return getattr(packet, "code", None)


@dataclass
class Alignment:
    """What the robot carried out against what was sent, aligned by content and order.

    ``lost``: indices into ``sent`` never carried out; ``doubled``: carried-out items equal
    to one matched just before (indices into what was carried out); ``altered``: pairs
    (sent index, carried-out index) of an item carried out in a sent item's place with other
    values; ``extra``: carried out, never sent, in no sent item's place."""

    matched: int = 0
    lost: list[int] = field(default_factory=list)
    doubled: list[int] = field(default_factory=list)
    altered: list[tuple[int, int]] = field(default_factory=list)
    extra: list[int] = field(default_factory=list)


RESYNC = 3
"""Items that must agree in a row for the alignment to pick up again after a difference."""


def align(sent: Sequence[Hashable], done: Sequence[Hashable], window: int = 64,
          kind: Callable[[Hashable], Hashable] | None = None) -> Alignment:
    """Align ``done`` (what the robot carried out, in order) with ``sent`` (what was queued,
    in order). Items are compared by value (wire packets). At a difference it looks up to
    ``window`` items ahead on both sides: ``sent`` resuming further on means items were lost;
    ``done`` resuming further on means the items skipped were doubled (each equal to one
    carried out within the last ``window`` matches: a resend) or came from nowhere; neither
    means one item was altered. (VELOCITY and SPIN values repeat over a long run, so only a
    recent equal item counts as the original of a double.) ``kind``: an item's type (a
    packet's code): an item altered right after lost ones is paired with the sent item of its
    own kind (lost GO, GOREL then an altered GOREL, not an altered GO then two lost GORELs)."""
    out = Alignment()
    last_match: dict[Hashable, int] = {}
    i = j = 0
    while i < len(sent) and j < len(done):
        if sent[i] == done[j]:
            last_match[sent[i]] = out.matched
            out.matched += 1
            i += 1
            j += 1
            continue
        skip_sent = _ahead(sent, i, done[j:j + RESYNC], window)
        skip_done = _ahead(done, j, sent[i:i + RESYNC], window)
        if skip_sent is not None and (skip_done is None or skip_sent <= skip_done):
            out.lost += range(i, i + skip_sent)
            i += skip_sent
        elif skip_done is not None:
            for k in range(j, j + skip_done):
                recent = out.matched - last_match.get(done[k], -10 * window) <= window
                (out.doubled if recent else out.extra).append(k)
            j += skip_done
        else:
            lost = _lost_before(sent, i, done, j, window, kind)
            out.lost += range(i, i + lost)
            out.altered.append((i + lost, j))
            i += lost + 1
            j += 1
    out.lost += range(i, len(sent))
    for k in range(j, len(done)):
        recent = out.matched - last_match.get(done[k], -10 * window) <= window
        (out.doubled if recent else out.extra).append(k)
    return out


def _lost_before(sent: Sequence[Hashable], i: int, done: Sequence[Hashable], j: int,
                 window: int, kind: Callable[[Hashable], Hashable] | None) -> int:
    """How many sent items from ``i`` on were lost before the one ``done[j]`` is an altered
    copy of: 0 when ``sent[i]`` is of its kind (or no kind is given), else the first k
    whose item is of its kind and after which the next RESYNC items agree."""
    if kind is None or kind(sent[i]) == kind(done[j]):
        return 0
    after = done[j + 1:j + 1 + RESYNC]
    for k in range(1, min(window, len(sent) - i - 1) + 1):
        if (kind(sent[i + k]) == kind(done[j])
                and list(sent[i + k + 1:i + k + 1 + len(after)]) == list(after)):
            return k
    return 0


def _ahead(items: Sequence[Hashable], start: int, want: Sequence[Hashable], window: int
           ) -> int | None:
    """How many items after ``start`` (1..window) the run ``want`` first appears, or None.
    A run of items, not one: a single VELOCITY or SPIN value recurs by chance nearby."""
    for k in range(1, min(window, len(items) - start - 1) + 1):
        if items[start + k] == want[0] and all(
                start + k + m < len(items) and items[start + k + m] == w
                for m, w in enumerate(want[1:], 1)):
            return k
    return None


def report(o: Outcome) -> str:
    forged = ", ".join(f"{k} {v}" for k, v in sorted(o.forged.items())) or "none"
    reasons = ", ".join(f"{k} {v}" for k, v in sorted(o.give_up_reasons.items())) or "none"
    lines = [
        f"{o.dialect} at {o.percent:g}%: {o.commands:,} commands in {o.line_s / 3600:.2f} h "
        f"of line time ({o.commands / o.line_s:.1f}/s; {o.wall_s:.0f} s wall)",
        f"  altered {o.altered} ({o.per_million(o.altered):.1f} per million), lost silently "
        f"{o.lost_silent}, lost and reported {o.lost_reported}, doubled {o.doubled}, "
        f"from nowhere {o.extra}",
        f"  give-ups {o.give_ups} ({o.per_hour(o.give_ups):.1f} per hour): {reasons}; "
        f"missed status polls ridden out {o.missed_polls} "
        f"({o.per_hour(o.missed_polls):.1f} per hour)",
        f"  A commands the robot took from noise: {forged}; noise reports "
        f"{len(o.noise_reports)}: {len(o.noise_reports) - o.false_alarms - o.rest_altered} "
        f"with a CANCEL that emptied work, {o.rest_altered} of a rest check with a command "
        f"carried out altered, {o.false_alarms} false alarms (neither; "
        + (", ".join(f"{k} {v}" for k, v in sorted(o.false_kinds.items())) or "none") + ")",
    ]
    lines += [f"  e.g. {e}" for e in o.examples]
    lines += [f"  first {k} give-up: {v}" for k, v in sorted(o.give_up_examples.items())]
    lines += [f"  lost silently: #{i} {cmd}" for i, cmd in o.lost_examples]
    lines += [f"  false alarm: {e}" for e in o.false_examples]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=1_000_000)
    parser.add_argument("--percent", default="1,5", help="damage levels, comma-separated")
    parser.add_argument("--dialects", default="paper,checked")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=2, help="processes")
    parser.add_argument("--every", type=int, default=0,
                        help="print an interim line every this many commands (0: never)")
    parser.add_argument("--wall-s", type=float, default=0.0,
                        help="queue no more commands after this many wall seconds per case "
                             "(0: never); the figures cover what was queued")
    parser.add_argument("--trace", default="",
                        help="FROM:TO: trace bytes and events to stderr while FROM..TO "
                             "commands are queued")
    args = parser.parse_args()
    trace = tuple(int(v) for v in args.trace.split(":")) if args.trace else None
    cases = [(d, float(p)) for p in args.percent.split(",") for d in args.dialects.split(",")]
    print(f"{args.commands:,} slow commands per case, 9600 baud, seed {args.seed}")
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run, d, p, args.commands, args.seed, args.every, args.wall_s,
                               trace)  # type: ignore[arg-type]
                   for d, p in cases]
        for future in futures:
            print(report(future.result()), flush=True)


if __name__ == "__main__":
    main()
