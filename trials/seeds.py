"""Per-run random streams: each run's Generator comes from (seed, maneuver, run index) through
numpy's SeedSequence, so a run's numbers depend on nothing else (not on the worker that ran
it, nor on the other maneuvers or runs)."""

from __future__ import annotations

import zlib

import numpy as np


def maneuver_key(name: str) -> int:
    """A stable 32-bit number for a maneuver name (CRC-32 of its UTF-8 bytes)."""
    return zlib.crc32(name.encode("utf-8"))


def run_seed_sequence(seed: int, maneuver: str, run_index: int) -> np.random.SeedSequence:
    """The SeedSequence of run ``run_index`` of ``maneuver`` in a trial seeded with ``seed``."""
    if seed < 0 or run_index < 0:
        raise ValueError(f"seed and run index must be >= 0, got {seed}, {run_index}")
    return np.random.SeedSequence([seed, maneuver_key(maneuver), run_index])


def run_rng(seed: int, maneuver: str, run_index: int) -> np.random.Generator:
    """The Generator of one run (see :func:`run_seed_sequence`)."""
    return np.random.default_rng(run_seed_sequence(seed, maneuver, run_index))
