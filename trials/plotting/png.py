"""PNG files written and read with zlib + struct: 8-bit RGB, filter type 0 when writing.

``encode_png(rgb)`` makes the bytes of an RGB image (shape (H, W, 3), uint8). ``decode_png``
reads 8-bit grayscale / RGB / RGBA PNGs (all five filter types, CRCs checked) back into an
(H, W, 3) or (H, W, 4) uint8 array; the tests use it to look at what was drawn.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from trials.plotting.errors import PlotDataError

SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _chunk(kind: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(kind + data) & 0xFFFFFFFF
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", crc)


def encode_png(rgb: np.ndarray, *, level: int = 6) -> bytes:
    """The PNG bytes of ``rgb``: uint8 array shape (H, W, 3), rows top to bottom."""
    img = np.ascontiguousarray(rgb)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise PlotDataError(
            f"encode_png: need a uint8 (H, W, 3) array, got {img.dtype} {img.shape}"
        )
    height, width = img.shape[:2]
    if height < 1 or width < 1:
        raise PlotDataError(f"encode_png: image of size {width}x{height} is empty")
    raw = np.empty((height, width * 3 + 1), dtype=np.uint8)
    raw[:, 0] = 0  # filter type 0 (None) on every scanline
    raw[:, 1:] = img.reshape(height, width * 3)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"".join(
        (
            SIGNATURE,
            _chunk(b"IHDR", ihdr),
            _chunk(b"IDAT", zlib.compress(raw.tobytes(), level)),
            _chunk(b"IEND", b""),
        )
    )


def read_chunks(data: bytes) -> list[tuple[bytes, bytes]]:
    """The (type, data) chunks of a PNG, in order; raises PlotDataError on a bad CRC or length."""
    if not data.startswith(SIGNATURE):
        raise PlotDataError("decode_png: not a PNG (signature missing)")
    chunks = []
    pos = len(SIGNATURE)
    while pos < len(data):
        if pos + 8 > len(data):
            raise PlotDataError(f"decode_png: truncated chunk header at byte {pos}")
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if len(body) != length or pos + 12 + length > len(data):
            raise PlotDataError(f"decode_png: chunk {kind!r} at byte {pos} is truncated")
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        if zlib.crc32(kind + body) & 0xFFFFFFFF != crc:
            raise PlotDataError(f"decode_png: chunk {kind!r} at byte {pos} has a bad CRC")
        chunks.append((kind, body))
        pos += 12 + length
        if kind == b"IEND":
            break
    return chunks


def _paeth(a: int, b: int, c: int) -> int:
    p = a + b - c
    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
    if pa <= pb and pa <= pc:
        return a
    return b if pb <= pc else c


def _unfilter_serial(kind: int, line: np.ndarray, prev: np.ndarray, channels: int) -> np.ndarray:
    """Undo filters 1 (Sub), 3 (Average), 4 (Paeth) byte by byte (slow; reading only)."""
    out = [0] * len(line)
    for x in range(len(line)):
        a = out[x - channels] if x >= channels else 0
        b = int(prev[x])
        c = int(prev[x - channels]) if x >= channels else 0
        pred = a if kind == 1 else (a + b) // 2 if kind == 3 else _paeth(a, b, c)
        out[x] = (int(line[x]) + pred) & 0xFF
    return np.array(out, dtype=np.uint8)


def decode_png(data: bytes) -> np.ndarray:
    """Pixels of an 8-bit, non-interlaced grayscale/RGB/RGBA PNG as uint8 (H, W, C)."""
    chunks = read_chunks(data)
    if not chunks or chunks[0][0] != b"IHDR":
        raise PlotDataError("decode_png: first chunk is not IHDR")
    width, height, depth, ctype, _comp, _filt, interlace = struct.unpack(">IIBBBBB", chunks[0][1])
    channels = {0: 1, 2: 3, 4: 2, 6: 4}.get(ctype)
    if depth != 8 or channels is None or interlace != 0:
        raise PlotDataError(f"decode_png: unsupported depth {depth} / color type {ctype}")
    raw = zlib.decompress(b"".join(body for kind, body in chunks if kind == b"IDAT"))
    stride = width * channels
    if len(raw) != height * (stride + 1):
        raise PlotDataError("decode_png: image data has the wrong length for its size")
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(height, stride + 1)
    out = np.zeros((height, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.uint8)
    for y in range(height):
        kind, line = int(rows[y, 0]), rows[y, 1:]
        if kind == 0:
            pass
        elif kind == 2:
            line = ((line.astype(np.int32) + prev) & 0xFF).astype(np.uint8)
        elif kind in (1, 3, 4):
            line = _unfilter_serial(kind, line, prev, channels)
        else:
            raise PlotDataError(f"decode_png: unknown filter type {kind} on row {y}")
        out[y] = line
        prev = out[y]
    return out.reshape(height, width, channels)
