"""A command line noise forges in `paper` never costs a queued command without a word: each
way a forged CANCEL was found to empty the FIFO unnoticed (benchmarks/bench_wire_noise.py,
docs/protocol.md "What the paper dialect risks"), hit exactly by a fault script on the
in-memory line, and the master's answer to it."""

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
NOT_A_REPLY = 0x16  # ACK (0x06) with bit 4 flipped: no reply byte at all


def busy_robot():  # type: ignore[no-untyped-def]
    """A paper robot logged on whose FIFO drains slowly (one command per second), the count
    known to the master."""
    robot, _, line = fifo_line(0, FaultRates(), PAPER)
    robot.work_polls = 100
    link = master(line, PAPER, attempts=3)
    link.command(c.Logon())
    link.state()
    return robot, line, link


def test_a_cancel_forged_into_the_count_read_that_settles_a_doubtful_run_is_reported() -> None:
    # seen at 1 %, 745,252 commands in: the ACK of a RUN arrives as no reply byte, and the
    # GET that reads the count to settle it gets a garbage 'C' in front of it. The robot
    # empties its FIFO (the RUN's commands); the master saw the echo 'C', but the RUN was not
    # yet counted as delivered, so it took the FIFO for empty and said nothing.
    robot, line, link = busy_robot()
    cmds = [c.Velocity(300.0), c.Spin(math.radians(5.7)), c.Velocity(400.0)]
    payload = codec.MasterEnd(PAPER).payload(packet_for(cmds, PAPER))
    line.script(Edit("to_master", at=line.carried("to_master") + 1, action="replace",
                     value=NOT_A_REPLY),
                Edit("to_robot", at=line.carried("to_robot") + 1 + len(payload),
                     action="insert", value=CANCEL))
    with pytest.raises(LinkFault, match=re.escape(
            "line noise reached the robot as CANCEL; its queued commands (up to 3) may be "
            "gone")) as caught:
        link.deliver(cmds)
    assert caught.value.reason == "noise"
    assert robot.accepted == 3 and robot.cancelled[-2:] == cmds[1:]  # it did empty the FIFO


def test_the_feeder_raises_a_forged_cancel_and_settles_the_batch_before_anything_else() -> None:
    # the same fault under the feeder: the noise report reaches the session (it used to be
    # taken for a failed delivery and retried), and the batch, which did arrive, is settled
    # by the count, not sent again
    robot, line, link = busy_robot()
    feeder = Feeder(link, max_batch=8)
    cmds = [c.Velocity(300.0), c.Spin(math.radians(5.7)), c.Velocity(400.0)]
    feeder.outbox.extend(cmds)
    payload = codec.MasterEnd(PAPER).payload(packet_for(cmds, PAPER))
    line.script(Edit("to_master", at=line.carried("to_master") + 1, action="replace",
                     value=NOT_A_REPLY),
                Edit("to_robot", at=line.carried("to_robot") + 1 + len(payload),
                     action="insert", value=CANCEL))
    with pytest.raises(LinkFault, match="CANCEL"):
        feeder.step()
    assert feeder.unsettled and feeder.pending() == 3
    assert feeder.step() == 0  # settled: the robot accepted all three
    assert feeder.pending() == 0 and robot.accepted == 3


def test_a_c_seen_while_settling_a_naked_run_is_no_alarm_when_the_count_shows_it_not_there(
        ) -> None:
    # the other side of the same rule: a RUN the robot NAKed (a payload byte hit), and a
    # garbage 'C' in front of the echo of the GET that settles it. Only the RUN was at risk
    # and the count shows it never arrived: whatever the 'C' was, it emptied nothing. The
    # RUN goes again, once, and no alarm ends the session.
    robot, line, link = busy_robot()
    cmds = [c.Velocity(300.0), c.Spin(math.radians(5.7)), c.Velocity(400.0)]
    to_master = line.carried("to_master")
    line.script(Edit("to_robot", at=line.carried("to_robot") + 3, action="flip", value=2),
                Edit("to_master", at=to_master + 2, action="insert", value=CANCEL))
    link.deliver(cmds)
    assert robot.accepted == 3 and list(robot.fifo) + robot.done == cmds
    assert link.stats.naks == 1 and robot.cancelled == []
