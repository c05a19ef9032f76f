"""The link's promises, each hit exactly by a fault script on the in-memory line (no random
rates): a batch of unknown fate, a count that moved by neither 0 nor n, a false ACK, the
second CAN, the FIFO-full refusal, and A commands refused in a dialect that has no reply."""

from __future__ import annotations

import math

import pytest

from protocol import wire
from protocol.dialect import CHECKED, PAPER, Dialect
from protocol.errors import LinkFault
from protocol.faults import Edit, FaultRates, MemoryLine
from protocol.feeder import Feeder
from robot import commands as c
from robot.errors import WrongMode
from tests.protocol_helpers import BOTH, FifoRobot, fifo_line, master


def logged_on(dialect: Dialect, seed: int = 0, **config: float):  # type: ignore[no-untyped-def]
    robot, servant, line = fifo_line(seed, FaultRates(), dialect)
    link = master(line, dialect, attempts=3, **config)
    link.command(c.Logon())
    return robot, servant, line, link


def next_to_robot(line: MemoryLine) -> int:
    return line.carried("to_robot")


def next_to_master(line: MemoryLine) -> int:
    return line.carried("to_master")


@BOTH
def test_a_batch_of_unknown_fate_is_settled_by_the_count_and_never_sent_twice(
        dialect: Dialect) -> None:
    robot, _, line, link = logged_on(dialect)
    feeder = Feeder(link, max_batch=8)
    cmds = [c.Velocity(300.0), c.Spin(math.radians(5.7)), c.Velocity(400.0)]
    feeder.outbox.extend(cmds)
    link.state()  # the room is known before the batch goes out
    # the robot's answer to the RUN is lost, and so is everything it says while the master
    # verifies: the link fails with the batch's fate unknown
    line.script(Edit("to_master", at=next_to_master(line) + 1, action="drop", count=10**6))
    assert feeder.step() == 0
    assert feeder.unsettled and feeder.pending() == 3
    assert robot.accepted == 3  # it did arrive
    line.to_master.edits.clear()  # the line comes back
    assert feeder.step() == 0  # settled by the count: nothing left to send
    assert not feeder.unsettled and feeder.pending() == 0
    while robot.fifo:
        line.sleep(0.1)
    assert robot.done == cmds and robot.accepted == 3
    assert link.stats.lost_acks == 1


def test_in_paper_a_run_read_short_by_a_hit_count_byte_is_naked_by_what_follows_it() -> None:
    robot, servant, line, link = logged_on(PAPER)
    link.state()
    # RUN n=2 whose count byte becomes 1 on the way: the robot reads one VELOCITY 255, takes
    # the second opcode 'V' (0x56) for the sum, and 01 00 56 FF 00 does sum to 0x56; the
    # second command's bytes behind it show the packet was not what it seemed
    line.script(Edit("to_robot", at=next_to_robot(line) + 1, action="replace", value=0x01))
    link.deliver([c.Velocity(255.0), c.Velocity(300.0)])
    assert servant.stats.reasons.get("format") == 1  # NAKed: nothing accepted from it ...
    assert robot.accepted == 2  # ... and the batch went again, whole
    assert list(robot.fifo) + robot.done == [c.Velocity(255.0), c.Velocity(300.0)]


@BOTH
def test_a_count_that_moved_by_neither_0_nor_n_after_a_lost_ack_is_a_link_fault(
        dialect: Dialect) -> None:
    robot, _, line, link = logged_on(dialect)
    link.state()

    def restart_and_accept() -> None:  # the robot restarts after taking the packet
        robot.accepted += 5

    line.script(Edit("to_master", at=next_to_master(line) + 1, action="drop",
                     count=dialect.receipt_len))
    original = robot.submit

    def submit(cmd: c.Command) -> None:
        original(cmd)
        if cmd.slow:
            restart_and_accept()

    robot.submit = submit  # type: ignore[method-assign]
    with pytest.raises(LinkFault, match="memory://robot: SPIN: accepted count moved by 6, "
                       "expected 1 or 0") as info:
        link.deliver([c.Spin(0.2)])
    assert info.value.reason == "count"
    assert len(robot.fifo) + len(robot.done) == 1  # not sent again


def test_in_paper_a_false_ack_is_found_by_the_next_count_and_the_command_sent_again() -> None:
    robot, servant, line, link = logged_on(PAPER)
    link.state()
    start, back = next_to_robot(line), next_to_master(line)
    # a parameter byte is hit (the robot NAKs), and the NAK arrives as ACK: a clean false ACK
    line.script(Edit("to_robot", at=start + 1, action="flip", value=3),
                Edit("to_master", at=back + 1, action="replace", value=wire.ACK))
    link.deliver([c.Velocity(600.0)])
    assert robot.accepted == 0 and servant.stats.rejected == 1
    assert link.stats.trusted == 1
    link.pose()  # the count is short by one: the command goes out again, before anything else
    assert robot.accepted == 1 and list(robot.fifo) + robot.done == [c.Velocity(600.0)]
    assert link.stats.false_acks == 1 and link.stats.delivered == 1


@BOTH
def test_a_garbage_ack_in_front_of_a_nak_is_not_taken_for_delivery(dialect: Dialect) -> None:
    robot, servant, line, link = logged_on(dialect)
    link.state()
    start, back = next_to_robot(line), next_to_master(line)
    line.script(Edit("to_robot", at=start + 2, action="flip", value=0),
                Edit("to_master", at=back + 1, action="insert", value=wire.ACK))
    link.deliver([c.Spin(math.radians(-17.2))])
    assert servant.stats.rejected == 1  # the first try was NAKed ...
    assert robot.accepted == 1 and list(robot.fifo) + robot.done == [c.Spin(math.radians(-17.2))]
    assert link.stats.resends == 1  # ... and sent once more, because the count said so
    # paper: the NAK behind the ACK gave it away; checked: the ACK had no receipt
    assert link.stats.false_acks == (1 if dialect is PAPER else 0)


@BOTH
def test_the_second_can_raises_the_refusal_and_the_first_alone_does_not(
        dialect: Dialect) -> None:
    robot, servant, _line, link = logged_on(dialect)
    link.command(c.Logoff())
    with pytest.raises(WrongMode, match="memory://robot: VELOCITY refused by the robot: not "
                       "logged on"):
        link.deliver([c.Velocity(500.0)])
    # paper: a CAN is one byte, so it is resent once; checked: the receipt under the CRC
    # proves the refusal
    assert servant.stats.refused == (2 if dialect is PAPER else 1)
    assert robot.accepted == 0


def test_in_paper_a_can_that_was_a_damaged_nak_is_sent_again_not_refused() -> None:
    robot, servant, line, link = logged_on(PAPER)
    link.state()
    start, back = next_to_robot(line), next_to_master(line)
    line.script(Edit("to_robot", at=start + 1, action="flip", value=5),
                Edit("to_master", at=back + 1, action="replace", value=wire.CAN))
    link.deliver([c.Velocity(700.0)])
    assert robot.accepted == 1 and servant.stats.rejected == 1
    assert link.stats.cans == 1 and link.stats.false_acks == 0


def test_in_paper_a_can_that_was_a_damaged_ack_is_delivery_proven_by_the_count() -> None:
    robot, _, line, link = logged_on(PAPER)
    link.state()
    line.script(Edit("to_master", at=next_to_master(line) + 1, action="replace",
                     value=wire.CAN))
    link.deliver([c.Velocity(800.0)])
    assert robot.accepted == 1  # accepted once, not refused, not sent again
    assert link.stats.lost_acks == 1 and link.stats.resends == 0


@BOTH
def test_a_full_fifo_makes_the_feeder_wait_and_everything_arrives_once_in_order(
        dialect: Dialect) -> None:
    robot, servant, line, link = logged_on(dialect)
    robot.capacity, robot.work_polls = 4, 7
    feeder = Feeder(link, max_batch=8, full_retry_s=0.2)
    cmds = [c.Velocity(200.0 + 10 * i) for i in range(20)]
    feeder.outbox.extend(cmds)
    while feeder.pending():
        if not feeder.step(refresh=True):
            line.sleep(0.05)
    while robot.fifo:
        line.sleep(0.1)
    assert robot.done == cmds and robot.accepted == 20
    # checked knows the room from W and every receipt; paper learns a full FIFO from CAN
    assert (servant.stats.refused > 0) == (dialect is PAPER)


@BOTH
def test_a_commands_the_robot_refuses_are_refused_by_the_master_too(dialect: Dialect) -> None:
    robot = FifoRobot()
    _, _, line = fifo_line(0, FaultRates(), dialect)
    link = master(line, dialect)
    with pytest.raises(WrongMode, match="memory://robot: MANUAL refused by the robot: not "
                       "logged on"):
        link.command(c.Manual())
    assert not robot.logged_on


def test_in_paper_an_a_command_is_one_byte_each_way() -> None:
    _, _, line, link = logged_on(PAPER)
    before_to, before_from = next_to_robot(line), next_to_master(line)
    link.command(c.Hold())
    # 'H' and its echo, then the GGET the master reads the effect with (no confirmation byte,
    # no reply byte: DESIGN.md's A type)
    assert next_to_robot(line) - before_to == 1 + 1
    assert next_to_master(line) - before_from == 1 + 1 + PAPER.reply_len("N")


def test_in_checked_a_commands_need_their_confirmation_byte() -> None:
    _, _, line, link = logged_on(CHECKED)
    before_to, before_from = next_to_robot(line), next_to_master(line)
    link.command(c.Hold())
    assert next_to_robot(line) - before_to == 2  # 'H', then its complement
    assert next_to_master(line) - before_from == 1 + CHECKED.receipt_len
