"""Per-tick telemetry in columns: numpy arrays, not a Python object per tick. (Which ticks
are kept is the robot's choice: ``robot.sim`` keeps one a second while a robot rests.)

A row (:data:`STORED`) is kept as it is cheapest to take from the robot, in three parts:

- what changes every tick (:data:`PER_TICK`: time, poses, the temporary target in its path
  frame, wheels, pulses), packed at once into the bytes of float64 values (``struct``, about
  0.2 us) and staged in a list (:attr:`Telemetry.inbox`: a bare ``list.append``); when
  read, the staged rows are sealed into float64 blocks of ``BLOCK_ROWS`` rows;
- the robot's state (:data:`STATE`: its path frame by number, :meth:`Telemetry.frame_number`,
  status word, active command, FIFO depth) and its sonar (:data:`SONAR`), which change a few
  times a run (the sonar only while it sees something): each kept once per change
  (:meth:`Telemetry.note_state`, :meth:`Telemetry.note_sonar`, for the rows from the next
  one on).

Reading (:meth:`Telemetry.table`, :meth:`Telemetry.columns`) gives the columns of
:data:`COLUMNS`, every row with the state and sonar noted last before it, the path-frame pose
and the target computed for all rows at once from the frames, with the same floating-point
operations in the same order as ``Executive.path_pose`` and ``Executive.target`` (bit for
bit; tests/test_robot_telemetry.py).
"""

from __future__ import annotations

import math
import pickle
import struct
from collections import deque
from collections.abc import Collection, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, SupportsIndex

import numpy as np

from robot.change_log import ChangeLog
from robot.frames import TWO_PI

if TYPE_CHECKING:
    from robot.contact import Contact
    from robot.frames import Pose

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
echo point is ``echo_*`` and whose sonar stood at ``sonar_x/y_mm``. ``path_*`` is the
dead-reckoned pose in the path frame, theta wrapped to [-pi, pi).
Angles are not wrapped otherwise (they are continuous over the run)."""

INDEX = {name: i for i, name in enumerate(COLUMNS)}
WIDTH = len(COLUMNS)

STORED: tuple[str, ...] = (
    *COLUMNS[:INDEX["path_x_mm"]],  # time, true and estimated pose
    "frame", "aim_x_mm", "aim_y_mm", "aim_frame",
    *COLUMNS[INDEX["cmd_left_mm_s"]:],  # wheels, pulses, status, sonar
)
"""A row as :meth:`Telemetry.append` takes it and :meth:`Telemetry.stored` gives it: the
columns of :data:`COLUMNS` but for the path pose and the target, and instead ``frame``, the
number of the path frame (:meth:`Telemetry.frame_number`), ``aim_x/y_mm``, the temporary
target in the frame numbered ``aim_frame`` (NaN, and -1, when there is none: a row without
a target reads back with ``aim_frame`` -1)."""

STORED_INDEX = {name: i for i, name in enumerate(STORED)}
STORED_WIDTH = len(STORED)
_PATH = ("path_x_mm", "path_y_mm", "path_theta_rad")
_TARGET = ("target_x_mm", "target_y_mm")
_DERIVED = _PATH + _TARGET
"""The columns computed when read, not stored."""
assert set(COLUMNS) - set(STORED) == set(_DERIVED)

STATE: tuple[str, ...] = ("frame", "aim_frame", "status", "active_seq", "fifo_depth")
"""The stored columns kept once per change by :meth:`Telemetry.note_state`."""
SONAR: tuple[str, ...] = COLUMNS[INDEX["sonar_early_mm"]:]
"""The stored columns kept once per change by :meth:`Telemetry.note_sonar`."""
PER_TICK: tuple[str, ...] = tuple(name for name in STORED if name not in STATE + SONAR)
"""The stored columns of every row, in the order of a packed row (:data:`ROW`)."""

BLOCK_ROWS = 4096
ROW = struct.Struct(f"={len(PER_TICK)}d")
"""One row's :data:`PER_TICK` values as bytes: native float64 values, the memory layout of
a numpy row."""
CONTACTS_KEPT = 1000
"""Contacts a telemetry keeps (the newest; :attr:`Telemetry.contact_count` counts them all)."""

_AT = {part: [STORED_INDEX[name] for name in part] for part in (PER_TICK, STATE, SONAR)}
"""Where each part's columns stand in a row of :data:`STORED`."""


@dataclass(frozen=True)
class TelemetryDrain:
    """Rows taken out of a :class:`Telemetry` (:meth:`Telemetry.drain`) to be added to
    another (:meth:`Telemetry.absorb`): a telemetry read in another process, fed by the
    one a robot appends to.

    ``first_row``: the number of the first row; ``packed``: the rows' :data:`PER_TICK`
    values, :data:`ROW` after :data:`ROW`; ``state`` and ``sonar``: the change-log entries
    (row, packed values) noted for these rows; ``frames``: the path frames numbered since
    the last drain (x_mm, y_mm, theta_rad, cos, sin); ``contacts``: the contacts since,
    the newest :data:`CONTACTS_KEPT` of ``contact_count`` in all.

    Picklable; with pickle protocol 5 ``packed`` goes out of band (a ``PickleBuffer``: a
    writer given ``buffer_callback`` sends the rows' bytes as they are, without copying
    them into the pickle)."""

    first_row: int
    packed: bytes
    state: tuple[tuple[int, bytes], ...]
    sonar: tuple[tuple[int, bytes], ...]
    frames: tuple[tuple[float, float, float, float, float], ...]
    contacts: tuple[Contact, ...]
    contact_count: int

    def __post_init__(self) -> None:
        if self.first_row < 0 or len(self.packed) % ROW.size:
            raise ValueError(f"a telemetry drain of {len(self.packed)} bytes from row "
                             f"{self.first_row}: not whole rows of {ROW.size} bytes")

    @property
    def rows(self) -> int:
        """How many rows it holds."""
        return len(self.packed) // ROW.size

    def __reduce_ex__(self, protocol: SupportsIndex) -> tuple[Any, ...]:
        packed: Any = self.packed
        if int(protocol) >= 5:
            packed = pickle.PickleBuffer(packed)
        return (_drain, (self.first_row, packed, self.state, self.sonar, self.frames,
                         self.contacts, self.contact_count))


def _drain(first_row: int, packed: Any, *rest: Any) -> TelemetryDrain:
    """A :class:`TelemetryDrain` unpickled (``packed`` any bytes-like object)."""
    return TelemetryDrain(first_row, bytes(packed), *rest)


class Telemetry:
    """A growing table with the columns of :data:`COLUMNS`.

    Full blocks of ``BLOCK_ROWS`` rows are sealed as float64 arrays when the table is read
    (or measured); the rows after the last full block stay staged as packed rows. Reading
    rows from ``start`` on copies only the blocks that hold them, so a recorder that reads
    the new rows every few hundred ticks costs time in proportion to what is new, not to
    the whole session.
    """

    def __init__(self) -> None:
        self._sealed: list[np.ndarray] = []
        self._staged: list[bytes] = []  # packed rows after the sealed ones
        self._released = 0  # rows at the start whose blocks were let go (release)
        self._state = ChangeLog(len(STATE))
        self._sonar = ChangeLog(len(SONAR))
        self._frames: list[tuple[float, float, float, float, float]] = []
        self._frame_table: tuple[int, np.ndarray] | None = None  # of the first k frames
        self._last_frame: Pose | None = None  # the frame numbered last, and its number
        self._last_number = -1
        self.contacts: deque[Contact] = deque(maxlen=CONTACTS_KEPT)
        """The body's contacts with obstacles (``robot.contact.Contact``), oldest first: an
        event beside the rows, not a column (a contact is rare)."""
        self.contact_count = 0
        self._frames_drained = 0  # frames and contacts given to drains so far (drain)
        self._contacts_drained = 0
        self._drained = False
        self._absorbed = False

    def frame_number(self, frame: Pose) -> int:
        """The number of path frame ``frame`` (x_mm, y_mm, theta_rad in the reference frame)
        for the rows' ``frame`` and ``aim_frame``: the last number again when ``frame`` is
        the very object numbered last (a robot keeps its frame while it tracks a path), else
        a new one. Its cosine and sine are ``math.cos`` and ``math.sin`` of theta, as the
        executive takes them."""
        if frame is self._last_frame:
            return self._last_number
        x, y, theta = frame
        self._frames.append((x, y, theta, math.cos(theta), math.sin(theta)))
        self._last_frame, self._last_number = frame, len(self._frames) - 1
        return self._last_number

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

    def _rows(self) -> int:
        return self._released + BLOCK_ROWS * len(self._sealed) + len(self._staged)

    def note_state(self, frame: int, aim_frame: int, status: int, active_seq: int,
                   fifo_depth: int) -> None:
        """The :data:`STATE` values of the next row appended and of the rows after it, until
        noted again (a row without a target reads back ``aim_frame`` -1 whatever is noted)."""
        self._state.note(self._rows(), _STATE_ROW.pack(frame, aim_frame, status, active_seq,
                                                       fifo_depth))

    def note_sonar(self, early_mm: float, range_mm: float, echo_x_mm: float, echo_y_mm: float,
                   sonar_x_mm: float, sonar_y_mm: float) -> None:
        """The :data:`SONAR` values of the next row appended and of the rows after it, until
        noted again."""
        self._sonar.note(self._rows(), _SONAR_ROW.pack(early_mm, range_mm, echo_x_mm,
                                                       echo_y_mm, sonar_x_mm, sonar_y_mm))

    def append(self, row: tuple[float, ...]) -> None:
        """Add one row: ``STORED_WIDTH`` numbers in the order of :data:`STORED` (floats, or
        ints, stored as their float64 values)."""
        item = row.__getitem__
        self._state.note(self._rows(), _STATE_ROW.pack(*map(item, _AT[STATE])))
        self._sonar.note(self._rows(), _SONAR_ROW.pack(*map(item, _AT[SONAR])))
        self._staged.append(_pack(*map(item, _AT[PER_TICK])))

    @property
    def inbox(self) -> list[bytes]:
        """The list a robot's tick appends its rows' :data:`PER_TICK` values to, packed with
        :data:`ROW` (a bare ``list.append``, about 40 ns; the rows are sealed into blocks when
        read), after noting what changed. The same list for the telemetry's life, also in a
        deep copy of its holder."""
        return self._staged

    def _seal(self) -> None:
        staged = self._staged
        while len(staged) >= BLOCK_ROWS:
            self._sealed.append(_unpack(staged[:BLOCK_ROWS]))
            del staged[:BLOCK_ROWS]

    def __len__(self) -> int:
        self._seal()
        return self._rows()

    def _parts(self, start: int, wanted: Collection[str] | None = None
               ) -> dict[str, np.ndarray]:
        """The stored columns of the rows from ``start`` on, by name: views into a new
        array of the :data:`PER_TICK` columns, and new arrays of the :data:`STATE` and
        :data:`SONAR` columns (of those ``wanted`` only, when given)."""
        self._seal()
        first = max(self._released, start)
        start = first - self._released
        first_block = min(start // BLOCK_ROWS, len(self._sealed))
        parts = self._sealed[first_block:]
        if self._staged:
            parts.append(_unpack(self._staged))
        per_tick = (np.concatenate(parts)[start - first_block * BLOCK_ROWS:] if parts
                    else np.empty((0, len(PER_TICK))))
        n = len(per_tick)
        cols: dict[str, np.ndarray] = {name: per_tick[:, j] for j, name in enumerate(PER_TICK)}
        for names, log in ((STATE, self._state), (SONAR, self._sonar)):
            if wanted is None:
                values = log.at(first, n)
                cols.update((name, values[:, j]) for j, name in enumerate(names))
            else:
                which = [j for j, name in enumerate(names) if name in wanted]
                cols.update(zip([names[j] for j in which], log.columns_at(first, n, which),
                                strict=True))
        return cols

    def stored(self, start: int = 0) -> np.ndarray:
        """Rows from ``start`` on as stored, (n, STORED_WIDTH) float64 (a new array)."""
        cols = self._parts(start)
        out = np.empty((len(cols["time_s"]), STORED_WIDTH))
        for j, name in enumerate(STORED):
            out[:, j] = cols[name]
        out[np.isnan(out[:, STORED_INDEX["aim_x_mm"]]), STORED_INDEX["aim_frame"]] = -1.0
        return out

    def table(self, start: int = 0) -> np.ndarray:
        """Rows from ``start`` on, as an (n, WIDTH) float64 array of :data:`COLUMNS` (a new
        array, in column-major order: each column contiguous). Rows let go by
        :meth:`release` are not there any more: the table then starts at the first kept
        row."""
        cols = self.columns(start)
        out = np.empty((WIDTH, len(cols["time_s"])))
        for i, name in enumerate(COLUMNS):
            out[i] = cols[name]
        return out.T

    def _derived(self, raw: dict[str, np.ndarray], names: Sequence[str] = _DERIVED
                 ) -> dict[str, np.ndarray]:
        """The path pose and the target of stored rows (columns by name), from the frames
        (``Executive.path_pose`` and ``Executive.target``, on arrays): those of the two
        that ``names`` asks for."""
        wanted = set(names)
        if not len(raw["time_s"]):
            return {name: np.empty(0) for name in _DERIVED if name in wanted}
        frames = self._frame_columns()  # x, y, theta, cos, sin
        out: dict[str, np.ndarray] = {}
        if wanted & set(_PATH):
            i = raw["frame"].astype(np.intp)
            fx, fy, ft, fc, fs = (np.take(v, i) for v in frames)
            dx, dy = raw["est_x_mm"] - fx, raw["est_y_mm"] - fy
            out["path_x_mm"] = fc * dx + fs * dy
            out["path_y_mm"] = -fs * dx + fc * dy
            out["path_theta_rad"] = np.remainder(raw["est_theta_rad"] - ft + math.pi,
                                                 TWO_PI) - math.pi
        if wanted & set(_TARGET):
            i = np.maximum(raw["aim_frame"].astype(np.intp), 0)
            ax, ay, _, ac, as_ = (np.take(v, i) for v in frames)
            xd, yd = raw["aim_x_mm"], raw["aim_y_mm"]  # NaN without a target
            out["target_x_mm"] = ax + ac * xd - as_ * yd
            out["target_y_mm"] = ay + as_ * xd + ac * yd
        return out

    def _frame_columns(self) -> np.ndarray:
        """The frames as (5, k) float64: x, y, theta, cos, sin (made again only when frames
        were added: a recorder reads the rows of a long session a batch at a time, and the
        session numbers a frame per path command)."""
        k = len(self._frames)
        if self._frame_table is None or self._frame_table[0] != k:
            self._frame_table = (k, np.array(self._frames).reshape(-1, 5).T)
        return self._frame_table[1]

    def release(self, before: int) -> None:
        """Let go of the sealed blocks whose rows all lie before row ``before`` (a consumer,
        the recorder, has streamed them out), so that a long session's telemetry does not
        grow without bound. Row numbers and ``len`` stay as they were. (The frames stay:
        one per path command.)"""
        self._seal()
        while self._sealed and self._released + BLOCK_ROWS <= before:
            del self._sealed[0]
            self._released += BLOCK_ROWS
        self._state.release(self._released)
        self._sonar.release(self._released)

    @property
    def first_row(self) -> int:
        """The number of the oldest row still kept (0 until :meth:`release` let some go)."""
        return self._released

    def columns(self, start: int = 0, names: Sequence[str] = COLUMNS
                ) -> dict[str, np.ndarray]:
        """Rows from ``start`` on, as a dict of 1-D arrays by column name (the stored columns
        as views into new arrays of the rows: no copy each; the path pose and the target
        computed): the columns ``names`` (of :data:`COLUMNS`; all by default; a reader that
        needs neither the path pose nor the target is spared computing it)."""
        cols = self._parts(start, _needed(names))
        cols.update(self._derived(cols, names))
        return {name: cols[name] for name in names}

    def drain(self) -> TelemetryDrain:
        """Take every row kept out (they count as released: row numbers and ``len`` stay),
        with what :meth:`absorb` needs to read them elsewhere: the change-log entries of
        these rows, the frames and contacts added since the last drain. One ``bytes`` join
        of the staged rows and a copy of the sealed blocks; the robot's inbox stays the same
        list."""
        first = self._released
        stop = self._rows()
        packed = b"".join([block.tobytes() for block in self._sealed] + self._staged)
        self._sealed.clear()
        del self._staged[:]  # the robot appends to this very list
        self._released = stop
        frames = tuple(self._frames[self._frames_drained:])
        self._frames_drained = len(self._frames)
        new_contacts = self.contact_count - self._contacts_drained
        contacts = tuple(self.contacts)[len(self.contacts) - min(new_contacts,
                                                                 len(self.contacts)):]
        self._contacts_drained = self.contact_count
        holding = not self._drained  # the first: with the entries that hold at its row 0
        self._drained = True
        out = TelemetryDrain(first, packed,
                             tuple(self._state.entries(first, stop, holding=holding)),
                             tuple(self._sonar.entries(first, stop, holding=holding)),
                             frames, contacts, self.contact_count)
        self._state.release(stop)
        self._sonar.release(stop)
        return out

    def absorb(self, drain: TelemetryDrain) -> None:
        """Add the rows of ``drain`` (:meth:`drain` of another telemetry, in order: each
        drain starts where the last ended), as if they had been appended here."""
        if not self._absorbed:  # the first: rows numbered from its start
            self._released = drain.first_row
            self._absorbed = True
        if drain.first_row != self._rows():
            raise ValueError(f"a telemetry drain from row {drain.first_row} given to a "
                             f"telemetry of {self._rows()} rows")
        self._state.extend(drain.state)
        self._sonar.extend(drain.sonar)
        size = ROW.size
        packed = drain.packed
        fill = min(len(packed), (-len(self._staged)) % BLOCK_ROWS * size)  # the staged block
        self._staged.extend(packed[i:i + size] for i in range(0, fill, size))
        self._seal()
        block = BLOCK_ROWS * size
        whole = fill + (len(packed) - fill) // block * block
        for start in range(fill, whole, block):  # whole blocks at once, not row by row
            self._sealed.append(np.frombuffer(packed, dtype=np.float64,
                                              count=BLOCK_ROWS * len(PER_TICK),
                                              offset=start).reshape(-1, len(PER_TICK)))
        self._staged.extend(packed[i:i + size] for i in range(whole, len(packed), size))
        self._frames.extend(drain.frames)
        for contact in drain.contacts:
            self.contacts.append(contact)
        self.contact_count = drain.contact_count

    def copy(self) -> Telemetry:
        """An independent copy."""
        other = Telemetry()
        other._sealed = list(self._sealed)  # sealed blocks are never written again
        other._staged = list(self._staged)
        other._released = self._released
        other._state, other._sonar = self._state.copy(), self._sonar.copy()
        other._frames = list(self._frames)
        other._last_frame, other._last_number = self._last_frame, self._last_number
        other.contacts = deque(self.contacts, maxlen=CONTACTS_KEPT)
        other.contact_count = self.contact_count
        other._frames_drained, other._contacts_drained = (self._frames_drained,
                                                          self._contacts_drained)
        other._drained, other._absorbed = self._drained, self._absorbed
        return other


def _needed(names: Sequence[str]) -> set[str]:
    """The stored columns that reading ``names`` of :data:`COLUMNS` takes: those of them
    stored, and what the path pose and the target are computed from."""
    needed = set(names) & set(STORED)
    if set(names) & set(_PATH):
        needed |= {"frame", "est_x_mm", "est_y_mm", "est_theta_rad"}
    if set(names) & set(_TARGET):
        needed |= {"aim_frame", "aim_x_mm", "aim_y_mm"}
    return needed


_pack = ROW.pack
_STATE_ROW = struct.Struct(f"={len(STATE)}d")
_SONAR_ROW = struct.Struct(f"={len(SONAR)}d")


def _unpack(packed: list[bytes]) -> np.ndarray:
    """Packed rows as a new (n, len(PER_TICK)) float64 array (read-only)."""
    return np.frombuffer(b"".join(packed), dtype=np.float64).reshape(-1, len(PER_TICK))
