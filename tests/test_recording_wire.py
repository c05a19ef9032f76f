"""The recording child's socket (``workbench.recording.wire``): messages come whole, their
big byte strings beside the pickle, whatever the socket's buffer; a message cut short is the
end, not garbage."""

from __future__ import annotations

import pickle
import threading

import pytest

from robot.telemetry import ROW, TelemetryDrain
from workbench.recording.wire import FRAME, pair


def test_a_message_larger_than_the_socket_buffer_comes_whole_with_its_rows_out_of_band():
    rows = bytes(range(256)) * (ROW.size * 1024)  # 31 MB of rows, more than the buffer
    drain = TelemetryDrain(7, rows, ((7, b"\x01" * 40),), (), ((1.0, 2.0, 0.5, 0.9, 0.4),),
                           (), 0)
    buffers: list[pickle.PickleBuffer] = []
    inline = pickle.dumps(("batch", drain), protocol=5, buffer_callback=buffers.append)
    assert len(inline) < 1000 and len(buffers) == 1  # the rows go beside the pickle
    a, b = pair()
    sender = threading.Thread(target=a.send, args=(("batch", drain),))
    sender.start()
    try:
        kind, got = b.receive()
    finally:
        sender.join(timeout=60)
        a.close()
        b.close()
    assert kind == "batch" and got == drain and type(got.packed) is bytes


def test_messages_come_one_by_one_in_order():
    a, b = pair()
    try:
        for i in range(5):
            a.send({"n": i, "rows": b"x" * i})
        assert b.ready()
        assert [b.receive()["n"] for _ in range(5)] == [0, 1, 2, 3, 4]
        assert not b.ready() and not b.wait(0.01)
    finally:
        a.close()
        b.close()


def test_a_message_with_an_empty_buffer_beside_it_goes_too():
    """A drain of no rows (a robot at rest between two batches) leaves an empty buffer out
    of band: it is no part of any write, and the messages after it still go."""
    empty = TelemetryDrain(3, b"", (), (), (), (), 0)
    a, b = pair()
    try:
        a.send(("batch", empty), timeout_s=10)
        a.send("after", timeout_s=10)
        assert b.receive() == ("batch", empty)
        assert b.receive() == "after"
    finally:
        a.close()
        b.close()


def test_posts_are_queued_while_the_other_end_reads_nothing_and_go_when_it_does():
    """The session does not wait for a child that is not reading yet (one still importing
    rerun): what the socket does not take is queued, and written on at the next post."""
    rows = b"\x07" * (ROW.size * 40_000)  # 4.8 MB a message
    a, b = pair()
    try:
        for i in range(6):  # more than the socket holds
            a.post((i, TelemetryDrain(0, rows, (), (), (), (), 0)))
        assert a.queued_bytes > 0
        got = []
        reader = threading.Thread(target=lambda: got.extend(b.receive() for _ in range(6)))
        reader.start()
        a.flush(timeout_s=60)
        reader.join(timeout=60)
        assert a.queued_bytes == 0
        assert [i for i, _ in got] == list(range(6))
        assert all(drain.packed == rows for _, drain in got)
    finally:
        a.close()
        b.close()


def test_a_message_cut_short_is_the_end_of_the_stream():
    a, b = pair()
    a.sock.sendall(FRAME.pack(100, 0) + b"only part of it")
    a.close()
    with pytest.raises(EOFError, match="the other end closed"):
        b.receive()
    b.close()
