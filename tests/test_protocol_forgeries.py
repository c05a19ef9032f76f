"""A command line noise forges in `paper` never costs a queued command without a word: each
way a forged CANCEL was found to empty the FIFO unnoticed (benchmarks/bench_wire_noise.py,
docs/protocol.md "What the paper dialect risks"), hit exactly by a fault script on the
in-memory line, and the master's answer to it."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from protocol import codec
from protocol.course import Course, check_rest
from protocol.delivery import packet_for
from protocol.dialect import CHECKED, CRC16, PAPER
from protocol.errors import LinkFault
from protocol.faults import Edit, FaultRates, MemoryLine
from protocol.feeder import Feeder
from protocol.packets import PoseReply, RoomReply
from robot import commands as c
from robot.errors import WrongMode
from robot.status import Status
from tests.protocol_helpers import fifo_line, master

CANCEL = ord("C")
NOT_A_REPLY = 0x16  # ACK (0x06) with bit 4 flipped: no reply byte at all


def realistic_path(rng: np.random.Generator) -> c.Command:
    """A slow command with values a robot in a room meets, in wire units exactly."""
    kind = rng.random()
    mm = float(rng.integers(-3000, 3001))
    turn = math.radians(float(rng.integers(-1800, 1801)) / 10.0)
    if kind < 0.3:
        return c.Go(mm, float(rng.integers(-3000, 3001)), turn, float(rng.integers(300, 2001)))
    if kind < 0.55:
        return c.GoRel(mm / 3, float(rng.integers(-1000, 1001)), turn / 2, 600.0)
    if kind < 0.75:
        return c.Stop(mm, float(rng.integers(-3000, 3001)), turn)
    if kind < 0.9:
        return c.Spin(turn)
    return c.Velocity(float(rng.integers(200, 1001)))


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


def run_of_three() -> list[c.Command]:
    """A SPIN, a GOREL and a STOP: the robot rests at the STOP's origin (1500, 800 mm), far
    ahead of where it stands (the origin) until it has driven them."""
    return [c.Spin(math.radians(30.0)), c.GoRel(400.0, 0.0, 0.0, 200.0),
            c.Stop(1500.0, 800.0, 0.0)]


def forged_cancel_before_the_next_gget(line, *echo_edits: Edit) -> None:  # type: ignore[no-untyped-def]
    """Script a garbage 'C' in front of the next type byte to the robot, and ``echo_edits``
    (offsets counted from the robot's next byte) on the way back."""
    to_master = line.carried("to_master")
    line.script(Edit("to_robot", at=line.carried("to_robot"), action="insert", value=CANCEL),
                *(Edit("to_master", at=to_master + e.at, action=e.action, value=e.value)
                  for e in echo_edits))


@pytest.mark.parametrize("reply", ["damaged", "clean"])
def test_a_cancel_whose_echo_the_line_drops_is_found_by_where_the_robot_rests(
        reply: str) -> None:
    # seen at 5 %, 150,000 commands in: a RUN of 3 was ACKed cleanly (taken on trust), a
    # garbage 'C' came in front of the next GGET, and the line dropped the robot's echo of
    # it (and, there, one byte of the reply: the GGET failed and was read again). The robot
    # emptied its FIFO; the status word then said IDLE with the count the master expected,
    # as for a robot that finished, and nothing was reported. With the reply clean the
    # exchange looks perfect. Where the robot rests tells: not at the end of the STOP.
    robot, line, link = busy_robot()
    cmds = run_of_three()
    link.deliver(cmds)
    assert link.stats.trusted == 3
    edits = [Edit("to_master", at=0, action="drop")]
    if reply == "damaged":
        edits.append(Edit("to_master", at=5, action="drop"))
    forged_cancel_before_the_next_gget(line, *edits)
    with pytest.raises(LinkFault, match=re.escape(
            "memory://robot: the robot rests 1500 mm before the end of its last path, short "
            "of where the 3 commands (SPIN, GOREL, STOP) delivered since it was last at rest "
            "end: line noise may have reached it as CANCEL, or altered one of them")) as caught:
        link.pose()
    assert caught.value.reason == "noise"
    assert robot.cancelled == cmds and robot.done == []  # it did empty the FIFO
    assert link.stats.resends == (1 if reply == "damaged" else 0)


def test_a_robot_that_carried_its_queue_out_raises_no_alarm_and_is_checked_again() -> None:
    # the same commands on a clean line: the robot rests where the STOP ends, every later
    # rest is checked from there (a SPIN alone is checked by its heading)
    robot, line, link = busy_robot()
    robot.work_polls = 1
    link.deliver(run_of_three())
    line.sleep(0.1)
    assert link.pose().status_word & Status.IDLE and link.ledger.course.pending == []
    assert link.ledger.course.rest == (1500.0, 800.0, 0.0)
    link.deliver([c.Spin(math.radians(-45.0))])
    line.sleep(0.1)
    report = link.pose()
    assert report.theta_rad == pytest.approx(math.radians(-45.0))
    assert link.ledger.course.pending == [] and robot.cancelled == []


def test_a_spin_the_robot_did_not_make_is_found_by_its_heading() -> None:
    robot, line, link = busy_robot()
    robot.work_polls = 1
    link.deliver([c.Stop(100.0, 0.0, 0.0)])
    line.sleep(0.1)
    link.pose()
    robot.work_polls = 100
    link.deliver([c.Spin(math.radians(90.0))])
    forged_cancel_before_the_next_gget(line, Edit("to_master", at=0, action="drop"))
    with pytest.raises(LinkFault, match=re.escape(
            "the robot rests 90.0 deg and 0 mm from where its SPINs end, short of where the "
            "1 command (SPIN) delivered since it was last at rest end")):
        link.pose()


def test_the_master_s_own_cancel_and_set_are_no_alarm() -> None:
    robot, line, link = busy_robot()
    link.deliver(run_of_three())
    link.command(c.Cancel())
    line.sleep(0.1)
    assert link.pose().status_word & Status.IDLE and robot.cancelled == run_of_three()
    robot.work_polls = 1
    link.deliver([c.Stop(1000.0, 0.0, 0.0)])
    link.command(c.GSetPose(0.0, 0.0, 0.0))  # the robot is told it stands elsewhere
    line.sleep(0.1)
    assert link.pose().status_word & Status.IDLE and link.ledger.course.pending == []


def test_a_long_program_on_a_clean_line_with_the_paper_profile_raises_no_alarm() -> None:
    # the executive with the paper profile's errors, over a clean line, fed as a session
    # feeds it (batches while it drives, rests between), with the master's own CANCEL now
    # and then (its path frame is learned again at the next rest, GORELs after it checked):
    # every rest passes the check, its path frame held to the last path's
    from protocol.emulator import Emulator
    from robot.profile import load_profile
    from robot.sim import SimRobot

    rng = np.random.default_rng(7)
    emulator = Emulator(SimRobot(load_profile("paper"), np.random.default_rng([7, 1])))
    line = MemoryLine(emulator.poll, np.random.default_rng(1), FaultRates(), baud=9600)
    link = master(line, PAPER)
    link.command(c.Logon())
    feeder = Feeder(link, max_batch=4)
    rests = cancels = 0
    for k in range(14):
        feeder.outbox.extend(realistic_path(rng) for _ in range(int(rng.integers(2, 6))))
        if k % 5 == 4:  # cut it short while it drives
            feeder.step(refresh=True)
            line.sleep(0.5)
            link.command(c.Cancel())
            feeder.discard()
            cancels += 1
        while feeder.pending() or not link.pose().status_word & Status.IDLE:
            feeder.step(refresh=True)
            line.sleep(0.1)
        rests += 1
    course = link.ledger.course
    assert rests == 14 and cancels == 2 and course.pending == [] and course.frames_told
    assert course.frame is not None  # learned again after the last CANCEL
    assert len(emulator.sim.executive.fifo) == 0  # type: ignore[attr-defined]


def test_a_logoff_forged_unseen_is_put_back_at_the_can_and_the_command_goes_once() -> None:
    # seen at 5 % (15 give-ups in 150,000 commands): a garbage 'F' in front of a delivery's
    # type byte, its echo dropped: the robot logged off and refused the delivery with CAN,
    # and the master, which never saw the LOGOFF, reported "not logged on". The count shows
    # nothing arrived, the status word shows LOGON gone: LOGON goes back, then the command.
    robot, line, link = busy_robot()
    forged = Edit("to_robot", at=line.carried("to_robot"), action="insert", value=ord("F"))
    line.script(forged, Edit("to_master", at=line.carried("to_master"), action="drop"))
    link.deliver([c.Velocity(300.0)])
    assert [type(cmd) for cmd in robot.fast] == [c.Logon, c.Logoff, c.Logon]
    assert robot.accepted == 1 and list(robot.fifo) + robot.done == [c.Velocity(300.0)]
    assert link.stats.cans == 1 and link.stats.repairs == 1


def test_a_can_from_a_robot_the_master_logged_off_itself_is_still_a_refusal() -> None:
    robot, _, link = busy_robot()
    link.command(c.Logoff())
    with pytest.raises(WrongMode, match="not logged on"):
        link.deliver([c.Velocity(300.0)])
    assert robot.accepted == 0 and link.stats.repairs == 0


def test_a_count_no_robot_could_have_is_read_again_before_the_link_gives_up() -> None:
    # checked at 5 %, once in 1,000,000 commands: "RUN: accepted count moved by 191,
    # expected 3 or 0". A receipt arrives damaged, and the W read that settles the RUN is a
    # damaged reply whose CRC-16 happens to pass (1 in 65,536): its count is 65 behind. The
    # count is read once more before it is believed; the RUN did arrive.
    robot, _, line = fifo_line(0, FaultRates(), CHECKED)
    robot.work_polls = 100
    link = master(line, CHECKED, attempts=3)
    link.command(c.Logon())
    link.state()
    cmds = [c.Velocity(300.0), c.Spin(math.radians(5.7)), c.Velocity(400.0)]
    forged = CRC16.seal("W", RoomReply(5, int(Status.LOGON) | (191 << 8)).body())
    at = line.carried("to_master")
    line.script(Edit("to_master", at=at + 2, action="flip", value=3),  # the receipt's room
                *(Edit("to_master", at=at + 9 + k, action="replace", value=byte)
                  for k, byte in enumerate(forged)))  # the W reply after the echo
    after = link.deliver(cmds)
    assert after.count == 3 and robot.accepted == 3 and list(robot.fifo) + robot.done == cmds
    assert link.stats.lost_acks == 1 and link.stats.resends == 0


def test_a_robot_in_error_is_not_checked_and_its_work_is_forgotten() -> None:
    # a bump gives up the motion under way (ERROR, FIFO kept): short of the end, but not
    # from noise; once the person acknowledges it the rest is checked afresh
    course = Course()
    course.delivered(run_of_three())
    error = PoseReply("N", 0, 0, 0, int(Status.LOGON | Status.ERROR | Status.IDLE) | 3 << 8)
    check_rest(course, error, lambda: error, "memory://robot")
    assert course.pending == [] and course.rest is None
    course.delivered([c.Spin(1.0)])
    idle = PoseReply("N", 0, 0, 0, int(Status.LOGON | Status.IDLE) | 4 << 8)
    check_rest(course, idle, lambda: idle, "memory://robot")  # no rest known: unchecked
    assert course.rest == (0.0, 0.0, 0.0)


def test_a_cancel_that_leaves_the_robot_beyond_its_last_path_s_end_is_found_by_its_frame(
        ) -> None:
    # seen at 5 % (seed 1, 515,040 s of line time): a forged CANCEL, its echo lost, emptied
    # two GOs; the robot stood beyond the end of the last one already, so "not short of
    # it" held. Its path frame tells: GET and GGET at the rest put it in the frame of the
    # path it last had, not the last GO's.
    robot, line, link = busy_robot()
    robot.work_polls = 1
    link.deliver([c.Stop(200.0, 100.0, math.radians(10.0))])
    line.sleep(0.1)
    link.pose()  # a rest in a path frame it tells: from now on it is held to them
    assert link.ledger.course.frames_told
    robot.work_polls = 100
    cmds = [c.Go(1000.0, 2000.0, math.radians(90.0), 1500.0), c.Go(3000.0, 0.0, 0.0, -3500.0)]
    link.deliver(cmds)
    forged_cancel_before_the_next_gget(line, Edit("to_master", at=0, action="drop"))
    with pytest.raises(LinkFault, match=re.escape(
            "the robot rests in a path frame 2802 mm and 10.0 deg from the one its last path "
            "sets, not where the 2 commands (GO, GO) delivered since it was last at rest "
            "end")):
        link.pose()
    assert robot.cancelled == cmds and robot.done == [c.Stop(200.0, 100.0, math.radians(10.0))]


def test_after_the_master_s_own_cancel_the_frame_is_learned_at_rest_and_a_gorel_checked(
        ) -> None:
    # the master's CANCEL leaves the robot's path frame unknown to it; the next rest's GET
    # and GGET teach it, so a GOREL after it can be checked (it used to go unchecked)
    robot, line, link = busy_robot()
    robot.work_polls = 1
    link.deliver([c.Go(500.0, -300.0, math.radians(30.0), 800.0)])
    line.sleep(0.1)
    link.pose()
    link.command(c.Cancel())  # the status read that confirms it is at rest: learned there
    frame = link.ledger.course.frame
    assert frame is not None and frame[:2] == pytest.approx((500.0, -300.0), abs=3.0)
    robot.work_polls = 100
    link.deliver([c.GoRel(0.0, 0.0, math.radians(90.0), 600.0)])
    forged_cancel_before_the_next_gget(line, Edit("to_master", at=0, action="drop"))
    with pytest.raises(LinkFault, match=re.escape(
            "1 command (GOREL) delivered since it was last at rest end")):
        link.pose()
    assert robot.cancelled == [c.GoRel(0.0, 0.0, math.radians(90.0), 600.0)]


def test_a_cancel_whose_echo_became_auto_leaving_the_robot_beyond_the_last_go_is_found(
        ) -> None:
    # traced at 5 % (seed 1, 515,039.6 s of line time, commands 749,829-31), byte for byte:
    # a RUN of GOREL, GO, GO was ACKed cleanly; a garbage 'C' came in front of the next
    # GGET; the robot, which had carried out the GOREL, emptied the two GOs and echoed
    # `43 4E`; the line flipped the 'C' to 'A' (AUTO: a mode the master just puts back).
    # Where the GOREL ends lies beyond the last GO's exit, so "not short of it" held and
    # the two GOs were lost without a word. The robot's path frame is the GOREL's.
    robot, line, link = busy_robot()
    robot.work_polls = 1
    link.deliver([c.Stop(-2974.0, -4864.0, math.radians(-177.9))])
    line.sleep(0.1)
    link.pose()
    cmds = [c.GoRel(1224.0, -2952.0, math.radians(-68.7), -754.0),
            c.Go(1831.0, 926.0, math.radians(-136.6), 2169.0),
            c.Go(4517.0, -3169.0, math.radians(109.3), 2341.0)]
    link.deliver(cmds)
    to_master = line.carried("to_master")
    line.script(Edit("to_robot", at=line.carried("to_robot"), action="insert", value=CANCEL),
                Edit("to_master", at=to_master, action="flip", value=1))  # 'C' -> 'A'
    with pytest.raises(LinkFault, match=re.escape(
            "from the one its last path sets, not where the 3 commands (GOREL, GO, GO) "
            "delivered since it was last at rest end")):
        link.pose()
    assert robot.cancelled == cmds[1:] and robot.done[1:] == cmds[:1]
