"""A byte-for-byte trace of one stretch of bench_wire_noise's run (``--trace FROM:TO``, in
commands queued): both directions before and after damage, what the robot took and carried
out, the master's faults and rest checks. Written to stderr, line time first."""

from __future__ import annotations

import sys
from typing import Any

from protocol import course
from protocol import link as link_module
from protocol.translate import to_packet


class Tracer:
    """Switches itself on while FROM <= commands queued < TO."""

    def __init__(self, window: tuple[int, int], sent: list[Any], robot: Any, line: Any,
                 link: Any) -> None:
        self.window, self.sent, self.robot, self.line, self.link = window, sent, robot, line, link
        self.on = False
        self.index: dict[Any, int] = {}
        self.indexed = 0
        self._patched = False

    def log(self, text: str) -> None:
        if self.on:
            print(f"{self.line.clock.t:12.3f} {text}", file=sys.stderr)

    def name(self, cmd: Any) -> str:
        try:
            i = self.index.get(to_packet(cmd))
        except Exception:
            i = None
        return f"#{i} {cmd}" if i is not None else str(cmd)

    def check(self) -> None:
        lo, hi = self.window
        for k in range(max(self.indexed, lo - 200), min(len(self.sent), hi + 200)):
            self.index[to_packet(self.sent[k])] = k
        self.indexed = len(self.sent)
        self.on = lo <= len(self.sent) < hi
        if self.on and not self._patched:
            self._patch()

    def _patch(self) -> None:
        self._patched = True
        tracer = self
        for direction in ("to_robot", "to_master"):
            ch = getattr(self.line, direction)
            orig = ch.carry

            def carry(data: bytes, now: float, orig: Any = orig, d: str = direction,
                      ch: Any = ch) -> None:
                if not data:
                    return orig(data, now)
                n0 = len(ch._queue)
                orig(data, now)
                after = ch._queue[-1][1] if len(ch._queue) > n0 else b""
                arrow = "M->R" if d == "to_robot" else "R->M"
                mark = "" if after == data else f"  DAMAGED -> {after.hex(' ')}"
                tracer.log(f"{arrow} {data.hex(' ')}{mark}")
            ch.carry = carry
        robot = self.robot
        orig_submit = robot.submit

        def submit(cmd: Any) -> Any:
            try:
                out = orig_submit(cmd)
                tracer.log(f"ROBOT took {tracer.name(cmd)} fifo={len(robot.fifo)} "
                           f"acc={robot.accepted % 256}")
                return out
            except Exception as exc:
                tracer.log(f"ROBOT refused {tracer.name(cmd)}: {exc}")
                raise
        robot.submit = submit
        orig_drive = robot._drive

        def drive(cmd: Any) -> None:
            orig_drive(cmd)
            pose = tuple(round(v, 1) for v in robot.pose)
            tracer.log(f"ROBOT done {tracer.name(cmd)} pose={pose}")
        robot._drive = drive
        orig_fast = robot._fast

        def fast(cmd: Any) -> None:
            if type(cmd).__name__ == "Cancel":
                tracer.log(f"ROBOT CANCEL empties {[tracer.name(x) for x in robot.fifo]}")
            orig_fast(cmd)
        robot._fast = fast
        stats = self.link.stats
        orig_fault = stats.fault

        def fault(reason: str) -> None:
            tracer.log(f"MASTER fault {reason}")
            orig_fault(reason)
        stats.fault = fault
        orig_check = link_module.check_rest

        def check_rest(crs: Any, reply: Any, read: Any, url: str) -> None:
            tracer.log(f"MASTER rest check {reply} frame={crs.frame} end={crs.end_x_mm} "
                       f"path={crs.path} rest={crs.rest} turn={crs.turn_rad:.3f} "
                       f"pending={[tracer.name(x) for x in crs.pending]}")
            try:
                orig_check(crs, reply, read, url)
                tracer.log("MASTER rest check passed")
            except Exception as exc:
                tracer.log(f"MASTER rest check FAILED: {exc}")
                raise
        link_module.check_rest = check_rest
        orig_delivered = course.Course.delivered

        def delivered(crs: Any, cmds: Any) -> None:
            tracer.log(f"MASTER delivered {[tracer.name(x) for x in cmds]}")
            orig_delivered(crs, cmds)
        course.Course.delivered = delivered  # type: ignore[method-assign]
        ledger = self.link.ledger
        tracer.log(f"trace on; ledger expected={ledger.expected}")

    def close(self) -> None:
        self.on = False
