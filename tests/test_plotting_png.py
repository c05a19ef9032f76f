"""PNG encoding: valid files (chunks, CRCs, size, filter 0) that decode to the pixels."""

from __future__ import annotations

import struct
import zlib

import numpy as np
import pytest

from trials.plotting.errors import PlotDataError
from trials.plotting.png import SIGNATURE, decode_png, encode_png, read_chunks


def _raw_chunks(data: bytes) -> list[tuple[bytes, bytes, int]]:
    """Parse chunks by hand (independent of the package): (type, body, stored crc)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    out, pos = [], 8
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + n]
        (crc,) = struct.unpack(">I", data[pos + 8 + n : pos + 12 + n])
        out.append((kind, body, crc))
        pos += 12 + n
    return out


def test_encoded_png_has_signature_ihdr_idat_iend_with_correct_crcs():
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, size=(7, 11, 3), dtype=np.uint8)
    data = encode_png(img)
    chunks = _raw_chunks(data)
    assert [k for k, _, _ in chunks] == [b"IHDR", b"IDAT", b"IEND"]
    for kind, body, crc in chunks:
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc
    width, height, depth, ctype, comp, filt, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    assert (width, height, depth, ctype, comp, filt, interlace) == (11, 7, 8, 2, 0, 0, 0)


def test_every_scanline_uses_filter_type_zero_and_holds_the_pixels():
    rng = np.random.default_rng(2)
    img = rng.integers(0, 256, size=(5, 4, 3), dtype=np.uint8)
    idat = b"".join(b for k, b, _ in _raw_chunks(encode_png(img)) if k == b"IDAT")
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(5, 4 * 3 + 1)
    assert (raw[:, 0] == 0).all()
    assert np.array_equal(raw[:, 1:].reshape(5, 4, 3), img)


def test_decode_round_trips_the_image():
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, size=(13, 17, 3), dtype=np.uint8)
    assert np.array_equal(decode_png(encode_png(img)), img)


@pytest.mark.parametrize("kind", [1, 2, 3, 4])
def test_decoder_undoes_the_other_filter_types(kind):
    # Build a one-channel image filtered by hand with filter `kind`, see the decoder undo it.
    rng = np.random.default_rng(kind)
    img = rng.integers(0, 256, size=(4, 6), dtype=np.uint8).astype(int)
    rows = []
    prev = np.zeros(6, dtype=int)
    for y in range(4):
        line = img[y]
        left = np.concatenate(([0], line[:-1]))
        upleft = np.concatenate(([0], prev[:-1]))
        if kind == 1:
            pred = left
        elif kind == 2:
            pred = prev
        elif kind == 3:
            pred = (left + prev) // 2
        else:
            p = left + prev - upleft
            pa, pb, pc = abs(p - left), abs(p - prev), abs(p - upleft)
            pred = np.where((pa <= pb) & (pa <= pc), left, np.where(pb <= pc, prev, upleft))
        rows.append(bytes([kind]) + bytes(((line - pred) & 0xFF).astype(np.uint8)))
        prev = line
    ihdr = struct.pack(">IIBBBBB", 6, 4, 8, 0, 0, 0, 0)

    def chunk(k: bytes, b: bytes) -> bytes:
        return struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b))

    data = SIGNATURE + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(b"".join(rows)))
    data += chunk(b"IEND", b"")
    assert np.array_equal(decode_png(data)[:, :, 0], img)


def test_a_corrupted_chunk_is_reported_as_bad_crc():
    data = bytearray(encode_png(np.zeros((3, 3, 3), dtype=np.uint8)))
    data[20] ^= 0xFF  # inside the IHDR body
    with pytest.raises(PlotDataError, match="bad CRC"):
        read_chunks(bytes(data))


def test_encode_refuses_arrays_that_are_not_uint8_rgb():
    with pytest.raises(PlotDataError, match="uint8"):
        encode_png(np.zeros((3, 3, 3), dtype=float))
    with pytest.raises(PlotDataError, match="uint8"):
        encode_png(np.zeros((3, 3), dtype=np.uint8))
