"""A 'C' where the robot's echo belongs, in `paper`: line noise may have made the robot
CANCEL. When whatever such a CANCEL emptied would show where the robot next rests (the last
command delivered is a path whose frame the robot is held to), the master no longer puts the
robot in ERROR at once (about 7 false alarms in 40,000 commands at 5 %, nothing lost): it
delivers nothing more and checks at the next rest. Otherwise it reports at once, as before."""

from __future__ import annotations

import math
import re

import pytest

from protocol import codec
from protocol.delivery import packet_for
from protocol.dialect import PAPER
from protocol.errors import LinkFault
from protocol.faults import Edit, FaultRates
from protocol.feeder import Feeder
from robot import commands as c
from tests.protocol_helpers import fifo_line, master

CANCEL = ord("C")
TWO_GOS = [c.Go(1000.0, 2000.0, math.radians(90.0), 1500.0), c.Go(3000.0, 0.0, 0.0, -3500.0)]


def held_to_its_frames():  # type: ignore[no-untyped-def]
    """A paper robot at rest after a STOP (so it has told a path frame), its FIFO then
    draining slowly (a command a second)."""
    robot, _, line = fifo_line(0, FaultRates(), PAPER)
    robot.work_polls = 1
    link = master(line, PAPER, attempts=3)
    link.command(c.Logon())
    link.deliver([c.Stop(200.0, 100.0, math.radians(10.0))])
    line.sleep(0.1)
    link.pose()
    assert link.ledger.course.frames_told
    robot.work_polls = 100
    return robot, line, link


def test_a_c_in_front_of_an_echo_with_a_path_last_waits_for_the_rest_and_raises_nothing(
        ) -> None:
    robot, line, link = held_to_its_frames()
    feeder = Feeder(link)
    feeder.outbox.extend(TWO_GOS)
    assert feeder.step() == 2
    line.script(Edit("to_master", at=line.carried("to_master"), action="insert",
                     value=CANCEL))  # garbage: the robot cancelled nothing
    link.pose()  # it used to raise "line noise reached the robot as CANCEL" here
    assert link.ledger.course.doubt and robot.cancelled == []
    feeder.outbox.append(c.Spin(math.radians(20.0)))
    assert feeder.step() == 0 and robot.accepted == 3  # nothing goes while in doubt
    robot.work_polls = 1
    line.sleep(0.1)
    assert feeder.step() == 1  # the rest settled it: in the last GO's frame, at its end
    assert not link.ledger.course.doubt and robot.accepted == 4


def test_a_cancel_whose_echo_the_master_sees_is_still_reported_at_the_rest() -> None:
    robot, line, link = held_to_its_frames()
    link.deliver(TWO_GOS)
    line.script(Edit("to_robot", at=line.carried("to_robot"), action="insert", value=CANCEL))
    with pytest.raises(LinkFault, match=re.escape(
            "the robot rests in a path frame 2802 mm and 10.0 deg from the one its last path "
            "sets, not where the 2 commands (GO, GO) delivered")):
        link.pose()
    assert robot.cancelled == TWO_GOS


def test_a_c_with_a_velocity_last_is_reported_at_once() -> None:
    # a CANCEL that empties only the VELOCITY moves nothing: no rest could tell
    robot, line, link = held_to_its_frames()
    link.deliver([*TWO_GOS, c.Velocity(400.0)])
    line.script(Edit("to_master", at=line.carried("to_master"), action="insert",
                     value=CANCEL))
    with pytest.raises(LinkFault, match=re.escape(
            "line noise reached the robot as CANCEL; its queued commands (up to 3) may be "
            "gone")):
        link.pose()
    assert robot.cancelled == []


def test_a_gset_before_the_rest_settles_a_cancel_in_doubt_reports_it() -> None:
    robot, line, link = held_to_its_frames()
    link.deliver(TWO_GOS)
    line.script(Edit("to_master", at=line.carried("to_master"), action="insert",
                     value=CANCEL))
    link.pose()
    assert link.ledger.course.doubt
    with pytest.raises(LinkFault, match="what its queued commands did cannot be checked"):
        link.command(c.GSetPose(0.0, 0.0, 0.0))
    assert not link.ledger.course.doubt and robot.cancelled == []


def test_a_cancel_forged_into_the_count_read_of_a_run_ending_in_a_path_is_found_at_rest(
        ) -> None:
    # the RUN's ACK arrives as no reply byte and the GET that settles it gets a garbage 'C'
    # in front: the RUN did arrive and the robot emptied it. With a GO last, the rest tells
    # (it used to be reported at once, false alarm or not); nothing more goes until then
    robot, line, link = held_to_its_frames()
    cmds = [c.Velocity(300.0), c.Spin(math.radians(5.7)), c.Go(1000.0, 2000.0,
                                                               math.radians(90.0), 1500.0)]
    payload = codec.MasterEnd(PAPER).payload(packet_for(cmds, PAPER))
    line.script(Edit("to_master", at=line.carried("to_master") + 1, action="replace",
                     value=0x16),  # ACK with a bit flipped: no reply byte at all
                Edit("to_robot", at=line.carried("to_robot") + 1 + len(payload),
                     action="insert", value=CANCEL))
    link.deliver(cmds)
    assert robot.accepted == 1 + 3 and link.ledger.course.doubt
    with pytest.raises(LinkFault, match=re.escape(
            "the robot rests 3400 mm before the end of its last path, short of where the 3 "
            "commands (VELOCITY, SPIN, GO) delivered")):
        link.pose()
    assert robot.cancelled == cmds


def test_a_damaged_reply_at_a_rest_with_nothing_pending_does_not_move_the_rest() -> None:
    # seen at 5 % (seed 1, 6,018 s of line time): a GET at rest, nothing delivered since,
    # arrived damaged with its 8-bit sum intact (x +8 mm, y +248 mm); the master took it as
    # the new rest, and the SPINs after it "ended 2048 mm" from it: a false alarm
    robot, line, link = held_to_its_frames()
    robot.work_polls = 1
    at = line.carried("to_master") + 10  # the second of the two GETs that read the state
    line.script(Edit("to_master", at=at + 1, action="replace", value=0x08),
                Edit("to_master", at=at + 3, action="replace", value=0xF8))
    link.state()
    assert link.ledger.course.rest == pytest.approx((200.0, 100.0, math.radians(10.0)))
    link.deliver([c.Spin(math.radians(30.0))])
    line.sleep(0.1)
    link.pose()  # the SPIN ends where it should: no alarm
    assert link.ledger.course.pending == [] and robot.cancelled == []


def test_a_c_seen_by_the_feeder_s_own_room_read_holds_the_batch_back_without_a_report(
        ) -> None:
    robot, line, link = held_to_its_frames()
    feeder = Feeder(link)
    feeder.outbox.extend(TWO_GOS)
    assert feeder.step() == 2
    feeder.outbox.append(c.Spin(math.radians(20.0)))
    line.script(Edit("to_master", at=line.carried("to_master"), action="insert",
                     value=CANCEL))  # in front of the echo of the GET that reads the room
    assert feeder.step(refresh=True) == 0  # it used to go on and report the 'C'
    assert link.ledger.course.doubt and feeder.pending() == 1 and robot.accepted == 3
