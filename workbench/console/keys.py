"""Keys of MANUAL mode: decoding a terminal's bytes into key names, and reading them raw.

Key map (docs/console.md): the arrows and the keys around them on a PC keyboard's navigation
block, laid out like the numeric keypad's diagonals:

    Home = forward-left (5)   Up = forward (1)     PgUp = forward-right (6)
    Left = spin left (3)                           Right = spin right (4)
    End = backward-left (7)   Down = backward (2)  PgDn = backward-right (8)

The digits 1..8 send the move of that number (Table 1). ``a`` sends AUTO and returns to the
prompt; ``q``, Esc or Enter return to the prompt (the robot stays in MANUAL); Ctrl-C stops
running programs and returns to the prompt.
"""

from __future__ import annotations

import contextlib
import os
import select
import termios
import tty
from collections.abc import Iterator

KEY_MOVES = {"up": 1, "down": 2, "left": 3, "right": 4,
             "home": 5, "pgup": 6, "end": 7, "pgdn": 8}
"""Key name -> manual move (robot.commands.MANUAL_DIRECTIONS)."""

SEQUENCES: dict[bytes, str] = {
    b"\x1b[A": "up", b"\x1b[B": "down", b"\x1b[C": "right", b"\x1b[D": "left",
    b"\x1bOA": "up", b"\x1bOB": "down", b"\x1bOC": "right", b"\x1bOD": "left",
    b"\x1b[H": "home", b"\x1bOH": "home", b"\x1b[1~": "home", b"\x1b[7~": "home",
    b"\x1b[F": "end", b"\x1bOF": "end", b"\x1b[4~": "end", b"\x1b[8~": "end",
    b"\x1b[5~": "pgup", b"\x1b[6~": "pgdn",
}
ESC_TIMEOUT_S = 0.05
"""How long a lone Esc waits for the rest of a sequence before it counts as Esc."""


class KeyDecoder:
    """Bytes in, key names out: ``up``, ``home``, ..., ``esc``, ``enter``, ``ctrl-c``, single
    characters as themselves, ``unknown`` for an escape sequence not in the map."""

    def __init__(self) -> None:
        self._buf = b""

    def feed(self, data: bytes) -> list[str]:
        """Decode what can be decoded; an incomplete escape sequence waits for more."""
        self._buf += data
        keys: list[str] = []
        buf = self._buf
        while buf:
            if buf[0] != 0x1B:
                keys.append(_plain(buf[0]))
                buf = buf[1:]
                continue
            name, used = _escape(buf)
            if used == 0:
                break  # incomplete: wait for more bytes (or flush() on timeout)
            keys.append(name)
            buf = buf[used:]
        self._buf = buf
        return keys

    def flush(self) -> list[str]:
        """After a pause: whatever is pending is a lone Esc (and what followed it)."""
        if not self._buf:
            return []
        rest, self._buf = self._buf[1:], b""
        return ["esc", *self.feed(rest)]

    @property
    def pending(self) -> bool:
        """An escape sequence has started and is not complete."""
        return bool(self._buf)


def _plain(byte: int) -> str:
    if byte in (0x0D, 0x0A):
        return "enter"
    if byte == 0x03:
        return "ctrl-c"
    if byte == 0x04:
        return "ctrl-d"
    return chr(byte) if 0x20 <= byte < 0x7F else "unknown"


def _escape(buf: bytes) -> tuple[str, int]:
    """(key, bytes used) for the escape sequence at the start of ``buf``; used 0 when more
    bytes are needed."""
    for seq, name in SEQUENCES.items():
        if buf.startswith(seq):
            return name, len(seq)
    if any(seq.startswith(buf) for seq in SEQUENCES):
        return "", 0
    if len(buf) >= 2 and buf[1:2] == b"[":
        for i in range(2, len(buf)):  # a CSI sequence ends with a byte in 0x40..0x7E
            if 0x40 <= buf[i] <= 0x7E:
                return "unknown", i + 1
        return "", 0
    if len(buf) >= 2 and buf[1:2] == b"O":
        return ("unknown", 3) if len(buf) >= 3 else ("", 0)
    return "esc", 1


@contextlib.contextmanager
def cbreak(fd: int) -> Iterator[None]:
    """Keys one at a time, not echoed (Ctrl-C still raises KeyboardInterrupt); the terminal
    is restored on the way out, whatever happens."""
    saved = termios.tcgetattr(fd)
    try:
        tty.setcbreak(fd, termios.TCSANOW)
        yield
    finally:
        termios.tcsetattr(fd, termios.TCSADRAIN, saved)


def read_keys(fd: int, decoder: KeyDecoder, timeout_s: float = 0.1) -> list[str]:
    """Keys typed within ``timeout_s`` (maybe none); a lone Esc is told apart from the start of
    a sequence by a short pause."""
    ready, _, _ = select.select([fd], [], [], timeout_s)
    if not ready:
        return decoder.flush()
    data = os.read(fd, 64)
    if not data:
        return ["ctrl-d"]
    keys = decoder.feed(data)
    if decoder.pending:
        more, _, _ = select.select([fd], [], [], ESC_TIMEOUT_S)
        keys += decoder.feed(os.read(fd, 64)) if more else decoder.flush()
    return keys
