"""Byte-level checks of the binary raster files the height-field readers take (PNG, .npy), before any decoder.

A malformed file is refused with a ``MeshError`` naming the byte offset of what is wrong (the signature, a chunk,
a header field, where the data ends), and a header that claims more than the file holds is refused before any
allocation: Pillow and NumPy would otherwise raise their own errors (or try to allocate terabytes).
"""

from __future__ import annotations

import io
import math
import struct
import zlib

import numpy as np

from ._common import fail

__all__ = ["check_png", "load_npy"]

_PNG = b"\x89PNG\r\n\x1a\n"
MAX_PIXELS = 2**28  # a height field larger than this is refused (Pillow's own limit is about 1.8e8 pixels)


def check_png(data: bytes) -> None:
    """Walk the chunks of a PNG: signature, lengths, CRCs, an IHDR first with a sane size, an IEND last."""
    if data[:8] != _PNG:
        raise fail("not a PNG file (the 8-byte PNG signature is missing)", offset=0)
    pos, first = 8, True
    while True:
        if pos + 12 > len(data):
            raise fail(f"the file ends inside a chunk header ({len(data) - pos} bytes left, a chunk needs 12)"
                       if pos < len(data) else "the file ends before the IEND chunk", offset=pos)
        length, kind = struct.unpack(">I4s", data[pos : pos + 8])
        if pos + 12 + length > len(data):
            raise fail(f"chunk {kind!r} of {length} bytes runs past the end of the file ({len(data)} bytes)", offset=pos)
        body = data[pos + 8 : pos + 8 + length]
        (crc,) = struct.unpack(">I", data[pos + 8 + length : pos + 12 + length])
        if zlib.crc32(kind + body) & 0xFFFFFFFF != crc:
            raise fail(f"chunk {kind!r} has a bad CRC (the file is damaged)", offset=pos)
        if first:
            if kind != b"IHDR" or length != 13:
                raise fail(f"the first chunk must be a 13-byte IHDR, got {kind!r} of {length} bytes", offset=pos)
            width, height = struct.unpack(">II", body[:8])
            if width == 0 or height == 0 or width * height > MAX_PIXELS:
                raise fail(f"image size {width} x {height} is refused (0, or more than {MAX_PIXELS} pixels)",
                           offset=pos + 8)
            first = False
        if kind == b"IEND":
            return
        pos += 12 + length


def load_npy(data: bytes) -> tuple[np.ndarray, int]:
    """A ``.npy`` file's array (read-only, no pickles) and the byte offset of its data."""
    f = io.BytesIO(data)
    try:
        major, _ = np.lib.format.read_magic(f)
    except ValueError:
        raise fail("not a .npy file (no '\\x93NUMPY' magic and version)", offset=0) from None
    try:
        reader = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
        shape, fortran, dtype = reader(f)
    except Exception as e:  # noqa: BLE001  (NumPy's header parser: ValueError, SyntaxError, TokenError, ...)
        raise fail(f"bad .npy header: {e}", offset=8) from None
    if dtype.hasobject:
        raise fail(f"the array holds Python objects (dtype {dtype}); pickled data is not read", offset=8)
    start = f.tell()
    count = math.prod(shape)
    need = count * dtype.itemsize
    if len(data) - start != need:
        raise fail(f"a {shape} {dtype} array needs {need} bytes of data after the header, the file has "
                   f"{len(data) - start} from here", offset=start)
    a = np.frombuffer(data, dtype, count, start).reshape(shape, order="F" if fortran else "C")
    return a, start
