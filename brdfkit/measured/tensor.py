"""Mitsuba's tensor file format (``TensorFile``, used by the RGL ``.bsdf`` materials).

Layout, little endian (mitsuba ``src/core/tensor.cpp``, ``python/tensor_io.py``):
the 12 bytes ``tensor_file\\0``, the version (uint8 major = 1, uint8 minor = 0),
the field count (uint32), then per field: name length (uint16) and name
(UTF-8), ndim (uint16), dtype (uint8, mitsuba ``Struct::Type``: 1 uint8,
2 int8, 3 uint16, 4 int16, 5 uint32, 6 int32, 7 uint64, 8 int64, 9 float16,
10 float32, 11 float64), the byte offset of its data (uint64) and its shape
(ndim × uint64); the data is C-ordered at that offset.

``read_tensor_file`` checks every header entry and that each field's data lies
inside the file (sizes in exact integers, so a shape whose product overflows 64 bits is
caught too) before it takes a view; nothing is allocated beyond the file's bytes. Any
violation is one BRDFKitError line naming the file.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError

MAGIC = b"tensor_file\0"
VERSION = (1, 0)
DTYPES = {1: "u1", 2: "i1", 3: "<u2", 4: "<i2", 5: "<u4", 6: "<i4", 7: "<u8", 8: "<i8",
          9: "<f2", 10: "<f4", 11: "<f8"}


def read_tensor_file(path) -> dict[str, np.ndarray]:
    """Field name -> read-only array (views of the file's bytes)."""
    path = Path(path)
    raw = path.read_bytes()
    if raw[:len(MAGIC)] != MAGIC:
        raise BRDFKitError(f"{path}: not a tensor file (it does not start with "
                           f"'tensor_file')")
    reader = _Reader(path, raw, len(MAGIC))
    version = reader.unpack("<BB")
    if version != VERSION:
        raise BRDFKitError(f"{path}: tensor file version {version[0]}.{version[1]} is not "
                           f"supported (only 1.0)")
    (count,) = reader.unpack("<I")
    header = []
    for _ in range(count):
        (name_length,) = reader.unpack("<H")
        name = reader.take(name_length).decode("utf-8", errors="replace")
        ndim, dtype, offset = reader.unpack("<HBQ")
        if dtype not in DTYPES:
            raise BRDFKitError(f"{path}: field {name!r} has an unknown dtype code {dtype}")
        shape = reader.unpack("<" + "Q" * ndim)
        header.append((name, np.dtype(DTYPES[dtype]), offset, shape))
    fields = {}
    for name, dtype, offset, shape in header:
        count = math.prod(shape)  # Python integers: a crafted shape cannot overflow
        field = f"field {name!r} ({'x'.join(map(str, shape))} {dtype.name})"
        if offset + count * dtype.itemsize > len(raw):
            raise BRDFKitError(f"{path}: truncated tensor file: {field} ends past the file's "
                               f"{len(raw)} bytes")
        if max(shape, default=0) > len(raw):  # an empty field could declare any shape
            raise BRDFKitError(f"{path}: tensor {field} has an axis longer than the file's "
                               f"{len(raw)} bytes")
        fields[name] = np.frombuffer(raw, dtype, count, offset).reshape(shape)
    return fields


class _Reader:
    def __init__(self, path: Path, raw: bytes, position: int):
        self.path, self.raw, self.position = path, raw, position

    def take(self, n: int) -> bytes:
        if self.position + n > len(self.raw):
            raise BRDFKitError(f"{self.path}: truncated tensor file header "
                               f"({len(self.raw)} bytes)")
        self.position += n
        return self.raw[self.position - n:self.position]

    def unpack(self, fmt: str) -> tuple:
        return struct.unpack(fmt, self.take(struct.calcsize(fmt)))
