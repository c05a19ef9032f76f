"""What a killed run leaves: reading an .rrd file that has no footer or ends mid-message.

A run stopped by SIGINT or SIGTERM closes its recording (the footer rerun's indexed reader
needs); one that is killed (SIGKILL, a power cut) leaves the messages written so far and no
footer, and may stop in the middle of a message. :func:`whole_messages_length` finds the
bytes that hold whole messages, from the file's framing: a 12-byte stream header (``RRF2``,
version, options) and messages of a 16-byte header (kind, payload length: two little-endian
u64) and their payload. Only files rerun's own reader refuses go through here.
"""

from __future__ import annotations

import contextlib
import struct
import tempfile
from collections.abc import Iterator
from pathlib import Path

STREAM_MAGIC = b"RRF2"
STREAM_HEADER_BYTES = 12
MESSAGE_HEADER_BYTES = 16


def whole_messages_length(data: bytes) -> int:
    """Length of the longest prefix of ``data`` made of stream headers and whole messages;
    0 when ``data`` does not begin with a stream header."""
    size = len(data)
    if data[:4] != STREAM_MAGIC:
        return 0
    offset = whole = 0
    while True:
        if data[offset:offset + 4] == STREAM_MAGIC:  # a stream header (also of an appended stream)
            if offset + STREAM_HEADER_BYTES > size:
                return whole
            offset = whole = offset + STREAM_HEADER_BYTES
            continue
        if offset + MESSAGE_HEADER_BYTES > size:
            return whole
        _kind, length = struct.unpack_from("<QQ", data, offset)
        end = offset + MESSAGE_HEADER_BYTES + length
        if end > size:
            return whole
        offset = whole = end


@contextlib.contextmanager
def whole_messages_copy(path: Path, length: int) -> Iterator[Path]:
    """A temporary copy (same file name) of the first ``length`` bytes of ``path``: its whole
    messages, which readers and the viewer can finish reading. Removed on exit."""
    with tempfile.TemporaryDirectory() as tmp:
        copy = Path(tmp) / path.name
        with path.open("rb") as f:
            copy.write_bytes(f.read(length))
        yield copy
