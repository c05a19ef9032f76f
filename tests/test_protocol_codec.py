"""The sans-IO codec in both dialects: packets validate themselves, both ends round-trip every
packet, a byte stream split anywhere decodes the same, no byte sequence crashes either decoder,
and the paper dialect's bytes are DESIGN.md's."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from protocol import codec, robot_end, wire
from protocol.codec import MasterEnd
from protocol.dialect import CHECKED, DIALECTS, PAPER, Dialect, crc16
from protocol.errors import PacketError
from protocol.packets import (
    Params,
    PoseReply,
    Query,
    Receipt,
    RoomReply,
    Run,
    Simple,
    TruthReply,
)
from protocol.robot_end import RobotEnd
from protocol.translate import to_command, to_packet, to_run
from robot import commands as c

int16 = st.integers(wire.INT16_MIN, wire.INT16_MAX)
int32 = st.integers(wire.INT32_MIN, wire.INT32_MAX)
uint16 = st.integers(0, 0xFFFF).map(lambda v: v & ~codec.RESERVED_STATUS_BITS)
"""Status words as robots send them: bits 6 and 7 clear."""


@st.composite
def params_packets(draw: st.DrawFn, codes: str = "".join(wire.B_PARAM_COUNTS)) -> Params:
    code = draw(st.sampled_from(codes))
    values = draw(st.lists(int16, min_size=wire.B_PARAM_COUNTS[code],
                           max_size=wire.B_PARAM_COUNTS[code]))
    return Params(code, tuple(values))


runs = st.lists(params_packets(wire.RUN_OPCODES), min_size=1, max_size=wire.MAX_RUN).map(
    lambda items: Run(tuple(items)))
requests = st.one_of(st.sampled_from([Simple(ch) for ch in wire.A_CODES]), params_packets(),
                     runs, st.sampled_from([Query(ch) for ch in wire.C_CODES]))
replies = st.one_of(
    st.builds(PoseReply, st.sampled_from("ZN"), int16, int16, int16, uint16),
    st.builds(RoomReply, st.integers(0, wire.INT16_MAX), uint16),
    st.builds(TruthReply, int32, int32, int32, int32, int32, int32, uint16),
)


BOTH = pytest.mark.parametrize("dialect", DIALECTS.values(), ids=DIALECTS)


def request_bytes(dialect: Dialect, request: object) -> bytes:
    """What a master of ``dialect`` writes for ``request``: type byte, then its payload."""
    return request.head() + MasterEnd(dialect).payload(request)  # type: ignore[attr-defined,arg-type]


def robot_side(request_stream: bytes, reply: object | None = None, accept: bool = True,
               dialect: Dialect = PAPER) -> tuple[list[object], bytes]:
    """Feed bytes to a robot end, answering as told; return events and bytes written."""
    end = RobotEnd(dialect=dialect)
    end.receive_data(request_stream)
    events = []
    while (ev := end.next_event()) is not codec.NEED_DATA:
        events.append(ev)
        if isinstance(ev, robot_end.CommandReceived):
            end.answer_command(accept, 7, 0x0305)
        elif isinstance(ev, robot_end.QueryReceived):
            if reply is not None and reply.code == ev.packet.code:  # type: ignore[attr-defined]
                end.answer_query(reply)  # type: ignore[arg-type]
            else:
                end.ignore_query()
    return events, end.data_to_send()


def receipt_bytes(dialect: Dialect, code: str, reply: int, room: int, status: int) -> bytes:
    """The robot's answer to an A or B packet: one byte, or the checked receipt."""
    if not dialect.receipt:
        return bytes([reply])
    return dialect.check.seal(code, Receipt(reply, room, status).body())


@BOTH
@given(requests)
def test_every_request_reaches_the_robot_end_unchanged(dialect: Dialect, request: object
                                                       ) -> None:
    events, out = robot_side(request_bytes(dialect, request), dialect=dialect)
    code = request.code  # type: ignore[attr-defined]
    if isinstance(request, Query):
        if code not in dialect.queries:  # W and Y are not in the paper dialect: noise
            assert events == [robot_end.Noise(ord(code))] and out == b""
            return
        assert events == [robot_end.QueryReceived(request)]
        assert out == request.head()
    else:
        assert events == [robot_end.CommandReceived(request)]  # type: ignore[arg-type]
        if isinstance(request, Simple) and not dialect.confirm:
            assert out == request.head()  # the echo is the whole exchange
        else:
            assert out == request.head() + receipt_bytes(dialect, code, wire.ACK, 7, 0x0305)


@BOTH
@given(replies)
def test_every_reply_reaches_the_master_end_unchanged(dialect: Dialect, reply: object) -> None:
    code = reply.code  # type: ignore[attr-defined]
    if code not in dialect.queries:
        return
    master = MasterEnd(dialect)
    query = Query(code)
    assert master.start(query) == query.head()
    master.receive_data(query.head() + dialect.check.seal(code, reply.body()))  # type: ignore[attr-defined]
    assert master.next_event() == codec.Echoed(query.code, b"")
    assert master.next_event() == codec.Reported(reply)  # type: ignore[arg-type]
    assert master.state == "idle"


@BOTH
@given(requests, st.sampled_from([wire.ACK, wire.NAK, wire.CAN]))
def test_master_end_writes_payload_after_echo_and_reads_the_reply(
        dialect: Dialect, request: object, reply_byte: int) -> None:
    if isinstance(request, Query):
        return
    master = MasterEnd(dialect)
    master.start(request)  # type: ignore[arg-type]
    master.receive_data(request.head())  # type: ignore[attr-defined]
    echoed = master.next_event()
    if isinstance(request, Simple) and not dialect.confirm:
        assert echoed == codec.Acted(request.code)
        assert master.state == "idle"
        return
    assert echoed == codec.Echoed(request.code, master.payload(request))  # type: ignore[attr-defined,arg-type]
    code = request.code  # type: ignore[attr-defined]
    if reply_byte == wire.NAK or not dialect.receipt:
        master.receive_data(bytes([reply_byte]))
        assert master.next_event() == codec.Answered(reply_byte)
        return
    master.receive_data(receipt_bytes(dialect, code, reply_byte, 3, 0x0A05))
    assert master.next_event() == codec.Answered(reply_byte, Receipt(reply_byte, 3, 0x0A05))


@BOTH
@given(st.lists(requests, min_size=1, max_size=8), st.data())
def test_requests_split_at_random_boundaries_decode_to_the_same_events(
        dialect: Dialect, reqs: list[object], data: st.DataObject) -> None:
    """One exchange at a time, as a master sends them (nothing before the answer), each
    request's bytes cut anywhere: the same events and answers as whole."""
    reqs = [r for r in reqs if not isinstance(r, Query) or r.code in dialect.queries]
    whole = RobotEnd(dialect=dialect)
    split = RobotEnd(dialect=dialect)
    for request in reqs:
        stream = request_bytes(dialect, request)
        cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=4)))
        chunks = [stream[lo:hi] for lo, hi in zip([0, *cuts], [*cuts, len(stream)],
                                                    strict=True)]
        got = [_events(whole, [stream]), _events(split, chunks)]
        assert got[0] == got[1]
        assert whole.data_to_send() == split.data_to_send()
        assert [type(e) for e in got[0]] in ([robot_end.CommandReceived],
                                             [robot_end.QueryReceived])


def _events(end: RobotEnd, chunks: list[bytes]) -> list[object]:
    events: list[object] = []
    for chunk in chunks:
        end.receive_data(chunk)
        while (ev := end.next_event()) is not codec.NEED_DATA:
            events.append(ev)
            if isinstance(ev, robot_end.CommandReceived):
                end.answer_command(True, 7, 0x0305)
            elif isinstance(ev, robot_end.QueryReceived):
                if ev.packet.code == "W":
                    end.answer_query(RoomReply(1, 2))
                else:
                    end.ignore_query()
    return events


@BOTH
@given(replies, st.data())
def test_master_end_decodes_a_reply_split_anywhere(dialect: Dialect, reply: object,
                                                   data: st.DataObject) -> None:
    code = reply.code  # type: ignore[attr-defined]
    if code not in dialect.queries:
        return
    query = Query(code)
    stream = query.head() + dialect.check.seal(code, reply.body())  # type: ignore[attr-defined]
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=6)))
    master = MasterEnd(dialect)
    master.start(query)
    events = []
    for lo, hi in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        master.receive_data(stream[lo:hi])
        while (ev := master.next_event()) is not codec.NEED_DATA:
            events.append(ev)
    assert events == [codec.Echoed(query.code, b""), codec.Reported(reply)]  # type: ignore[list-item]


@BOTH
@settings(max_examples=150)
@given(st.lists(st.binary(max_size=64), max_size=20))
def test_no_byte_sequence_crashes_the_robot_end(dialect: Dialect, chunks: list[bytes]) -> None:
    end = RobotEnd(rx_timeout_polls=2, dialect=dialect)
    for chunk in chunks:
        end.receive_data(chunk)
        while (ev := end.next_event()) is not codec.NEED_DATA:
            if isinstance(ev, robot_end.CommandReceived):
                end.answer_command(False, 0, 0)
            elif isinstance(ev, robot_end.QueryReceived):
                end.ignore_query()
        end.tick()
        out = end.data_to_send()
        assert dialect.receipt or all(
            b in wire.REPLY_BYTES or chr(b) in dialect.codes for b in out)


@BOTH
@settings(max_examples=150)
@given(requests, st.binary(max_size=64))
def test_no_byte_sequence_crashes_the_master_end(dialect: Dialect, request: object,
                                                 junk: bytes) -> None:
    master = MasterEnd(dialect)
    master.start(request)  # type: ignore[arg-type]
    master.receive_data(junk)
    for _ in range(len(junk) + 1):
        ev = master.next_event()
        if ev is codec.NEED_DATA:
            break
        assert isinstance(ev, codec.Echoed | codec.Acted | codec.Answered | codec.Reported
                          | codec.Fault)


@BOTH
def test_robot_end_resynchronises_after_garbage(dialect: Dialect) -> None:
    end = RobotEnd(rx_timeout_polls=3, dialect=dialect)
    garbage = bytes([0x00, 0xFF, 0x13, 0x80, 0x7F])
    go = Params("G", (1000, -20, 900, -200))
    end.receive_data(garbage + request_bytes(dialect, go))
    events = []
    while (ev := end.next_event()) is not codec.NEED_DATA:
        events.append(ev)
    assert [e for e in events if not isinstance(e, robot_end.Noise)] == [
        robot_end.CommandReceived(go)]
    assert len(events) == len(garbage) + 1


@BOTH
def test_a_bad_check_value_is_naked_and_the_robot_listens_again_after_a_quiet_poll(
        dialect: Dialect) -> None:
    end = RobotEnd(dialect=dialect)
    go = Params("G", (1, 2, 3, 4))
    bad = bytearray(request_bytes(dialect, go))
    bad[-1] ^= 0x01
    end.receive_data(bytes(bad))
    ev = end.next_event()
    assert isinstance(ev, robot_end.Rejected) and (ev.code, ev.reason) == ("G", "checksum")
    end.receive_data(b"N")  # the rest of a damaged packet, say: the robot discards it
    assert end.next_event() is codec.NEED_DATA
    assert end.data_to_send() == b"G" + bytes([wire.NAK])
    end.tick()  # this poll had input: still discarding
    end.tick()  # a quiet poll: listening again
    end.receive_data(request_bytes(dialect, go))
    assert end.next_event() == robot_end.CommandReceived(go)


def test_an_inserted_byte_is_naked_when_the_packet_s_last_byte_shows_behind_it() -> None:
    dialect = PAPER  # (under the CRC no garbage byte can keep the check: see the benchmark)
    v = Params("V", (300,))
    sealed = request_bytes(dialect, v)
    # a garbage byte in front of the parameters, chosen so that the shifted packet's check
    # value still holds (the robot reads the garbage and the first parameter byte as the
    # value, the second parameter byte as the check): it differs from what was sent
    for garbage in range(256):
        body = bytes([garbage, sealed[1]])
        shifted = dialect.check.seal("V", body)
        if shifted[2:] == sealed[2:2 + dialect.check.size]:
            break
    else:
        raise AssertionError("some garbage byte keeps the 8-bit sum")
    damaged = b"V" + bytes([garbage]) + sealed[1:]
    end = RobotEnd(dialect=dialect)
    end.receive_data(damaged)  # the whole packet in one poll: its real last byte behind it
    ev = end.next_event()
    assert isinstance(ev, robot_end.Rejected) and ev.reason == "format"
    assert "after the packet" in ev.detail
    # the limit: when the real last byte arrives only at the next poll, the shifted packet
    # stands (the check value holds): the rule halves nothing, it catches what it can see
    end = RobotEnd(dialect=dialect)
    end.receive_data(damaged[:-1])
    ev = end.next_event()
    assert isinstance(ev, robot_end.CommandReceived) and ev.packet != v


def test_a_half_packet_is_abandoned_after_the_rx_timeout() -> None:
    end = RobotEnd(rx_timeout_polls=2)
    end.receive_data(b"Q\x01\x00")
    assert end.next_event() is codec.NEED_DATA
    assert end.tick() is None  # had input
    assert end.tick() is None  # 1 quiet poll
    assert end.tick() == robot_end.Abandoned("Q", 2)
    assert end.state == "idle"


def test_in_the_checked_dialect_a_commands_act_only_on_their_confirmation_byte() -> None:
    end = RobotEnd(dialect=CHECKED)
    end.receive_data(b"C" + bytes([0x00]))  # CANCEL with a wrong confirmation
    assert end.next_event() == robot_end.Rejected("C", "confirmation", "confirmation byte 0x00")
    end.tick()
    end.tick()
    end.receive_data(b"C" + bytes([CHECKED.confirm_byte("C")]))
    assert end.next_event() == robot_end.CommandReceived(Simple("C"))


def test_in_the_paper_dialect_an_a_command_is_its_byte_and_the_echo() -> None:
    end = RobotEnd()
    end.receive_data(b"LN")  # LOGON, then at once GGET: no confirmation byte in between
    assert end.next_event() == robot_end.CommandReceived(Simple("L"))
    end.answer_command(True, 5, 0x0001)  # nothing goes on the wire for an A command
    assert end.next_event() == robot_end.QueryReceived(Query("N"))
    end.answer_query(PoseReply("N", 0, 0, 0, 0x0005))
    assert end.data_to_send() == b"LN" + bytes(8)[:6] + bytes([5, 0, 5])


def test_master_end_reports_wrong_echo_bad_reply_and_checksum() -> None:
    master = MasterEnd()
    master.start(Query("N"))
    master.receive_data(b"Z")
    ev = master.next_event()
    assert isinstance(ev, codec.Fault) and ev.reason == "wrong-echo"
    master.start(Params("V", (500,)))
    master.receive_data(b"V\x42")
    master.next_event()
    ev = master.next_event()
    assert isinstance(ev, codec.Fault) and ev.reason == "bad-reply"
    master.start(Query("N"))
    payload = bytearray(PAPER.check.seal("N", PoseReply("N", 1, 2, 3, 4).body()))
    payload[0] ^= 0x10
    master.receive_data(b"N" + bytes(payload))
    master.next_event()
    ev = master.next_event()
    assert isinstance(ev, codec.Fault) and ev.reason == "checksum"


def test_a_checked_receipt_with_a_bad_crc_is_a_checksum_fault() -> None:
    master = MasterEnd(CHECKED)
    master.start(Params("V", (500,)))
    master.receive_data(b"V")
    master.next_event()
    receipt = bytearray(receipt_bytes(CHECKED, "V", wire.ACK, 4, 0x0105))
    receipt[2] ^= 0x01
    master.receive_data(bytes(receipt))
    ev = master.next_event()
    assert isinstance(ev, codec.Fault) and ev.reason == "checksum"


def test_a_status_word_with_reserved_bits_set_is_a_damaged_reply() -> None:
    master = MasterEnd(CHECKED)
    master.start(Query("W"))
    master.receive_data(b"W" + CHECKED.check.seal("W", RoomReply(3, 0x0184).body()))
    master.next_event()
    ev = master.next_event()
    assert isinstance(ev, codec.Fault) and ev.reason == "checksum"


def test_b_packet_layout_in_the_paper_dialect_is_int16_little_endian_and_a_sum() -> None:
    go = Params("G", (1000, -2, 900, 256))  # docs/protocol.md's example, byte for byte
    assert request_bytes(PAPER, go) == bytes.fromhex("47 E8 03 FE FF 84 03 00 01 70")
    run = Run((Params("V", (300,)), Params("P", (-900,))))
    run_body = bytes([2, 0, ord("V"), 0x2C, 0x01, ord("P"), 0x7C, 0xFC])
    assert request_bytes(PAPER, run) == b"X" + run_body + bytes([sum(run_body) & 0xFF])
    assert request_bytes(PAPER, Simple("L")) == b"L"
    assert PAPER.reply_len("N") == 9 and PAPER.receipt_len == 1


def test_b_packet_layout_in_the_checked_dialect_ends_in_a_crc_over_type_and_body() -> None:
    assert crc16(b"123456789") == 0x29B1  # CRC-16/CCITT-FALSE's check value
    go = Params("G", (1000, -2, 900, 256))
    body = bytes.fromhex("E8 03 FE FF 84 03 00 01")
    crc = crc16(b"G" + body)
    assert request_bytes(CHECKED, go) == b"G" + body + crc.to_bytes(2, "little")
    assert request_bytes(CHECKED, Simple("L")) == b"L" + bytes([0xB3])  # ~0x4C
    assert CHECKED.reply_len("N") == 10 and CHECKED.receipt_len == 7


def test_a_packet_cannot_pass_for_another_type_under_the_crc() -> None:
    body = bytes.fromhex("10 00 20 00 30 00")
    sealed = CHECKED.check.seal("Q", body)  # a STOP
    _, got, want = CHECKED.check.open("U", sealed)  # read as GSET (Q and U differ in one bit)
    assert got != want
    _, got, want = PAPER.check.open("U", PAPER.check.seal("Q", body))
    assert got == want  # the 8-bit sum does not cover the type byte: only the echo does


@pytest.mark.parametrize("bad", [
    lambda: Simple("G"), lambda: Simple("LL"), lambda: Params("G", (1, 2, 3)),
    lambda: Params("G", (1, 2, 3, 40000)), lambda: Params("L", ()), lambda: Run(()),
    lambda: Run((Params("T", (1, 2, 3)),)), lambda: Query("G"),
    lambda: PoseReply("N", 0, 0, 0, -1), lambda: RoomReply(-1, 0),
    lambda: TruthReply(2**31, 0, 0, 0, 0, 0, 0), lambda: Receipt(wire.NAK, 0, 0),
    lambda: Receipt(wire.ACK, -1, 0),
])
def test_packets_refuse_values_the_wire_cannot_carry(bad: object) -> None:
    with pytest.raises(PacketError):
        bad()  # type: ignore[operator]


@pytest.mark.parametrize("cmd", [
    c.Go(1000.0, -200.0, 1.5707963267948966, -200.0), c.GoRel(0.0, 1000.0, 0.5, 10.0),
    c.Stop(0.0, 0.0, -1.5707963267948966), c.SetPose(1.0, 2.0, 0.1),
    c.GSetPose(-5.0, 7.0, -3.0), c.Spin(6.283185307179586), c.Velocity(800.0),
    c.Logon(), c.Logoff(), c.Manual(), c.Auto(), c.Hold(), c.Start(), c.Cancel(),
    c.ManualMove(5),
])
def test_commands_cross_the_wire_in_mm_and_tenths_of_a_degree(cmd: c.Command) -> None:
    packet = to_packet(cmd)
    back = to_command(packet)  # type: ignore[arg-type]
    assert type(back) is type(cmd)
    assert to_packet(back) == packet
    for name in ("x_mm", "y_mm", "exit_mm", "speed_mm_s"):
        if hasattr(cmd, name):
            assert abs(getattr(back, name) - getattr(cmd, name)) <= 0.5
    if hasattr(cmd, "theta_rad"):
        assert abs(back.theta_rad - cmd.theta_rad) <= 0.0009  # 0.05 degree


def test_run_refuses_fast_commands() -> None:
    with pytest.raises(PacketError):
        to_run([c.Go(0.0, 0.0, 0.0, 0.0), c.SetPose(0.0, 0.0, 0.0)])
