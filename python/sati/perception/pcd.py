"""Reading and writing organized PCD files as PCL writes them (ascii, binary, binary_compressed).

Only what the perception op needs is decoded: x, y, z and, when present, the colour of the
``rgb`` or ``rgba`` field (PCL packs it as 0xAARRGGBB in a 4-byte float or uint).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sati.perception.lzf import lzf_compress_literal, lzf_decompress

_NUMPY_TYPES = {("F", 4): "<f4", ("F", 8): "<f8", ("U", 1): "u1", ("U", 2): "<u2", ("U", 4): "<u4",
                ("U", 8): "<u8", ("I", 1): "i1", ("I", 2): "<i2", ("I", 4): "<i4", ("I", 8): "<i8"}


class PcdError(ValueError):
    """The file is not a PCD file this reader understands; the message says why."""


@dataclass(frozen=True)
class PcdCloud:
    """An organized cloud read from a PCD file.

    Attributes:
        xyz: float32 array (height, width, 3), metres, NaN for no return.
        rgb: uint8 array (height, width, 3), or None when the file has no colour.
        viewpoint: the VIEWPOINT line: (tx, ty, tz, qw, qx, qy, qz), PCL's order.
    """

    xyz: np.ndarray
    rgb: np.ndarray | None = None
    viewpoint: tuple[float, ...] = field(default=(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0))

    @property
    def width(self) -> int:
        return int(self.xyz.shape[1])

    @property
    def height(self) -> int:
        return int(self.xyz.shape[0])


@dataclass(frozen=True)
class _Header:
    fields: list[str]
    sizes: list[int]
    types: list[str]
    counts: list[int]
    width: int
    height: int
    points: int
    viewpoint: tuple[float, ...]
    data: str


def _parse_header(raw: bytes) -> tuple[_Header, int]:
    """The header and the byte offset where the data starts."""
    entries: dict[str, list[str]] = {}
    offset = 0
    while True:
        end = raw.find(b"\n", offset)
        if end < 0:
            raise PcdError("the header has no DATA line")
        line = raw[offset:end].decode("ascii", errors="replace").strip()
        offset = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        entries[key.upper()] = values
        if key.upper() == "DATA":
            break
    try:
        fields = entries["FIELDS"]
        n = len(fields)
        sizes = [int(v) for v in entries.get("SIZE", ["4"] * n)]
        types = [v.upper() for v in entries.get("TYPE", ["F"] * n)]
        counts = [int(v) for v in entries.get("COUNT", ["1"] * n)]
        width = int(entries["WIDTH"][0])
        height = int(entries.get("HEIGHT", ["1"])[0])
        points = int(entries.get("POINTS", [str(width * height)])[0])
        viewpoint = tuple(float(v) for v in entries.get("VIEWPOINT", ["0", "0", "0", "1", "0", "0", "0"]))
        data = entries["DATA"][0].lower()
    except (KeyError, IndexError, ValueError) as e:
        raise PcdError(f"malformed PCD header: {e}") from None
    if not (len(sizes) == len(types) == len(counts) == n):
        raise PcdError("FIELDS, SIZE, TYPE and COUNT have different lengths")
    if width < 0 or height < 0:
        raise PcdError(f"WIDTH {width} and HEIGHT {height} must not be negative")
    if width == 0 or height == 0:
        raise PcdError(f"the cloud has no points (WIDTH {width}, HEIGHT {height})")
    if any(c < 1 for c in counts) or any(sz < 1 for sz in sizes):
        raise PcdError("every SIZE and COUNT must be at least 1")
    if len(viewpoint) != 7:
        raise PcdError(f"VIEWPOINT needs 7 numbers (tx ty tz qw qx qy qz), not {len(viewpoint)}")
    if points != width * height:
        raise PcdError(f"POINTS {points} differs from WIDTH*HEIGHT {width * height}")
    if data not in ("ascii", "binary", "binary_compressed"):
        raise PcdError(f"unknown DATA format '{data}'")
    for name in ("x", "y", "z"):
        if name not in fields:
            raise PcdError(f"the file has no '{name}' field")
    return _Header(fields, sizes, types, counts, width, height, points, viewpoint, data), offset


def _dtype(header: _Header) -> np.dtype:
    """The packed record of one point (PCL's binary layout)."""
    parts = []
    for i, (name, size, kind, count) in enumerate(zip(header.fields, header.sizes, header.types, header.counts)):
        base = _NUMPY_TYPES.get((kind, size))
        if base is None:
            raise PcdError(f"field '{name}' has unsupported TYPE {kind} SIZE {size}")
        unique = name if name != "_" else f"_pad{i}"
        parts.append((unique, base, (count,)) if count > 1 else (unique, base))
    return np.dtype(parts)


def _read_ascii(header: _Header, body: bytes) -> dict[str, np.ndarray]:
    _dtype(header)  # refuses unsupported types before parsing
    try:
        values = np.array(body.split(), dtype=np.float64)
    except ValueError:
        raise PcdError("ascii data holds a value that is not a number") from None
    per_point = sum(header.counts)
    if values.size != per_point * header.points:
        raise PcdError(f"ascii data has {values.size} values, {per_point * header.points} expected")
    values = values.reshape(header.points, per_point)
    columns, col = {}, 0
    for name, kind, size, count in zip(header.fields, header.types, header.sizes, header.counts):
        if count == 1 and name in ("rgb", "rgba"):
            columns[name] = _ascii_packed_colour(values[:, col])
        elif count == 1:
            columns[name] = values[:, col].astype(_NUMPY_TYPES[(kind, size)])
        col += count
    return columns


def _ascii_packed_colour(values: np.ndarray) -> np.ndarray:
    """PCL writes a packed colour in ascii as its uint32 value, even when TYPE is F; a file
    that holds the float reinterpretation instead is read as such."""
    finite = values[np.isfinite(values)]
    if finite.size == values.size and np.all(finite == np.round(finite)) and np.all((finite >= 0) & (finite < 2**32)):
        return values.astype(np.uint32)
    return values.astype(np.float32).view(np.uint32)


def _read_binary(header: _Header, body: bytes) -> dict[str, np.ndarray]:
    dtype = _dtype(header)
    if len(body) < dtype.itemsize * header.points:
        raise PcdError(f"binary data has {len(body)} bytes, {dtype.itemsize * header.points} expected")
    records = np.frombuffer(body, dtype=dtype, count=header.points)
    return {name: records[name] for name in header.fields if name != "_"}


#: The most bytes one LZF token can produce per byte it takes: a 3-byte back reference gives
#: up to 264 bytes. A stream of c bytes never decodes to more than 88 c bytes.
LZF_MAX_EXPANSION = 88


def _read_compressed(header: _Header, body: bytes) -> dict[str, np.ndarray]:
    """Checks every announced size against the header and the file before allocating: the
    memory used is bounded by the file's size."""
    if len(body) < 8:
        raise PcdError("binary_compressed data is shorter than its 8-byte size header")
    compressed, uncompressed = struct.unpack_from("<II", body, 0)
    if 8 + compressed > len(body):
        raise PcdError(f"binary_compressed data announces {compressed} bytes but has {len(body) - 8}")
    expected = _dtype(header).itemsize * header.points
    if uncompressed != expected:
        raise PcdError(f"binary_compressed data announces {uncompressed} uncompressed bytes; "
                       f"WIDTH x HEIGHT x point size = {expected} expected")
    if uncompressed > LZF_MAX_EXPANSION * compressed:
        raise PcdError(f"binary_compressed data announces {uncompressed} bytes from {compressed} compressed "
                       f"bytes, more than LZF can encode ({LZF_MAX_EXPANSION}x)")
    raw = lzf_decompress(body[8:8 + compressed], uncompressed)
    # Decompressed, the fields are stored one after the other (all x, then all y, ...).
    columns, offset = {}, 0
    for name, kind, size, count in zip(header.fields, header.types, header.sizes, header.counts):
        nbytes = size * count * header.points
        if offset + nbytes > len(raw):
            raise PcdError("binary_compressed data is shorter than its fields")
        if count == 1 and name != "_":
            columns[name] = np.frombuffer(raw, dtype=_NUMPY_TYPES[(kind, size)], count=header.points, offset=offset)
        offset += nbytes
    return columns


def _colour(column: np.ndarray) -> np.ndarray:
    """(r, g, b) bytes from PCL's packed 0xAARRGGBB (stored as float or uint)."""
    packed = np.ascontiguousarray(column).view(np.uint32) if column.dtype.itemsize == 4 else column.astype(np.uint32)
    return np.stack([(packed >> 16) & 0xFF, (packed >> 8) & 0xFF, packed & 0xFF], axis=-1).astype(np.uint8)


def read_pcd(path: str | Path) -> PcdCloud:
    """Reads an organized PCD file.

    Args:
        path: a ``.pcd`` file with x, y, z fields and optionally rgb / rgba, in any of PCL's
            three DATA formats.

    Returns:
        The cloud as (height, width, 3) arrays; non-finite coordinates become NaN.

    Raises:
        PcdError: the file is malformed or truncated, announces negative or zero dimensions,
            or announces more data than it holds (checked before allocating: the memory used
            is bounded by the file's size). HEIGHT 1 (unorganized) is read as one row.
        OSError: the file cannot be read.
    """
    raw = Path(path).read_bytes()
    header, offset = _parse_header(raw)
    body = raw[offset:]
    reader = {"ascii": _read_ascii, "binary": _read_binary, "binary_compressed": _read_compressed}[header.data]
    columns = reader(header, body)
    shape = (header.height, header.width)
    xyz = np.stack([np.asarray(columns[c], dtype=np.float32) for c in ("x", "y", "z")], axis=-1).reshape(*shape, 3)
    xyz = np.where(np.isfinite(xyz).all(axis=-1, keepdims=True), xyz, np.float32(np.nan)).astype(np.float32)
    rgb = None
    for name in ("rgb", "rgba"):
        if name in columns:
            rgb = _colour(columns[name]).reshape(*shape, 3)
            break
    return PcdCloud(xyz=xyz, rgb=rgb, viewpoint=header.viewpoint)


def write_pcd(path: str | Path, xyz: np.ndarray, rgb: np.ndarray | None = None, *, data: str = "binary") -> None:
    """Writes an organized cloud as PCL does (fields x y z [rgb as packed float]).

    Args:
        path: the file to write.
        xyz: float array (height, width, 3), metres; NaN for no return.
        rgb: uint8 array (height, width, 3) or None.
        data: ``"ascii"``, ``"binary"`` or ``"binary_compressed"`` (stored as LZF literal runs).

    Raises:
        ValueError: the arrays have the wrong shapes or data is unknown.
    """
    xyz = np.asarray(xyz, dtype=np.float32)
    if xyz.ndim != 3 or xyz.shape[2] != 3:
        raise ValueError(f"xyz must be (height, width, 3), not {xyz.shape}")
    if data not in ("ascii", "binary", "binary_compressed"):
        raise ValueError(f"unknown data format '{data}'")
    height, width = xyz.shape[:2]
    n = width * height
    names = ["x", "y", "z"]
    columns = [xyz[..., 0].ravel(), xyz[..., 1].ravel(), xyz[..., 2].ravel()]
    if rgb is not None:
        rgb = np.asarray(rgb, dtype=np.uint8)
        if rgb.shape != xyz.shape:
            raise ValueError(f"rgb must be {xyz.shape}, not {rgb.shape}")
        c = rgb.reshape(n, 3).astype(np.uint32)
        columns.append(((c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]).view(np.float32))
        names.append("rgb")
    k = len(names)
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(names)}\nSIZE {' '.join(['4'] * k)}\nTYPE {' '.join(['F'] * k)}\n"
        f"COUNT {' '.join(['1'] * k)}\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {n}\nDATA {data}\n"
    ).encode("ascii")
    if data == "ascii":
        # As PCL does: coordinates as floats, a packed colour as its uint32 value.
        cols = [[repr(float(v)) if np.isfinite(v) else "nan" for v in c] for c in columns[:3]]
        if rgb is not None:
            cols.append([str(int(v)) for v in columns[3].view(np.uint32)])
        lines = [" ".join(row) for row in zip(*cols)]
        body = ("\n".join(lines) + "\n").encode("ascii")
    elif data == "binary":
        body = np.stack(columns, axis=-1).astype("<f4").tobytes()
    else:
        raw = b"".join(col.astype("<f4").tobytes() for col in columns)
        packed = lzf_compress_literal(raw)
        body = struct.pack("<II", len(packed), len(raw)) + packed
    Path(path).write_bytes(header + body)
