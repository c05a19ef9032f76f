"""Telling which dialect a robot speaks from its answer to GGET, the one query both have.

A ``paper`` robot answers GGET with the echo, 8 bytes and the 8-bit sum (10 bytes); a
``checked`` robot with the echo, the same 8 bytes and a CRC-16 over the type byte and them
(11 bytes). The master greets every robot with one GGET before anything else, reads whatever
comes until the line is quiet, and so finds a robot of the other dialect in the first
exchange instead of failing later with "no reply after 5 attempts".
"""

from __future__ import annotations

from protocol import codec
from protocol.codec import RESERVED_STATUS_BITS
from protocol.delivery import Transient
from protocol.dialect import DIALECTS, Dialect
from protocol.port import LinkConfig

GREETING = "N"
"""The query a link greets a robot with: GGET, answered in any mode by both dialects."""


def longest_greeting_reply() -> int:
    """Most bytes (echo included) any dialect answers the greeting with."""
    return max(1 + d.reply_len(GREETING) for d in DIALECTS.values())


def shortest_greeting_reply() -> int:
    """Fewest bytes (echo included) any dialect answers the greeting with."""
    return min(1 + d.reply_len(GREETING) for d in DIALECTS.values())


def identify(raw: bytes) -> Dialect | None:
    """The dialect whose GGET answer ``raw`` (echo first) is, exactly: the right length, the
    check value right and the reserved status bits clear. None for anything else."""
    if not raw or raw[0] != ord(GREETING):
        return None
    for dialect in DIALECTS.values():
        if len(raw) != 1 + dialect.reply_len(GREETING):
            continue
        body, got, want = dialect.check.open(GREETING, raw[1:])
        status = int.from_bytes(body[6:8], "little")  # after x, y, theta
        if got == want and not status & RESERVED_STATUS_BITS:
            return dialect
    return None


def mismatch_message(url: str, master: Dialect, robot: Dialect) -> str:
    """The one line that says a master of ``master`` faces a robot of ``robot``, and the fix."""
    return f"robot at {url} speaks the {robot.name} dialect; {master.switch_hint(robot)}"


def greeting_fault(raw: bytes, events: list[codec.MasterEvent | codec.Sentinel],
                    config: LinkConfig) -> Transient:
    """Why a greeting failed, in the words an exchange's fault would use."""
    if not raw:
        return Transient("no-echo", f"no echo within {config.echo_timeout_s:.3f} s")
    for ev in events:
        if isinstance(ev, codec.Fault):
            return Transient(ev.reason, ev.detail)
    return Transient("no-reply", f"GGET: {len(raw) - 1} bytes after the echo")
