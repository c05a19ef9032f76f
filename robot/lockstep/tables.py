"""The programs of a fleet side by side: every distinct :class:`Program`'s tables concatenated
into flat arrays, and each robot's offset into them, so that one fancy index per field reads
the active command of every robot at once."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robot.lockstep.program import Program


@dataclass(frozen=True)
class FleetTables:
    """Flat tables (index ``base[robot] + k`` for slow command k of that robot's program):
    the fields of :class:`Program` with ``frame`` split into ``fx``, ``fy``, ``ft``, ``fc``,
    ``fs``; ``tail_start`` made global into ``tails``. Per robot: ``base``, ``size`` (K),
    ``barrier_base`` (offset into ``barriers``, ``barrier_pose``, ``barrier_sets``),
    ``barrier_count``, ``start_pose`` (N, 3) and ``sets_start`` (N,)."""

    kind: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    ft: np.ndarray
    fc: np.ndarray
    fs: np.ndarray
    end_x_mm: np.ndarray
    is_stop: np.ndarray
    value: np.ndarray
    next_move: np.ndarray
    next_is_path: np.ndarray
    last_speed: np.ndarray
    tail_start: np.ndarray
    tail_len: np.ndarray
    tails: np.ndarray
    barriers: np.ndarray
    barrier_pose: np.ndarray
    barrier_sets: np.ndarray
    base: np.ndarray
    size: np.ndarray
    barrier_base: np.ndarray
    barrier_count: np.ndarray
    start_pose: np.ndarray
    sets_start: np.ndarray

    def taken(self, rows: np.ndarray) -> FleetTables:
        """The tables of robots ``rows`` (indexes into these robots; the flat tables are
        shared)."""
        return dataclasses.replace(
            self, base=self.base[rows], size=self.size[rows],
            barrier_base=self.barrier_base[rows], barrier_count=self.barrier_count[rows],
            start_pose=self.start_pose[rows], sets_start=self.sets_start[rows])

    @staticmethod
    def of(programs: Sequence[Program]) -> FleetTables:
        """The tables of robots running ``programs`` (one per robot; a program object shared
        by many robots is stored once)."""
        distinct: dict[int, int] = {}
        unique: list[Program] = []
        for p in programs:
            if id(p) not in distinct:
                distinct[id(p)] = len(unique)
                unique.append(p)
        which = np.array([distinct[id(p)] for p in programs], np.int64)
        sizes = np.array([p.size for p in unique], np.int64)
        bases = np.concatenate(([0], np.cumsum(sizes)[:-1])).astype(np.int64)
        tail_sizes = np.array([len(p.tails) for p in unique], np.int64)
        tail_bases = np.concatenate(([0], np.cumsum(tail_sizes)[:-1])).astype(np.int64)
        b_sizes = np.array([len(p.barriers) for p in unique], np.int64)
        b_bases = np.concatenate(([0], np.cumsum(b_sizes)[:-1])).astype(np.int64)

        def cat(get: str, dtype: type | None = None) -> np.ndarray:
            parts = [np.asarray(getattr(p, get)) for p in unique]
            out = np.concatenate(parts) if parts else np.zeros(0)
            return out.astype(dtype) if dtype is not None else out

        frames = np.concatenate([p.frame.reshape(-1, 5) for p in unique])
        tail_start = np.concatenate([p.tail_start + tb for p, tb in zip(unique, tail_bases,
                                                                         strict=True)])
        return FleetTables(
            kind=cat("kind", np.int8), fx=frames[:, 0].copy(), fy=frames[:, 1].copy(),
            ft=frames[:, 2].copy(), fc=frames[:, 3].copy(), fs=frames[:, 4].copy(),
            end_x_mm=cat("end_x_mm", np.float64), is_stop=cat("is_stop", bool),
            value=cat("value", np.float64), next_move=cat("next_move", np.int64),
            next_is_path=cat("next_is_path", bool), last_speed=cat("last_speed", np.float64),
            tail_start=tail_start.astype(np.int64), tail_len=cat("tail_len", np.int64),
            tails=cat("tails", np.float64), barriers=cat("barriers", np.int64),
            barrier_pose=np.concatenate([p.barrier_pose for p in unique]).reshape(-1, 3),
            barrier_sets=cat("barrier_sets", bool),
            base=bases[which], size=sizes[which], barrier_base=b_bases[which],
            barrier_count=b_sizes[which],
            start_pose=np.array([p.start_pose for p in unique], np.float64).reshape(-1, 3)[
                which],
            sets_start=np.array([p.sets_start for p in unique], bool)[which],
        )
