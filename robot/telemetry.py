"""Per-tick telemetry in columns: numpy arrays, not a Python object per tick. (Which ticks
are kept is the robot's choice: ``robot.sim`` keeps one a second while a robot rests.)

Each row is packed at once into the bytes of ``WIDTH`` float64 values (``struct``, about 0.15
us a row, against 0.9 us for a list of floats turned into an array later), staged in one
``bytearray`` and sealed into float64 blocks of ``BLOCK_ROWS`` rows; :meth:`Telemetry.columns`
gives a dict of 1-D arrays by column name.
"""

from __future__ import annotations

import struct
from collections import deque
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from robot.contact import Contact

COLUMNS: tuple[str, ...] = (
    "time_s",
    "true_x_mm", "true_y_mm", "true_theta_rad",
    "est_x_mm", "est_y_mm", "est_theta_rad",
    "path_x_mm", "path_y_mm", "path_theta_rad",
    "target_x_mm", "target_y_mm",
    "cmd_left_mm_s", "cmd_right_mm_s",
    "actual_left_mm_s", "actual_right_mm_s",
    "pulses_left", "pulses_right",
    "status", "active_seq", "fifo_depth",
    "sonar_early_mm", "sonar_range_mm", "echo_x_mm", "echo_y_mm",
    "sonar_x_mm", "sonar_y_mm",
)
"""Column names, in row order. Units are in the names. ``target_*``, ``echo_*`` and
``sonar_x/y`` are NaN when there is no temporary target or no echo; sonar ranges are inf when
nothing echoes. ``sonar_early_mm`` is the reading 5 ms into the period, ``sonar_range_mm``
the one at its end (of a ring, the nearest echo of the sonars the stop rule heeds), whose
echo point is ``echo_*`` and whose sonar stood at ``sonar_x/y_mm``.
Angles are not wrapped (they are continuous over the run)."""

INDEX = {name: i for i, name in enumerate(COLUMNS)}
WIDTH = len(COLUMNS)
BLOCK_ROWS = 4096
ROW = struct.Struct(f"={WIDTH}d")
"""One row as bytes: ``WIDTH`` native float64 values, the memory layout of a numpy row."""
BLOCK_BYTES = BLOCK_ROWS * ROW.size
CONTACTS_KEPT = 1000
"""Contacts a telemetry keeps (the newest; :attr:`Telemetry.contact_count` counts them all)."""


class Telemetry:
    """A growing table with the columns of :data:`COLUMNS`.

    Full blocks of ``BLOCK_ROWS`` rows are sealed as float64 arrays; the rows after the last
    full block stay staged as packed bytes. Reading rows from ``start`` on copies only the blocks
    that hold them, so a recorder that reads the new rows every few hundred ticks costs time
    in proportion to what is new, not to the whole session.
    """

    def __init__(self) -> None:
        self._sealed: list[np.ndarray] = []
        self._staged = bytearray()
        self._rows = 0
        self._released = 0  # rows at the start whose blocks were let go (release)
        self.contacts: deque[Contact] = deque(maxlen=CONTACTS_KEPT)
        """The body's contacts with obstacles (``robot.contact.Contact``), oldest first: an
        event beside the rows, not a column (a contact is rare)."""
        self.contact_count = 0

    def note_contact(self, contact: Contact) -> None:
        """Keep one contact (dated: ``contact.time_s`` on the robot's clock)."""
        self.contacts.append(contact)
        self.contact_count += 1

    def contacts_from(self, number: int) -> list[Contact]:
        """The contacts numbered ``number`` on (0 = the first ever), those still kept."""
        new = self.contact_count - number
        if new <= 0:
            return []
        return list(self.contacts)[-min(new, len(self.contacts)):]

    def append(self, row: tuple[float, ...]) -> None:
        """Add one row (a tuple of ``WIDTH`` numbers in column order: floats, or ints and
        bools, which are stored as their float64 values)."""
        self._staged += _pack(*row)
        self._rows += 1
        if len(self._staged) >= BLOCK_BYTES:
            self._sealed.append(_unpack(self._staged))
            self._staged = bytearray()

    def __len__(self) -> int:
        return self._rows

    def table(self, start: int = 0) -> np.ndarray:
        """Rows from ``start`` on, as an (n, WIDTH) float64 array (a new array). Rows let go
        by :meth:`release` are not there any more: the table then starts at the first kept
        row."""
        start = max(self._released, start) - self._released
        first_block = min(start // BLOCK_ROWS, len(self._sealed))
        parts = self._sealed[first_block:]
        if self._staged:
            parts.append(_unpack(self._staged))
        if not parts:
            return np.empty((0, WIDTH))
        return np.concatenate(parts)[start - first_block * BLOCK_ROWS:]

    def release(self, before: int) -> None:
        """Let go of the sealed blocks whose rows all lie before row ``before`` (a consumer,
        the recorder, has streamed them out), so that a long session's telemetry does not
        grow without bound. Row numbers and ``len`` stay as they were."""
        while self._sealed and self._released + BLOCK_ROWS <= before:
            del self._sealed[0]
            self._released += BLOCK_ROWS

    @property
    def first_row(self) -> int:
        """The number of the oldest row still kept (0 until :meth:`release` let some go)."""
        return self._released

    def columns(self, start: int = 0) -> dict[str, np.ndarray]:
        """Rows from ``start`` on, as a dict of 1-D arrays by column name."""
        table = self.table(start)
        return {name: table[:, i] for i, name in enumerate(COLUMNS)}

    def copy(self) -> Telemetry:
        """An independent copy."""
        other = Telemetry()
        other._sealed = list(self._sealed)  # sealed blocks are never written again
        other._staged = bytearray(self._staged)
        other._rows = self._rows
        other._released = self._released
        other.contacts = deque(self.contacts, maxlen=CONTACTS_KEPT)
        other.contact_count = self.contact_count
        return other


_pack = ROW.pack


def _unpack(staged: bytearray) -> np.ndarray:
    """Packed rows as a new (n, WIDTH) float64 array (a copy: the bytes go on growing)."""
    return np.frombuffer(bytes(staged), dtype=np.float64).reshape(-1, WIDTH)
