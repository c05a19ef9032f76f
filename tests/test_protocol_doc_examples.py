"""docs/protocol.md's example exchanges are what our two ends write, byte for byte: every
``M>`` line of an example is what our master sends, and every ``R>`` line what our robot end
answers, in the dialect the example is for."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from protocol import codec, robot_end
from protocol.codec import MasterEnd
from protocol.dialect import CHECKED, PAPER, Dialect
from protocol.packets import Params, PoseReply, Query, RoomReply, Simple
from protocol.robot_end import RobotEnd

DOC = Path(__file__).resolve().parent.parent / "docs" / "protocol.md"

# The robot's state after each exchange of the examples: LOGON, GO, GGET, W.
ROOM_AFTER = {"L": 32, "G": 31}
STATUS_AFTER = {"L": 0x0001, "G": 0x0101}
ANSWERS = {"N": PoseReply("N", 1000, -2, 900, 0x0105), "W": RoomReply(31, 0x0101)}
REQUESTS = {"L": Simple("L"), "G": Params("G", (1000, -2, 900, 256)), "N": Query("N"),
            "W": Query("W")}


def example_lines(heading: str) -> list[tuple[str, bytes]]:
    """The (``M>`` or ``R>``, bytes) lines of the indented block under ``heading``."""
    text = DOC.read_text(encoding="utf-8")
    section = text.split(f"### {heading}\n", 1)[1].split("\n#", 1)[0]
    lines = []
    for line in section.splitlines():
        m = re.match(r"\s{4}([MR])> ((?:[0-9A-F]{2} ?)+)", line)
        if m:
            lines.append((m.group(1), bytes.fromhex(m.group(2))))
    return lines


def exchanges(lines: list[tuple[str, bytes]]) -> list[tuple[bytes, bytes]]:
    """Group lines into exchanges: (what the master wrote, what the robot wrote); each starts
    at an ``M>`` line that is one of the examples' type bytes alone."""
    out: list[tuple[bytes, bytes]] = []
    for who, data in lines:
        if who == "M" and len(data) == 1 and chr(data[0]) in REQUESTS:
            out.append((data, b""))
        elif who == "M":
            out[-1] = (out[-1][0] + data, out[-1][1])
        else:
            out[-1] = (out[-1][0], out[-1][1] + data)
    return out


def robot_answer(end: RobotEnd, sent: bytes) -> bytes:
    """What our robot end writes when the master sends ``sent`` (one poll per byte)."""
    written = b""
    for byte in sent:
        end.receive_data(bytes([byte]))
        while (ev := end.next_event()) is not codec.NEED_DATA:
            if isinstance(ev, robot_end.CommandReceived):
                code = ev.packet.code
                end.answer_command(True, ROOM_AFTER[code], STATUS_AFTER[code])
            elif isinstance(ev, robot_end.QueryReceived):
                end.answer_query(ANSWERS[ev.packet.code])  # type: ignore[arg-type]
        written += end.data_to_send()
    return written


@pytest.mark.parametrize(("heading", "dialect"), [("Example exchange (paper)", PAPER),
                                                  ("Example exchange (checked)", CHECKED)])
def test_the_doc_s_example_exchange_is_what_our_ends_write(heading: str,
                                                           dialect: Dialect) -> None:
    found = exchanges(example_lines(heading))
    assert [chr(sent[0]) for sent, _ in found] == (
        ["L", "G", "N"] if dialect is PAPER else ["L", "G", "N", "W"])
    end = RobotEnd(dialect=dialect)
    for sent, answered in found:
        request = REQUESTS[chr(sent[0])]
        assert request.head() + MasterEnd(dialect).payload(request) == sent  # type: ignore[attr-defined,arg-type]
        assert robot_answer(end, sent) == answered, f"{dialect.name} {chr(sent[0])}"
