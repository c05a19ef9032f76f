"""A delivery taken on the trust of a clean ACK that the count then refutes, in `paper`: the
commands go again, once, and nothing is reported that did not happen. Traced byte for byte
in benchmarks/bench_wire_noise.py at 5 % (seed 1, 354,084.9 s of line time, the 514,986th
command): the robot NAKed a RUN of 4 whose payload the line hit; the line dropped the NAK and
put a garbage ACK in its place, so the master took the RUN on trust. The next GGET's count
refuted it and the master sent the RUN again; that try was hit too, and the status read that
settles it found the robot at rest with the count from before the RUN, short of where the
RUN (which it never had) ends: the rest check reported "line noise may have reached it as
CANCEL" and the feeder had already let the 4 commands go. Lost, under a wrong report."""

from __future__ import annotations

import math

import pytest

from protocol import codec
from protocol.delivery import packet_for
from protocol.dialect import PAPER
from protocol.errors import LinkFault
from protocol.faults import Edit, FaultRates
from protocol.feeder import Feeder
from protocol.link import LinkConfig
from robot import commands as c
from tests.protocol_helpers import fifo_line, master

ACK = 0x06


def the_run() -> list[c.Command]:
    """GOREL, GOREL, SPIN, STOP: the traced RUN."""
    return [c.GoRel(-2453.0, -50.0, math.radians(50.7), -1377.0),
            c.GoRel(-1479.0, 1513.0, math.radians(9.1), -385.0),
            c.Spin(math.radians(-124.8)), c.Stop(-1773.0, 4126.0, math.radians(-123.9))]


def robot_at_rest_after_a_gorel():  # type: ignore[no-untyped-def]
    """A paper robot at rest where the traced one was: 2026 mm behind its path frame's
    origin (the GOREL before the RUN had exit -2026), the master's check passed there."""
    robot, _, line = fifo_line(0, FaultRates(), PAPER)
    robot.work_polls = 1
    link = master(line, PAPER, attempts=5)
    link.command(c.Logon())
    link.deliver([c.GoRel(-78.0, -750.0, math.radians(40.0), -2026.0)])
    line.sleep(0.1)
    link.pose()
    assert link.ledger.course.pending == [] and link.ledger.course.rest is not None
    return robot, line, link


def test_a_run_whose_nak_became_an_ack_goes_again_once_and_is_not_reported_as_cancel(
        ) -> None:
    robot, line, link = robot_at_rest_after_a_gorel()
    feeder = Feeder(link, max_batch=8)
    cmds = the_run()
    feeder.outbox.extend(cmds)
    to_robot, to_master = line.carried("to_robot"), line.carried("to_master")
    line.script(Edit("to_robot", at=to_robot + 3, action="flip", value=1),  # NAKed
                Edit("to_master", at=to_master + 1, action="replace", value=ACK))
    assert feeder.step() == 4 and link.stats.trusted == 1 + 4  # a clean ACK: on trust
    assert robot.accepted == 1
    # the poll's GGET refutes it (count unchanged); two GETs read the count, then the RUN
    # goes again and its payload is hit once more
    resend = line.carried("to_robot") + 1 + 2 + 1
    line.script(Edit("to_robot", at=resend + 5, action="flip", value=4))
    link.pose()
    line.sleep(0.2)
    assert robot.accepted == 5 and robot.done[1:] == cmds  # once, in order
    assert link.stats.false_acks == 1 and link.stats.naks == 1
    link.pose()  # at rest where the STOP ends: the check passes
    assert link.ledger.course.pending == []


def test_a_refuted_run_whose_resends_all_fail_goes_back_to_the_feeder() -> None:
    # the same, and both resends are hit (NAKed): the link gives up, and the 4 commands,
    # which the count shows the robot never had, are the feeder's to send again (they
    # used to be gone: the feeder had let them go at the trusted ACK)
    robot, line, link = robot_at_rest_after_a_gorel()
    link.config = LinkConfig(dialect=PAPER, attempts=2)
    feeder = Feeder(link, max_batch=8)
    cmds = the_run()
    feeder.outbox.extend(cmds)
    to_robot, to_master = line.carried("to_robot"), line.carried("to_master")
    line.script(Edit("to_robot", at=to_robot + 3, action="flip", value=1),
                Edit("to_master", at=to_master + 1, action="replace", value=ACK))
    assert feeder.step() == 4 and feeder.pending() == 0
    first = line.carried("to_robot") + 1 + 2 + 1  # GGET, two GETs, then the RUN's 'X'
    size = 1 + len(codec.MasterEnd(PAPER).payload(packet_for(cmds, PAPER)))
    line.script(Edit("to_robot", at=first + 5, action="flip", value=4),
                Edit("to_robot", at=first + size + 2 + 5, action="flip", value=4))
    with pytest.raises(LinkFault, match="RUN: checksum after 2 attempts"):
        link.pose()
    assert robot.accepted == 1  # the robot never had them
    assert feeder.step() == 4  # taken back, sent again first
    line.sleep(0.1)
    assert robot.accepted == 5 and robot.done[1:] == cmds
