"""A robot and a master written from DESIGN.md's "Wire protocol" section alone, to test ours
against: they import nothing of this project (standard library and pyserial only).

DESIGN.md, as these peers read it: 8N1; the master writes one command byte, the robot writes
the same byte back at its next poll (10 ms). A type (L F M A H S C 1..8): the byte and its
echo, nothing else. B type: after the echo the master writes the parameters, int16 LE, and one
byte, the sum of the parameter bytes & 0xFF; the robot answers ACK 0x06, NAK 0x15 (bad sum) or
CAN 0x18 (refused). G GO x y t e, Q STOP x y t, R GOREL x y t e, T SET x y t, U GSET x y t,
P SPIN t, V VELOCITY v; X RUN: n, then n times an opcode byte (G Q R P V) and its parameters,
the sum over every byte after the echo. C type: Z GET, N GGET: after the echo the robot writes
x, y, theta, s (int16 LE) and the sum of those 8 bytes. s: bit0 LOGON, bit1 MANUAL, bit2 IDLE,
bit3 HOLD, bit4 ERROR, bit5 OBSTACLE, bits 8..15 the count of accepted slow commands mod 256.
"""

from __future__ import annotations

import math
import os
import select
import struct
import threading
import time
import tty

PARAMS = {"G": 4, "Q": 3, "R": 4, "T": 3, "U": 3, "P": 1, "V": 1}
SLOW = "GQRPV"
A_TYPE = "LFMAHSC12345678"
ACK, NAK, CAN = 0x06, 0x15, 0x18
ECHO_TIMEOUT_S = 1.0


def total(data: bytes) -> int:
    return sum(data) & 0xFF


class DesignRobot:
    """A robot on a fresh pty (``device`` is what the master opens), answering DESIGN.md's
    packets in a thread. Slow commands are carried out one per ``work_polls`` polls, each
    moving the robot straight to the pose it names. ``received`` lists every packet it acted
    on: (type, parameters)."""

    def __init__(self, capacity: int = 8, work_polls: int = 2) -> None:
        self.fd, slave = os.openpty()
        tty.setraw(slave)
        self.device = os.ttyname(slave)
        self._slave = slave
        self.capacity = capacity
        self.work_polls = work_polls
        self.logged_on = self.manual = self.hold = False
        self.fifo: list[tuple[str, tuple[int, ...]]] = []
        self.accepted = 0
        self.pose = [0.0, 0.0, 0.0]  # mm, mm, 0.1 degree
        self.received: list[tuple[str, tuple[int, ...]]] = []
        self.ignored: list[int] = []
        self.refused = 0
        self._buf = bytearray()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5)
        os.close(self.fd)
        os.close(self._slave)

    def status(self) -> int:
        s = (1 if self.logged_on else 0) | (2 if self.manual else 0) | (8 if self.hold else 0)
        if not self.fifo:
            s |= 4
        return s | (self.accepted % 256) << 8

    def _write(self, data: bytes) -> None:
        os.write(self.fd, data)

    def _read_more(self, need: int, limit_s: float = 0.1) -> bool:
        """Wait up to ``limit_s`` until ``need`` bytes are buffered (0: take what is there)."""
        end = time.monotonic() + limit_s
        while True:
            ready, _, _ = select.select([self.fd], [], [], 0.005 if limit_s else 0.0)
            if ready:
                try:
                    self._buf += os.read(self.fd, 256)
                except OSError:
                    return False
            if len(self._buf) >= need or time.monotonic() >= end:
                return len(self._buf) >= need

    def _run(self) -> None:
        polls = 0
        while not self._stop.is_set():
            time.sleep(0.01)
            polls += 1
            if self.fifo and not self.hold and not self.manual and polls % self.work_polls == 0:
                self._carry_out(*self.fifo.pop(0))
            if not self._read_more(1, 0.0):
                continue
            code = chr(self._buf.pop(0))
            if code in A_TYPE:
                self._write(code.encode())
                self._a_type(code)
            elif code in PARAMS or code == "X":
                self._write(code.encode())
                self._b_type(code)
            elif code in "ZN":
                self._write(code.encode())
                body = struct.pack("<hhhH", round(self.pose[0]), round(self.pose[1]),
                                   round(self.pose[2]), self.status())
                self._write(body + bytes([total(body)]))
            else:
                self.ignored.append(ord(code))

    def _a_type(self, code: str) -> None:
        if code == "L":
            self.logged_on = True
        elif not self.logged_on:
            return
        elif code in "FMAHS":
            attr, value = {"F": ("logged_on", False), "M": ("manual", True),
                           "A": ("manual", False), "H": ("hold", True),
                           "S": ("hold", False)}[code]
            setattr(self, attr, value)
        elif code == "C":
            self.fifo.clear()
            self.hold = False
        elif self.manual:
            self.pose[0] += 10.0  # a jog
        else:
            return
        self.received.append((code, ()))

    def _b_type(self, code: str) -> None:
        items, body = self._b_body(code)
        if items is None or body is None:
            return
        if not self.logged_on:
            self._write(bytes([CAN]))
            return
        slow = [it for it in items if it[0] in SLOW]
        if len(self.fifo) + len(slow) > self.capacity:
            self.refused += 1
            self._write(bytes([CAN]))
            return
        for item in items:
            self.received.append(item)
            if item[0] in SLOW:
                self.fifo.append(item)
                self.accepted += 1
            else:
                self._carry_out(*item)
        self._write(bytes([ACK]))

    def _b_body(self, code: str) -> tuple[list[tuple[str, tuple[int, ...]]] | None,
                                          bytes | None]:
        if code != "X":
            n = 2 * PARAMS[code]
            if not self._read_more(n + 1):
                self._buf.clear()
                return None, None
            body, check = bytes(self._buf[:n]), self._buf[n]
            del self._buf[: n + 1]
            if total(body) != check:
                self._write(bytes([NAK]))
                return None, None
            return [(code, struct.unpack(f"<{n // 2}h", body))], body
        if not self._read_more(2):
            return None, None
        (count,) = struct.unpack("<h", bytes(self._buf[:2]))
        pos, items = 2, []
        for _ in range(max(0, count)):
            if not self._read_more(pos + 1) or chr(self._buf[pos]) not in SLOW:
                self._buf.clear()
                self._write(bytes([NAK]))
                return None, None
            op = chr(self._buf[pos])
            n = 2 * PARAMS[op]
            if not self._read_more(pos + 1 + n):
                return None, None
            items.append((op, struct.unpack(f"<{n // 2}h", bytes(self._buf[pos + 1:pos + 1 + n]))))
            pos += 1 + n
        if not self._read_more(pos + 1):
            return None, None
        body, check = bytes(self._buf[:pos]), self._buf[pos]
        del self._buf[: pos + 1]
        if total(body) != check or not items:
            self._write(bytes([NAK]))
            return None, None
        return items, body

    def _carry_out(self, code: str, p: tuple[int, ...]) -> None:
        if code in "GR":
            x, y, t, e = p
            if code == "R":  # relative to where it stands
                a = math.radians(self.pose[2] / 10.0)
                x, y = (self.pose[0] + x * math.cos(a) - y * math.sin(a),
                        self.pose[1] + x * math.sin(a) + y * math.cos(a))
                t = self.pose[2] + t
            a = math.radians(t / 10.0)
            self.pose = [x + e * math.cos(a), y + e * math.sin(a), float(t)]
        elif code in "QTU":
            self.pose = [float(p[0]), float(p[1]), float(p[2])]
        elif code == "P":
            self.pose[2] += p[0]


class DesignMaster:
    """A master on a pyserial port, exchanging DESIGN.md's packets one at a time."""

    def __init__(self, url: str) -> None:
        import serial

        # DESIGN.md leaves the echo timeout to the master: a generous one, since the robot
        # under test shares a loaded machine (an answer, when it comes, is at once).
        self.port = serial.serial_for_url(url, baudrate=9600, timeout=ECHO_TIMEOUT_S)

    def close(self) -> None:
        self.port.close()

    def _echo(self, code: str) -> None:
        self.port.reset_input_buffer()
        self.port.write(code.encode())
        echo = self.port.read(1)
        if echo != code.encode():
            raise AssertionError(f"{code}: echo {echo!r}")

    def a(self, code: str) -> None:
        """An A command: the byte and its echo."""
        self._echo(code)

    def b(self, code: str, *params: int, good: bool = True) -> int:
        """A B command; the reply byte. ``good=False`` sends a wrong sum."""
        body = struct.pack(f"<{len(params)}h", *params)
        return self._send_b(code, body, good)

    def run(self, items: list[tuple[str, tuple[int, ...]]]) -> int:
        """RUN with coded commands; the reply byte."""
        body = struct.pack("<h", len(items)) + b"".join(
            op.encode() + struct.pack(f"<{len(p)}h", *p) for op, p in items)
        return self._send_b("X", body, True)

    def _send_b(self, code: str, body: bytes, good: bool) -> int:
        """Echo, parameters, reply byte; after anything but ACK/NAK/CAN (the robot dropped the
        packet: this master was slower than its packet timeout) leave the line quiet, try
        again (at most 3 times)."""
        for _ in range(3):
            self._echo(code)
            self.port.write(body + bytes([(total(body) + (0 if good else 1)) & 0xFF]))
            reply = self.port.read(1)
            if len(reply) == 1 and reply[0] in (ACK, NAK, CAN):
                return reply[0]
            time.sleep(0.2)
        raise AssertionError(f"{code}: no reply byte after 3 tries")

    def c(self, code: str) -> tuple[int, int, int, int]:
        """GET (Z) or GGET (N): x, y, theta, s."""
        self._echo(code)
        data = self.port.read(9)
        if len(data) != 9 or total(data[:8]) != data[8]:
            raise AssertionError(f"{code}: reply {data.hex()}")
        return struct.unpack("<hhhH", data[:8])

    def silent(self, byte: int, wait_s: float = 0.1) -> bool:
        """True when the robot does not echo ``byte`` (a type it does not have)."""
        self.port.reset_input_buffer()
        self.port.write(bytes([byte]))
        self.port.timeout = wait_s
        try:
            return self.port.read(1) == b""
        finally:
            self.port.timeout = ECHO_TIMEOUT_S
