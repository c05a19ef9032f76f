"""Constants and unit conversions of the wire format (DESIGN.md "Wire protocol", docs/protocol.md).

Every parameter on the wire is an int16, little-endian, two's complement: positions in mm,
angles in 0.1 degree, speeds in mm/s. Type bytes are ASCII letters and digits (paper Table 1)
plus the extensions ``W`` (FIFO room) and ``Y`` (true pose, emulator only).
"""

from __future__ import annotations

import math
import struct

ACK = 0x06
"""Reply byte: the packet was accepted and carried out (or queued)."""
NAK = 0x15
"""Reply byte: checksum or format wrong; nothing was done; the master may resend."""
CAN = 0x18
"""Reply byte: refused (FIFO full, value out of range, wrong mode); nothing was done."""
REPLY_BYTES = (ACK, NAK, CAN)

A_CODES = "LFMAHSC12345678"
"""A type: command byte, echo, confirmation byte (extension), reply byte."""
B_PARAM_COUNTS = {"G": 4, "Q": 3, "R": 4, "T": 3, "U": 3, "P": 1, "V": 1}
"""B type (except RUN): number of int16 parameters after the echo."""
RUN_CODE = "X"
"""RUN: n, then n coded commands (opcode byte and its parameters), then one checksum."""
RUN_OPCODES = "GQRPV"
"""Opcodes a RUN batch may carry: the slow commands."""
MAX_RUN = 64
"""Most coded commands in one RUN packet; the robot NAKs n outside 1..MAX_RUN."""
POSE_CODES = "ZN"
"""C type GET (path frame) and GGET (reference frame): x, y, theta, s."""
ROOM_CODE = "W"
"""C type extension: free FIFO slots and status word."""
TRUTH_CODE = "Y"
"""C type extension, emulator only: true and estimated pose as int32 (um, urad), status."""
C_CODES = POSE_CODES + ROOM_CODE + TRUTH_CODE
B_CODES = "".join(B_PARAM_COUNTS) + RUN_CODE
ALL_CODES = A_CODES + B_CODES + C_CODES

C_PAYLOAD_LEN = {"Z": 9, "N": 9, "W": 5, "Y": 27}
"""Bytes the robot writes after the echo of a C query, checksum included."""

INT16_MIN = -32768
INT16_MAX = 32767
INT32_MIN = -(2**31)
INT32_MAX = 2**31 - 1
BITS_PER_BYTE = 10
"""8N1: start bit, eight data bits, stop bit."""


def checksum(data: bytes) -> int:
    """The paper's checksum: the sum of the bytes, modulo 256."""
    return sum(data) & 0xFF


def confirm_byte(code: str) -> int:
    """The A-type confirmation byte the master sends after a good echo: the complement."""
    return ~ord(code) & 0xFF


def pack_int16(values: tuple[int, ...] | list[int]) -> bytes:
    """int16 values -> little-endian bytes (2 per value)."""
    return struct.pack(f"<{len(values)}h", *values)


def unpack_int16(data: bytes) -> tuple[int, ...]:
    """Little-endian bytes (even length) -> int16 values."""
    return struct.unpack(f"<{len(data) // 2}h", data)


def byte_time_s(baud: int) -> float:
    """Seconds one 8N1 byte takes on the line at ``baud``."""
    return BITS_PER_BYTE / baud


def mm_to_wire(value_mm: float) -> int:
    """mm -> int16 mm (rounded)."""
    return round(value_mm)


def rad_to_wire(theta_rad: float) -> int:
    """radians -> int16 in 0.1 degree (rounded, not wrapped)."""
    return round(math.degrees(theta_rad) * 10.0)


def heading_to_wire(theta_rad: float) -> int:
    """A reported heading: wrapped to [-180, 180) degrees, then int16 in 0.1 degree."""
    deg = (math.degrees(theta_rad) + 180.0) % 360.0 - 180.0
    value = round(deg * 10.0)
    return -1800 if value >= 1800 else value


def wire_to_rad(value_ddeg: int) -> float:
    """int16 in 0.1 degree -> radians."""
    return math.radians(value_ddeg / 10.0)
