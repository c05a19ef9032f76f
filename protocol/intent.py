"""What the master meant the robot's modes to be, and undoing what line noise made it do.

In a dialect without confirmation (``paper``) the robot acts on an A-type byte the moment it
arrives, so line noise can forge one: a flipped type byte, or a garbage byte in front of one.
The master sees the robot's echo of it where no such byte belongs (a wrong echo, a bad reply
byte, a byte after an exchange). It then reads the status word and sends back what its
:class:`Intent` says (LOGON after a forged LOGOFF, START after HOLD, AUTO after MANUAL...).
CANCEL cannot be undone (the FIFO is gone): see :mod:`protocol.link`.

The master's own routine exchanges use the type bytes least exposed: :func:`exposure` counts
the A-type bytes one bit away from a type byte (``G`` GO is one flip from ``C`` CANCEL and
``F`` LOGOFF; ``X`` RUN only from ``H`` HOLD; ``Z`` GET from none).
"""

from __future__ import annotations

from dataclasses import dataclass

from protocol import wire
from robot.status import Status

MODE_OF: dict[str, tuple[str, bool]] = {
    "L": ("logon", True), "F": ("logon", False),
    "M": ("manual", True), "A": ("manual", False),
    "H": ("hold", True), "S": ("hold", False), "C": ("hold", False),
}
"""What an A command sets: (mode, value)."""

SHOWN_AFTER: dict[str, tuple[tuple[Status, bool], ...]] = {
    "L": ((Status.LOGON, True),),
    "F": ((Status.LOGON, False),),
    "M": ((Status.LOGON, True), (Status.MANUAL, True)),
    "A": ((Status.LOGON, True), (Status.MANUAL, False)),
    "H": ((Status.LOGON, True), (Status.HOLD, True)),
    "S": ((Status.LOGON, True), (Status.HOLD, False)),
    "C": ((Status.LOGON, True),),
    **{str(d): ((Status.LOGON, True), (Status.MANUAL, True)) for d in range(1, 9)},
}
"""What the status word shows after an A command the robot carried out (flag, set?). In a
dialect without confirmation the robot answers nothing, so the master reads the status to
tell a refusal (e.g. MANUAL before LOGON) as CAN would."""

RESTORE: dict[tuple[str, bool], str] = {
    ("logon", True): "L", ("logon", False): "F",
    ("manual", True): "M", ("manual", False): "A",
    ("hold", True): "H", ("hold", False): "S",
}
"""The A command that puts a mode back to a value."""

FLAG_OF = {"logon": Status.LOGON, "manual": Status.MANUAL, "hold": Status.HOLD}
CANCEL = "C"
"""The A command that cannot be undone: it empties the robot's FIFO."""


def exposure(code: str) -> str:
    """The A-type bytes one bit flip away from type byte ``code``."""
    return "".join(a for a in wire.A_CODES if bin(ord(a) ^ ord(code)).count("1") == 1)


def forged_codes(data: bytes) -> str:
    """The A-type bytes among ``data``: commands the robot may have taken from noise."""
    return "".join(chr(b) for b in data if chr(b) in wire.A_CODES)


@dataclass
class Intent:
    """The modes the master means the robot to be in: as it found them (:meth:`adopt`), then
    as it last commanded them. None: not known yet (nothing is undone)."""

    logon: bool | None = None
    manual: bool | None = None
    hold: bool | None = None

    def adopt(self, status: int) -> None:
        """Take the modes a status word shows as meant (the robot as the master found it)."""
        for mode, flag in FLAG_OF.items():
            setattr(self, mode, bool(status & flag))

    def commanded(self, code: str) -> None:
        """The master carried out A command ``code``."""
        mode = MODE_OF.get(code)
        if mode is not None:
            setattr(self, mode[0], mode[1])

    def repairs(self, status: int) -> list[str]:
        """The A commands that bring a robot showing ``status`` back to the intent, in the
        order to send them (LOGON first: the others need it)."""
        out = []
        for mode in ("logon", "manual", "hold"):
            wanted = getattr(self, mode)
            if wanted is not None and bool(status & FLAG_OF[mode]) != wanted:
                out.append(RESTORE[(mode, wanted)])
        return out

