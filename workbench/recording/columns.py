"""Arrow columns for ``send_columns``, made from numpy arrays without rerun's converters.

A batch of a recording is about 30 columns of 8 entities. Built through rerun's own classes
(``Translation3DBatch``, ``ScalarBatch``, ``ComponentColumn``, ``AnyValues.columns``,
``TimeColumn``) each column costs 5 to 20 us whatever its length: each call checks and
converts its numpy array again (``pa.array`` of a numpy array also asks pandas whether it is
a categorical) and makes its descriptor anew. That fixed cost is what keeps a recording's
batches large. A :class:`ColumnKit` makes the descriptors and arrow types once (one kit per
recorder), and each column is its numpy buffer wrapped as an arrow array (no copy), in a list
array of one value per row, or none. The arrow data are those rerun's classes make
(``pa.ListArray.from_arrays`` of the same offsets and values, the same arrow types), so the
recording is the same (tests/test_recording_square.py compares it with a digest).

Arrays handed to a column must stay unchanged until rerun has sent them: a column wraps
their memory.
"""

from __future__ import annotations

from typing import Any

import numpy as np

SIM_TIME = "sim_time"
WALL_TIME = "wall_time"


class TimeColumn:
    """A column of one timeline's times for ``send_columns`` (rerun's ``TimeColumnLike``):
    an arrow array of durations or timestamps in ns, without the copy and the checks of
    ``rr.TimeColumn``."""

    def __init__(self, timeline: str, times: Any) -> None:
        self.timeline = timeline
        self.times = times

    def timeline_name(self) -> str:
        return self.timeline

    def as_arrow_array(self) -> Any:
        return self.times


class Column:
    """A component column for ``send_columns`` (what ``rr.ComponentColumn`` gives it: the
    component's descriptor and its rows as an arrow list array), or a component batch for
    ``log`` (its descriptor and its values)."""

    def __init__(self, descriptor: Any, array: Any) -> None:
        self.descriptor = descriptor
        self.array = array

    def component_descriptor(self) -> Any:
        return self.descriptor

    def as_arrow_array(self) -> Any:
        return self.array


class ColumnKit:
    """Descriptors, arrow types and unit offsets made once; columns made from numpy arrays.

    Values are float64 (AnyValues, Scalars) or float32 vectors (translations, rotations,
    positions), laid out as rerun's batches lay them out."""

    def __init__(self) -> None:
        import pyarrow as pa
        import rerun as rr
        from rerun import components as rc

        self._pa = pa
        self.translation = rr.Transform3D.descriptor_translation()
        self.quaternion = rr.Transform3D.descriptor_quaternion()
        self.positions = rr.Points2D.descriptor_positions()
        self.scalars = rr.Scalars.descriptor_scalars()
        self.strips_descriptor = rr.LineStrips2D.descriptor_strips()
        self._no_labels = Column(rr.Points2D.descriptor_show_labels(), pa.array([False]))
        self._strip = rc.LineStrip2DBatch._ARROW_DATATYPE
        self._named: dict[str, Any] = {}  # AnyValues components, by name
        self._vec3 = rc.Translation3DBatch._ARROW_DATATYPE
        self._quat = rc.RotationQuatBatch._ARROW_DATATYPE
        self._vec2 = rc.Position2DBatch._ARROW_DATATYPE
        self._f64 = pa.float64()
        self._f32 = pa.float32()
        self._i32 = pa.int32()
        self._i64 = pa.int64()
        self._duration = pa.duration("ns")
        self._timestamp = pa.timestamp("ns")
        self._unit = np.arange(1, dtype=np.int32)  # 0, 1, ..., grown as batches need

    def named(self, name: str) -> Any:
        """The descriptor of AnyValues component ``name`` (as ``rr.AnyValues`` names it)."""
        found = self._named.get(name)
        if found is None:
            from rerun import ComponentDescriptor

            found = self._named[name] = ComponentDescriptor(name)
        return found

    # ------------------------------------------------------------------ arrays

    def _wrap(self, kind: Any, values: np.ndarray) -> Any:
        """``values`` (contiguous, of the arrow type's width) as an arrow array of ``kind``:
        its memory, no copy."""
        return self._pa.Array.from_buffers(kind, len(values), [None, self._pa.py_buffer(values)])

    def f64(self, values: np.ndarray) -> Any:
        """(n,) float64 values as an arrow double array (a copy only when ``values`` is not
        contiguous float64)."""
        return self._wrap(self._f64, np.ascontiguousarray(values, dtype=np.float64))

    def _vectors(self, kind: Any, values: np.ndarray) -> Any:
        flat = np.ascontiguousarray(values, dtype=np.float32).reshape(-1)
        return self._pa.FixedSizeListArray.from_arrays(self._wrap(self._f32, flat), type=kind)

    def vec3(self, values: np.ndarray) -> Any:
        """(n, 3) float32 as rerun's ``Translation3D`` values."""
        return self._vectors(self._vec3, values)

    def quat(self, values: np.ndarray) -> Any:
        """(n, 4) float32 (x, y, z, w) as rerun's ``RotationQuat`` values."""
        return self._vectors(self._quat, values)

    def vec2(self, values: np.ndarray) -> Any:
        """(n, 2) float32 as rerun's ``Position2D`` values."""
        return self._vectors(self._vec2, values)

    # ------------------------------------------------------------------ columns

    def unit_offsets(self, n: int) -> Any:
        """Offsets 0, 1, ..., n (int32, arrow): one value per row."""
        if len(self._unit) < n + 1:
            self._unit = np.arange(max(n + 1, 2 * len(self._unit)), dtype=np.int32)
        return self._wrap(self._i32, self._unit[:n + 1])

    def offsets(self, counts: np.ndarray) -> Any:
        """Offsets (n + 1,) of rows holding ``counts`` (n,) values each (int32, arrow)."""
        out = np.zeros(len(counts) + 1, dtype=np.int32)
        np.cumsum(counts, out=out[1:])
        return self._wrap(self._i32, out)

    def column(self, descriptor: Any, values: Any, offsets: Any) -> Column:
        """The rows of a component: ``values`` (arrow) cut at ``offsets`` (arrow int32,
        :meth:`unit_offsets`, :meth:`offsets`)."""
        return Column(descriptor, self._pa.ListArray.from_arrays(offsets, values))

    def strips(self, strips: list[np.ndarray] | np.ndarray) -> list[Column]:
        """The components of ``rr.LineStrips2D(strips)`` for ``log``: ``strips`` a list of
        (k, 2) arrays or one (n, k, 2) array (cm), as one arrow array of their float32
        points cut at each strip's end (rerun's own makes a Python list of n offsets)."""
        if isinstance(strips, np.ndarray):
            n, k = strips.shape[0], strips.shape[1] if strips.ndim == 3 else 0
            counts = np.full(n, k, dtype=np.int32)
            points = strips.reshape(-1, 2)
        else:
            counts = np.array([len(strip) for strip in strips], dtype=np.int32)
            points = np.concatenate(strips).reshape(-1, 2) if strips else np.zeros((0, 2))
        return [Column(self.strips_descriptor, self._pa.ListArray.from_arrays(
            self.offsets(counts), self.vec2(points), type=self._strip))]

    def points(self, xy: np.ndarray) -> list[Column]:
        """The components of ``rr.Points2D(xy, labels=None, show_labels=False)`` for
        ``log``: (n, 2) positions (cm) and labels not shown."""
        return [Column(self.positions, self.vec2(xy)), self._no_labels]

    def times(self, sim: np.ndarray, wall: np.ndarray | None) -> list[TimeColumn]:
        """Time columns from ``sim`` (n,) ``timedelta64[ns]`` and ``wall`` (n,)
        ``datetime64[ns]`` or None: ``sim_time`` (duration) and ``wall_time`` (timestamp);
        their nanoseconds wrapped as int64 arrow arrays viewed as times (no copy)."""
        out = [TimeColumn(SIM_TIME, self._wrap(self._i64, np.ascontiguousarray(sim).view(
            np.int64)).view(self._duration))]
        if wall is not None:
            out.append(TimeColumn(WALL_TIME, self._wrap(self._i64, np.ascontiguousarray(
                wall).view(np.int64)).view(self._timestamp)))
        return out
