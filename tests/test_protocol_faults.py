"""Line faults between master and robot, in memory and virtual time (seeded numpy Generator):
bit flips, dropped bytes, inserted garbage, stalls and a line that vanishes, in both dialects.

The figures of the long run (fault seed 1, printed by the test with ``-s``): paper, 10,020
exchanges carrying 5,874 slow commands over 175,924 bytes of which 899 bit-flipped, 459
dropped, 467 garbage bytes inserted, 57 stalls; the master saw 906 faults, made 2,080
resends, settled 10 lost ACKs by the accepted count. checked, 10,013 exchanges carrying 7,274
slow commands (its receipts prove delivery without a count read), 165 lost ACKs settled. In
both every command was carried out once, in order, none altered in this run (the benchmark
measures how often the 8-bit sum lets one through: benchmarks/bench_wire_noise.py).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from protocol.dialect import CHECKED, PAPER, Dialect
from protocol.emulator import Emulator
from protocol.errors import LinkFault, NotSupported
from protocol.faults import FaultRates, MemoryLine
from protocol.feeder import Feeder
from protocol.servant import RobotServant
from protocol.translate import to_packet
from robot import commands as c
from robot.errors import FifoFull, WrongMode
from robot.profile import load_profile
from robot.sim import SimRobot
from robot.status import Status
from tests.protocol_helpers import BOTH, FifoRobot, fifo_line, master

ONE_PERCENT = FaultRates(flip=0.005, drop=0.0025, insert=0.0025, delay=0.002, delay_s=0.03)
"""1% of bytes damaged in each direction (half bit flips, a quarter drops, a quarter
inserted garbage), and one write in 500 stalls the line by 30 ms."""


@BOTH
def test_ten_thousand_exchanges_at_one_percent_corruption_lose_and_double_nothing(
        dialect: Dialect) -> None:
    robot, servant, line = fifo_line(1, ONE_PERCENT, dialect)
    link = master(line, dialect, attempts=8)
    feeder = Feeder(link, max_batch=8)
    link.command(c.Logon())
    sent: list[c.Command] = []
    i = 0
    while link.stats.exchanges < 10_000:
        while len(feeder.outbox) < 20:
            cmd = [c.Go(float(i), 0.0, 0.0, 0.0), c.Spin(0.001 * i),
                   c.Velocity(200.0 + i % 800)][i % 3]
            feeder.outbox.append(cmd)
            sent.append(cmd)
            i += 1
        feeder.step(refresh=True)
        link.pose()
    while feeder.outbox or feeder.unsettled:
        feeder.step(refresh=True)
        line.sleep(0.05)
    while robot.fifo:
        line.sleep(0.1)
    faults = line.faults
    stats = link.stats
    print(f"exchanges={stats.exchanges} slow={len(sent)} resends={stats.resends} "
          f"faults_seen={stats.faults} naks={stats.naks} lost_acks={stats.lost_acks} "
          f"false_acks={stats.false_acks} injected: flips={faults.flips} drops={faults.drops} "
          f"inserts={faults.inserts} stalls={faults.delays} of {faults.bytes} bytes; "
          f"robot NAKed {servant.stats.rejected}, dropped {servant.stats.abandoned} half packets; "
          f"virtual time {line.clock.t:.0f} s")
    # the line really was bad, and the master really had to work
    assert faults.flips + faults.drops + faults.inserts > 0.008 * faults.bytes
    assert stats.resends > 500
    assert sum(stats.faults.values()) > 500
    # every command carried out exactly once, in order: nothing lost, nothing doubled
    assert len(robot.done) == len(sent) == stats.delivered
    assert [type(x) for x in robot.done] == [type(x) for x in sent]
    # values: the paper's checksum is an 8-bit sum, blind to two damaged bytes whose changes
    # cancel (a flip up and a flip down of the same bit, a drop and an equal inserted byte);
    # benchmarks/bench_protocol.py measures how often (docs/protocol.md); the CRC-16 of the
    # checked dialect lets none through
    altered = [(k, a, b) for k, (a, b) in enumerate(zip(sent, robot.done, strict=True))
               if to_packet(a) != to_packet(b)]
    print(f"altered values passed by the {dialect.check.name}: {len(altered)} of {len(sent)}: "
          f"{altered}")
    assert len(altered) <= (len(sent) // 1000 if dialect is PAPER else 0)


@BOTH
def test_a_full_fifo_is_refused_with_the_reason(dialect: Dialect) -> None:
    robot, servant, line = fifo_line(2, FaultRates(), dialect)
    robot.work_polls = 10**9  # a robot that is stuck: its FIFO never drains
    link = master(line, dialect)
    link.command(c.Logon())
    link.deliver([c.Spin(0.1)] * 8)
    with pytest.raises(FifoFull, match="memory://robot: SPIN refused by the robot: FIFO full"):
        link.deliver([c.Spin(0.1)])
    assert len(robot.fifo) + len(robot.done) == 8
    # checked knows the room and refuses up front; paper learns it from two CANs
    assert servant.stats.refused == (0 if dialect is CHECKED else 2)


@BOTH
def test_slow_commands_before_logon_are_refused_as_wrong_mode(dialect: Dialect) -> None:
    _, _, line = fifo_line(3, FaultRates(), dialect)
    link = master(line, dialect)
    with pytest.raises(WrongMode, match="not logged on"):
        link.command(c.Go(0.0, 0.0, 0.0, 0.0))


def silent_line(answer: object, name: str) -> MemoryLine:
    return MemoryLine(answer, np.random.default_rng(0), name=name)  # type: ignore[arg-type]


@pytest.mark.parametrize(("answer", "reason", "words"), [
    (lambda data: b"", "no-echo", "GGET: no echo after 3 attempts"),
    (lambda data: b"?" * len(data), "wrong-echo", "GGET: wrong echo after 3 attempts"),
])
def test_a_robot_that_never_answers_or_answers_the_wrong_byte_is_a_link_fault(
        answer: object, reason: str, words: str) -> None:
    line = silent_line(answer, "memory://broken")
    link = master(line, attempts=3, echo_timeout_s=0.1, resync_s=0.1)
    with pytest.raises(LinkFault, match=f"memory://broken: {words}") as info:
        link.pose()
    assert info.value.reason == reason
    assert info.value.port == "memory://broken"
    # the failure came within the link's own timeouts: 3 x (echo timeout + resync)
    assert line.clock.t <= 3 * (0.1 + 0.1) + 0.1


def test_a_robot_that_vanishes_mid_packet_is_a_closed_port() -> None:
    robot = FifoRobot()
    servant = RobotServant(robot, truth=False)
    lines: list[MemoryLine] = []

    def poll(data: bytes) -> bytes:
        out = servant.poll(data)
        if data[:1] in (b"G", b"X"):  # the robot echoes GO (or its RUN), then the cable goes
            lines[0].close()
        return out

    line = MemoryLine(poll, np.random.default_rng(0), name="memory://vanishing")
    lines.append(line)
    link = master(line)
    link.command(c.Logon())
    with pytest.raises(LinkFault, match="memory://vanishing: GO: port closed") as info:
        link.command(c.Go(1000.0, 0.0, 0.0, 0.0))
    assert info.value.reason == "port-closed"
    assert robot.accepted == 0


def test_a_reply_byte_lost_after_the_robot_accepted_does_not_double_the_command() -> None:
    robot = FifoRobot()
    servant = RobotServant(robot, truth=False)
    eaten = []

    def poll(data: bytes) -> bytes:
        out = servant.poll(data)
        if out == b"\x06" and robot.accepted == 1 and not eaten:
            eaten.append(out)  # the first ACK for a slow command is lost on the way back
            return b""
        return out

    line = MemoryLine(poll, np.random.default_rng(0))
    link = master(line)
    link.command(c.Logon())
    link.command(c.Velocity(300.0))
    assert eaten and robot.accepted == 1
    assert link.stats.lost_acks == 1 and link.stats.resends == 0


@BOTH
def test_a_robot_without_the_true_pose_query_reports_not_supported(dialect: Dialect) -> None:
    _, _, line = fifo_line(4, FaultRates(), dialect)
    link = master(line, dialect)
    with pytest.raises(NotSupported, match=r"memory://robot: Y \(true pose\): not supported"):
        link.truth()
    assert link.pose().status_word & Status.IDLE


@BOTH
def test_the_square_over_a_noisy_line_ends_where_the_in_process_robot_ends(
        dialect: Dialect) -> None:
    profile = load_profile("paper")
    program = [c.Logon(), c.Go(1000.0, 0.0, 0.0, -200.0),
               *[c.GoRel(0.0, 1000.0, math.pi / 2, -200.0)] * 3,
               c.Stop(0.0, 0.0, -math.pi / 2)]
    local = SimRobot(profile, np.random.default_rng([5, 1]))
    for cmd in program:
        local.submit(cmd)
    local.run_until_idle()

    emulator = Emulator(SimRobot(profile, np.random.default_rng([5, 1])), dialect=dialect)
    line = MemoryLine(emulator.poll, np.random.default_rng(11), ONE_PERCENT)
    link = master(line, dialect, attempts=8)
    link.command(program[0])
    link.deliver(program[1:])
    while not emulator.sim.executive.is_idle:  # type: ignore[attr-defined]
        line.sleep(0.5)
    if dialect is CHECKED:  # the true pose through Y
        true_pose, est_pose, _ = link.truth()
    else:  # the paper dialect cannot tell: look at the emulator itself
        true_pose = emulator.sim.true_pose  # type: ignore[attr-defined]
        est_pose = emulator.sim.estimated_pose  # type: ignore[attr-defined]
    assert true_pose == pytest.approx(local.true_pose, abs=1e-3)
    assert est_pose == pytest.approx(local.estimated_pose, abs=1e-3)
    assert emulator.ticks == round(local.time_s / profile.timing.control_period_s)


def test_a_line_that_vanishes_at_a_set_time_is_a_closed_port_at_the_next_exchange() -> None:
    _, _, line = fifo_line(6, FaultRates(close_after_s=0.5))
    link = master(line)
    polls = 0
    with pytest.raises(LinkFault, match="memory://robot: GGET: port closed") as info:
        while True:
            link.pose()
            polls += 1
    assert info.value.reason == "port-closed"
    assert polls > 10 and line.clock.t >= 0.5
    assert link.stats.resends == 0  # a closed port is not retried


@BOTH
def test_skipping_a_quiet_robot_s_polls_changes_nothing_the_line_carries(
        dialect: Dialect) -> None:
    """MemoryLine(quiet=...) counts, without running, the polls of a robot with nothing to
    do: the same seeded noisy session ends the same, poll for poll, fault for fault."""
    def session(skip: bool) -> tuple[list[c.Command], int, float, object, object]:
        robot, servant, line = fifo_line(5, FaultRates(flip=0.005, drop=0.0025,
                                                       insert=0.0025), dialect)
        if skip:
            line.quiet = lambda: not robot.fifo and servant.end.state == "idle"
        link = master(line, dialect)
        link.command(c.Logon())
        feeder = Feeder(link, max_batch=4)
        feeder.outbox.extend(c.Velocity(200.0 + k) for k in range(40))
        while feeder.pending() or feeder.unsettled:
            if not feeder.step(refresh=True):
                line.sleep(0.3)  # long waits: here the quiet polls are skipped
        line.sleep(2.0)
        return robot.done, line.polls, round(line.clock.t, 9), line.faults, link.stats.faults

    run, skipped = session(False), session(True)
    assert skipped == run
    assert len(run[0]) == 40


def test_a_byte_due_at_a_time_has_arrived_at_that_time_after_hours_of_line_time() -> None:
    """Float times summed over hours round by more than a byte time's billionth: the channel
    still hands out each byte at its arrival time (the line stalled for ever before)."""
    from protocol.faults import FaultyChannel

    channel = FaultyChannel(FaultRates(), np.random.default_rng(0), byte_s=10.0 / 9600)
    rng = np.random.default_rng(1)
    for now in 20_000.0 + np.cumsum(rng.uniform(0.0, 0.013, 2000)):
        channel.carry(b"N0123456789A", float(now))  # a GGET's echo and checked reply
        got = b""
        while (arrival := channel.next_arrival()) is not None:
            part = channel.take(arrival)
            assert part, f"nothing arrived at {arrival!r}, when the next byte was due"
            got += part
        assert got == b"N0123456789A"
