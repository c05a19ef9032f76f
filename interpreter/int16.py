"""The language's one number type: 2-byte signed integers that wrap as C's int16 does."""

from __future__ import annotations

INT16_MIN = -32768
INT16_MAX = 32767


def wrap16(value: int) -> int:
    """``value`` reduced to -32768..32767 modulo 65536 (two's-complement wrap-around)."""
    return ((value + 32768) & 0xFFFF) - 32768
