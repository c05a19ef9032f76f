"""A session rides out failed status reads on a noisy line (protocol/patience.py): a poll that
fails all its attempts is missed and tried next period; only a bounded number in a row say
the robot is unreachable; a robot never heard is not waited for."""

from __future__ import annotations

import pytest

from protocol.dialect import Dialect
from protocol.errors import LinkFault
from protocol.faults import Edit, FaultRates
from protocol.feeder import Feeder
from robot import commands as c
from tests.protocol_helpers import BOTH, fifo_line, master

SILENCE = 10**6  # bytes: a robot that says nothing more until the edit is cleared


@BOTH
def test_a_failed_poll_is_missed_and_the_next_one_reads_the_robot(dialect: Dialect) -> None:
    robot, _, line = fifo_line(0, FaultRates(), dialect)
    link = master(line, dialect, attempts=2)
    link.command(c.Logon())
    assert link.patience.read(link.pose) is not None
    line.script(Edit("to_master", at=line.carried("to_master"), action="drop", count=SILENCE))
    assert link.patience.read(link.pose) is None  # all attempts failed: a missed poll
    assert (link.patience.missed, link.patience.in_row) == (1, 1)
    line.to_master.edits.clear()
    report = link.patience.read(link.pose)
    assert report is not None and report.status_word == robot.status()
    assert link.patience.in_row == 0 and link.patience.missed == 1


@BOTH
def test_five_failed_polls_in_a_row_say_the_robot_is_unreachable(dialect: Dialect) -> None:
    _, _, line = fifo_line(0, FaultRates(), dialect)
    link = master(line, dialect, attempts=2)
    link.command(c.Logon())
    link.patience.read(link.pose)
    line.script(Edit("to_master", at=line.carried("to_master"), action="drop", count=SILENCE))
    for _ in range(link.patience.limit - 1):
        assert link.patience.read(link.pose) is None
    with pytest.raises(LinkFault) as caught:
        link.patience.read(link.pose)
    assert str(caught.value) == (
        "memory://robot: robot unreachable: 5 status reads in a row failed (the last: "
        "GGET: no echo after 2 attempts (no echo within 0.100 s))")


def test_a_robot_never_heard_is_not_waited_for() -> None:
    _, _, line = fifo_line(0, FaultRates(drop=1.0))  # nothing gets through, ever
    link = master(line, attempts=2)
    with pytest.raises(LinkFault, match="GGET: no echo after 2 attempts"):
        link.patience.read(link.pose)
    assert link.patience.missed == 0


@BOTH
def test_the_feeder_rides_out_a_failed_room_read_and_delivers_on_the_next_step(
        dialect: Dialect) -> None:
    robot, _, line = fifo_line(0, FaultRates(), dialect)
    link = master(line, dialect, attempts=2)
    link.command(c.Logon())
    feeder = Feeder(link)
    feeder.outbox.append(c.Velocity(300.0))
    feeder.step(refresh=True)
    feeder.outbox.append(c.Velocity(400.0))
    line.script(Edit("to_master", at=line.carried("to_master"), action="drop", count=SILENCE))
    assert feeder.step(refresh=True) == 0  # the count read failed: nothing sent, no fault
    assert link.patience.missed == 1 and robot.accepted == 1
    line.to_master.edits.clear()
    assert feeder.step(refresh=True) == 1
    while robot.fifo:
        line.sleep(0.05)
    assert robot.done == [c.Velocity(300.0), c.Velocity(400.0)]
