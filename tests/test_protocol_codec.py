"""The sans-IO codec: packets validate themselves, both ends round-trip every packet, a byte
stream split anywhere decodes the same, and no byte sequence crashes either decoder."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from protocol import codec, wire
from protocol.errors import PacketError
from protocol.packets import (
    Params,
    PoseReply,
    Query,
    RoomReply,
    Run,
    Simple,
    TruthReply,
)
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


def robot_side(request_bytes: bytes, reply: object | None = None,
               accept: bool = True) -> tuple[list[object], bytes]:
    """Feed bytes to a robot end, answering as told; return events and bytes written."""
    end = codec.RobotEnd()
    end.receive_data(request_bytes)
    events = []
    while (ev := end.next_event()) is not codec.NEED_DATA:
        events.append(ev)
        if isinstance(ev, codec.CommandReceived):
            end.answer_command(accept)
        elif isinstance(ev, codec.QueryReceived):
            if reply is not None and reply.code == ev.packet.code:  # type: ignore[attr-defined]
                end.answer_query(reply)  # type: ignore[arg-type]
            else:
                end.ignore_query()
    return events, end.data_to_send()


@given(requests)
def test_every_request_reaches_the_robot_end_unchanged(request: object) -> None:
    events, out = robot_side(request.head() + request.payload())  # type: ignore[attr-defined]
    if isinstance(request, Query):
        assert events == [codec.QueryReceived(request)]
        assert out == request.head()
    else:
        assert events == [codec.CommandReceived(request)]  # type: ignore[arg-type]
        assert out == request.head() + bytes([wire.ACK])  # type: ignore[attr-defined]


@given(replies)
def test_every_reply_reaches_the_master_end_unchanged(reply: object) -> None:
    master = codec.MasterEnd()
    query = Query(reply.code)  # type: ignore[attr-defined]
    assert master.start(query) == query.head()
    master.receive_data(query.head() + reply.payload())  # type: ignore[attr-defined]
    assert master.next_event() == codec.Echoed(query.code, b"")
    assert master.next_event() == codec.Reported(reply)  # type: ignore[arg-type]
    assert master.state == "idle"


@given(requests, st.sampled_from([wire.ACK, wire.NAK, wire.CAN]))
def test_master_end_writes_payload_after_echo_and_reads_the_reply_byte(
        request: object, reply_byte: int) -> None:
    if isinstance(request, Query):
        return
    master = codec.MasterEnd()
    master.start(request)  # type: ignore[arg-type]
    master.receive_data(request.head())  # type: ignore[attr-defined]
    echoed = master.next_event()
    assert echoed == codec.Echoed(request.code, request.payload())  # type: ignore[attr-defined]
    master.receive_data(bytes([reply_byte]))
    assert master.next_event() == codec.Answered(reply_byte)


@given(st.lists(requests, min_size=1, max_size=8), st.data())
def test_a_stream_split_at_random_boundaries_decodes_to_the_same_events(
        reqs: list[object], data: st.DataObject) -> None:
    stream = b"".join(r.head() + r.payload() for r in reqs)  # type: ignore[attr-defined]
    whole, whole_out = robot_side(stream, RoomReply(1, 2))
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=12)))
    end = codec.RobotEnd()
    events: list[object] = []
    for lo, hi in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        end.receive_data(stream[lo:hi])
        while (ev := end.next_event()) is not codec.NEED_DATA:
            events.append(ev)
            if isinstance(ev, codec.CommandReceived):
                end.answer_command(True)
            elif isinstance(ev, codec.QueryReceived):
                if ev.packet.code == "W":
                    end.answer_query(RoomReply(1, 2))
                else:
                    end.ignore_query()
    assert events == whole
    assert end.data_to_send() == whole_out
    assert len([e for e in events if isinstance(e, codec.CommandReceived | codec.QueryReceived)]
               ) == len(reqs)


@given(replies, st.data())
def test_master_end_decodes_a_reply_split_anywhere(reply: object, data: st.DataObject) -> None:
    query = Query(reply.code)  # type: ignore[attr-defined]
    stream = query.head() + reply.payload()  # type: ignore[attr-defined]
    cuts = sorted(data.draw(st.lists(st.integers(0, len(stream)), max_size=6)))
    master = codec.MasterEnd()
    master.start(query)
    events = []
    for lo, hi in zip([0, *cuts], [*cuts, len(stream)], strict=True):
        master.receive_data(stream[lo:hi])
        while (ev := master.next_event()) is not codec.NEED_DATA:
            events.append(ev)
    assert events == [codec.Echoed(query.code, b""), codec.Reported(reply)]  # type: ignore[list-item]


@settings(max_examples=300)
@given(st.lists(st.binary(max_size=64), max_size=20))
def test_no_byte_sequence_crashes_the_robot_end(chunks: list[bytes]) -> None:
    end = codec.RobotEnd(rx_timeout_polls=2)
    for chunk in chunks:
        end.receive_data(chunk)
        while (ev := end.next_event()) is not codec.NEED_DATA:
            if isinstance(ev, codec.CommandReceived):
                end.answer_command(False)
            elif isinstance(ev, codec.QueryReceived):
                end.ignore_query()
        end.tick()
        out = end.data_to_send()
        assert all(b in wire.REPLY_BYTES or chr(b) in wire.ALL_CODES for b in out)


@settings(max_examples=300)
@given(requests, st.binary(max_size=64))
def test_no_byte_sequence_crashes_the_master_end(request: object, junk: bytes) -> None:
    master = codec.MasterEnd()
    master.start(request)  # type: ignore[arg-type]
    master.receive_data(junk)
    for _ in range(len(junk) + 1):
        ev = master.next_event()
        if ev is codec.NEED_DATA:
            break
        assert isinstance(ev, codec.Echoed | codec.Answered | codec.Reported | codec.Fault)


def test_robot_end_resynchronises_after_garbage() -> None:
    end = codec.RobotEnd(rx_timeout_polls=3)
    garbage = bytes([0x00, 0xFF, 0x13, 0x80, 0x7F])
    go = Params("G", (1000, -20, 900, -200))
    end.receive_data(garbage + go.head() + go.payload())
    events = []
    while (ev := end.next_event()) is not codec.NEED_DATA:
        events.append(ev)
    assert [e for e in events if not isinstance(e, codec.Noise)] == [codec.CommandReceived(go)]
    assert len(events) == len(garbage) + 1


def test_a_bad_checksum_is_naked_and_the_robot_listens_again_after_a_quiet_poll() -> None:
    end = codec.RobotEnd()
    go = Params("G", (1, 2, 3, 4))
    bad = bytearray(go.payload())
    bad[-1] ^= 0x01
    end.receive_data(go.head() + bytes(bad) + b"N")  # the N is swallowed: robot discards
    assert end.next_event() == codec.Rejected("G", "checksum")
    assert end.next_event() is codec.NEED_DATA
    assert end.data_to_send() == b"G" + bytes([wire.NAK])
    end.tick()  # this poll had input: still discarding
    end.tick()  # a quiet poll: listening again
    end.receive_data(go.head() + go.payload())
    assert end.next_event() == codec.CommandReceived(go)


def test_a_half_packet_is_abandoned_after_the_rx_timeout() -> None:
    end = codec.RobotEnd(rx_timeout_polls=2)
    end.receive_data(b"Q\x01\x00")
    assert end.next_event() is codec.NEED_DATA
    assert end.tick() is None  # had input
    assert end.tick() is None  # 1 quiet poll
    assert end.tick() == codec.Abandoned("Q", 2)
    assert end.state == "idle"


def test_a_type_commands_act_only_on_their_confirmation_byte() -> None:
    end = codec.RobotEnd()
    end.receive_data(b"C" + bytes([0x00]))  # CANCEL with a wrong confirmation
    assert end.next_event() == codec.Rejected("C", "confirmation", "confirmation byte 0x00")
    end.tick()
    end.tick()
    end.receive_data(b"C" + bytes([wire.confirm_byte("C")]))
    assert end.next_event() == codec.CommandReceived(Simple("C"))


def test_master_end_reports_wrong_echo_bad_reply_and_checksum() -> None:
    master = codec.MasterEnd()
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
    payload = bytearray(PoseReply("N", 1, 2, 3, 4).payload())
    payload[0] ^= 0x10
    master.receive_data(b"N" + bytes(payload))
    master.next_event()
    ev = master.next_event()
    assert isinstance(ev, codec.Fault) and ev.reason == "checksum"


def test_a_status_word_with_reserved_bits_set_is_a_damaged_reply() -> None:
    master = codec.MasterEnd()
    master.start(Query("W"))
    master.receive_data(b"W" + RoomReply(3, 0x0184).payload())
    master.next_event()
    ev = master.next_event()
    assert isinstance(ev, codec.Fault) and ev.reason == "checksum"


def test_b_packet_layout_is_int16_little_endian_and_a_sum_checksum() -> None:
    go = Params("G", (1000, -2, 900, 256))
    body = bytes([0xE8, 0x03, 0xFE, 0xFF, 0x84, 0x03, 0x00, 0x01])
    assert go.payload() == body + bytes([sum(body) & 0xFF])
    assert len(go.payload()) == 4 * 2 + 1
    run = Run((Params("V", (300,)), Params("P", (-900,))))
    run_body = bytes([2, 0, ord("V"), 0x2C, 0x01, ord("P"), 0x7C, 0xFC])
    assert run.payload() == run_body + bytes([sum(run_body) & 0xFF])


@pytest.mark.parametrize("bad", [
    lambda: Simple("G"), lambda: Simple("LL"), lambda: Params("G", (1, 2, 3)),
    lambda: Params("G", (1, 2, 3, 40000)), lambda: Params("L", ()), lambda: Run(()),
    lambda: Run((Params("T", (1, 2, 3)),)), lambda: Query("G"),
    lambda: PoseReply("N", 0, 0, 0, -1), lambda: RoomReply(-1, 0),
    lambda: TruthReply(2**31, 0, 0, 0, 0, 0, 0),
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
