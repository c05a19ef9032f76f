"""GGET polling over a real pty: exchanges per second against the limit the line allows.

Starts `workbench robot serve --pty --baud B --poll-ms P` for each case, polls GGET through a
:class:`protocol.link.MasterLink` for a few seconds, and prints the measured rate beside the
limit computed from the bytes per exchange, the baud rate and the poll period:

    wire_s  = bytes_per_exchange * 10 / baud          (8N1; GGET: N, echo, 8 data + checksum)
    limit   = 1 / (poll_s * ceil(wire_s / poll_s))

The robot sees the command byte only at an input poll and writes echo and payload then; the
master's next command byte can arrive no sooner than one exchange's wire time later, so an
exchange occupies a whole number of poll periods.

Run:  python benchmarks/bench_protocol.py [--seconds 3]
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import time

from protocol import wire
from protocol.link import LinkConfig, MasterLink

GGET_BYTES = 1 + 1 + wire.C_PAYLOAD_LEN["N"]
"""Command byte, echo, x y theta s and the checksum."""
CASES = [(9600, 10.0), (115200, 10.0), (9600, 5.0), (115200, 5.0)]


def limit_per_s(baud: int, poll_s: float, nbytes: int = GGET_BYTES) -> float:
    """The most exchanges per second the line and the robot's poll allow."""
    wire_s = nbytes * wire.BITS_PER_BYTE / baud
    return 1.0 / (poll_s * math.ceil(wire_s / poll_s - 1e-9))


def measure(baud: int, poll_ms: float, seconds: float) -> tuple[float, int]:
    """GGET exchanges per second over a pty to a fresh emulator process."""
    proc = subprocess.Popen(
        [sys.executable, "-c", "from workbench.cli import main; main()", "robot", "serve",
         "--pty", "--baud", str(baud), "--poll-ms", str(poll_ms)],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert proc.stdout is not None
        device = proc.stdout.readline().strip()
        link = MasterLink(device, LinkConfig(baud=baud))
        for _ in range(5):  # warm up, and fall into step with the robot's poll
            link.pose()
        n = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < seconds:
            link.pose()
            n += 1
        rate = n / (time.perf_counter() - t0)
        faults = sum(link.stats.faults.values())
        link.close()
        proc.wait(10)
        return rate, faults
    finally:
        proc.kill()
        proc.wait()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=3.0, help="polling time per case")
    args = parser.parse_args()
    print(f"GGET polling over a pty, {GGET_BYTES} bytes per exchange, "
          f"{args.seconds:g} s per case")
    print(f"{'baud':>7} {'poll ms':>8} {'wire ms':>8} {'limit/s':>8} {'measured/s':>11} "
          f"{'ratio':>6} {'faults':>6}")
    worst = math.inf
    for baud, poll_ms in CASES:
        limit = limit_per_s(baud, poll_ms / 1000.0)
        rate, faults = measure(baud, poll_ms, args.seconds)
        worst = min(worst, rate / limit)
        wire_ms = GGET_BYTES * 10 / baud * 1000
        print(f"{baud:>7} {poll_ms:>8g} {wire_ms:>8.2f} {limit:>8.1f} {rate:>11.1f} "
              f"{rate / limit:>6.1%} {faults:>6}")
    print(f"worst ratio {worst:.1%} (target >= 80%)")
    print(f"at 9600 baud with the paper's 10 ms poll a robot sustains "
          f"{limit_per_s(9600, 0.010):.0f} GGET exchanges per second "
          f"(the line alone would allow {9600 / (10 * GGET_BYTES):.1f}/s)")


if __name__ == "__main__":
    main()
