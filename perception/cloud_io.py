"""Reading and writing point clouds and depth images (the first step of the QSn3D paper, section 4.1).

Formats:

- PCD (PCL's own format), ``DATA ascii``, ``binary`` and ``binary_compressed`` (LZF), organised
  (WIDTH x HEIGHT, NaN for missing returns) or not. Fields ``x y z`` are required; ``normal_x normal_y
  normal_z``, ``curvature`` and the colour (a packed ``rgb`` / ``rgba``, or separate ``r g b`` bytes) are
  read when present; every other field (padding ``_``, descriptors with COUNT > 1) is skipped using its
  SIZE, TYPE and COUNT.
- PLY, ``ascii``, ``binary_little_endian`` and ``binary_big_endian``: the ``vertex`` element's ``x y z``
  and, when present, ``nx ny nz`` and ``red green blue`` (or ``diffuse_red ...`` or ``r g b``).
- Depth images (16-bit PNG, 16-bit PGM as in NYU Depth v2, 32-bit float TIFF), back-projected with pinhole
  intrinsics into an organised cloud, optionally coloured from a registered 8-bit RGB image.

Everything that is not a well-formed cloud raises :class:`CloudFormatError` with a one-line message; the size
of the data is checked from the header before any of it is read, so garbage input never hangs or exhausts
memory.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from qsn3d.perception.camera import KINECT_V1, CameraIntrinsics

__all__ = [
    "DEFAULT_MAX_POINTS",
    "KINECT_V1",
    "CameraIntrinsics",
    "Cloud",
    "CloudFormatError",
    "read_cloud",
    "read_depth_image",
    "read_intrinsics",
    "write_pcd",
    "write_ply",
]

DEFAULT_MAX_POINTS = 5_000_000

# A PCD or PLY header is a few hundred bytes; anything longer than this is not one.
_MAX_HEADER_BYTES = 64 * 1024


class CloudFormatError(ValueError):
    """A file that is not a (well-formed, supported) point cloud or depth image."""


@dataclass(frozen=True, eq=False)
class Cloud:
    """A point cloud as read from a file.

    ``points`` is (N, 3) float64 in the file's frame and units. An organised cloud (``height > 1``) keeps
    one row per pixel, N = width * height in row-major order, with NaN rows for missing returns; an
    unorganised cloud has ``height == 1`` and only finite points.

    ``colours`` is (N, 3) uint8 RGB with the same rows as ``points`` (a NaN point of an organised cloud keeps
    its pixel's colour; an unorganised cloud's colours are filtered with its points), or None when the file
    has no colour. It is the last field so that positional ``Cloud(points, normals, ...)`` calls still work.
    """

    points: np.ndarray  # (N, 3) float64
    normals: np.ndarray | None = None  # (N, 3) float64, or None when the file has none
    width: int = 0
    height: int = 1
    curvature: np.ndarray | None = None  # (N,) float64, PCD ``curvature`` field when present
    colours: np.ndarray | None = None  # (N, 3) uint8 RGB, or None when the file has no colour

    @property
    def is_organised(self) -> bool:
        return self.height > 1

    def __len__(self) -> int:
        return int(self.points.shape[0])


# ---------------------------------------------------------------------------------------------------------
# Reading


def read_cloud(path: str | os.PathLike[str], max_points: int = DEFAULT_MAX_POINTS) -> Cloud:
    """Read a PCD or PLY file (the format is told by the file's first bytes, not its name)."""
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as error:
        raise CloudFormatError(f"{path}: cannot read: {error.strerror or error}") from error
    if not data:
        raise CloudFormatError(f"{path}: empty file")
    try:
        if data[:4] == b"ply\n" or data[:5] == b"ply\r\n":
            return _read_ply(data, max_points)
        if _looks_like_pcd(data):
            return _read_pcd(data, max_points)
    except CloudFormatError as error:
        raise CloudFormatError(f"{path}: {error}") from None
    raise CloudFormatError(f"{path}: not a point cloud (neither a PCD nor a PLY header)")


def _looks_like_pcd(data: bytes) -> bool:
    head = data[:256].lstrip()
    return head.startswith((b"# .PCD", b"#.PCD", b"VERSION", b"FIELDS"))


def _header_lines(data: bytes, terminator: re.Pattern[bytes]) -> tuple[list[str], int]:
    """The header's lines and the offset of the first data byte, the header ending at ``terminator``."""
    match = terminator.search(data, 0, _MAX_HEADER_BYTES)
    if match is None:
        raise CloudFormatError("header has no end (no DATA / end_header line in the first 64 KiB)")
    try:
        text = data[: match.end()].decode("ascii")
    except UnicodeDecodeError:
        raise CloudFormatError("header is not ASCII text") from None
    return text.splitlines(), match.end()


# --- PCD -------------------------------------------------------------------------------------------------

_PCD_DATA_LINE = re.compile(rb"^[ \t]*DATA[ \t]+[A-Za-z_]+[ \t]*\r?\n", re.MULTILINE)
_PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4",
              ("U", 8): "u8", ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("I", 8): "i8"}


@dataclass(frozen=True)
class _PcdHeader:
    fields: list[str]
    sizes: list[int]
    types: list[str]
    counts: list[int]
    width: int
    height: int
    points: int
    data: str  # "ascii", "binary" or "binary_compressed"
    colour: tuple[str, ...] = ()  # ("rgb",) or ("rgba",) packed, ("r", "g", "b") separate, () none


def _parse_pcd_header(lines: list[str]) -> _PcdHeader:
    entries: dict[str, list[str]] = {}
    for line in lines:
        words = line.split()
        if not words or words[0].startswith("#"):
            continue
        entries[words[0].upper()] = words[1:]

    def integers(key: str) -> list[int]:
        try:
            return [int(word) for word in entries[key]]
        except ValueError:
            raise CloudFormatError(f"{key} must be integers, got {' '.join(entries[key])!r}") from None

    for key in ("FIELDS", "SIZE", "TYPE", "WIDTH", "HEIGHT", "DATA"):
        if key not in entries or not entries[key]:
            raise CloudFormatError(f"PCD header has no {key} line")
    fields = entries["FIELDS"]
    sizes = integers("SIZE")
    types = [word.upper() for word in entries["TYPE"]]
    counts = integers("COUNT") if "COUNT" in entries else [1] * len(fields)
    if not len(fields) == len(sizes) == len(types) == len(counts):
        raise CloudFormatError(
            f"FIELDS, SIZE, TYPE and COUNT differ in length ({len(fields)}, {len(sizes)}, {len(types)}, "
            f"{len(counts)})")
    for name, size, kind, count in zip(fields, sizes, types, counts, strict=True):
        if (kind, size) not in _PCD_TYPES:
            raise CloudFormatError(f"field {name!r} has unsupported TYPE {kind} SIZE {size}")
        if count < 1:
            raise CloudFormatError(f"field {name!r} has COUNT {count}")
    for axis in ("x", "y", "z"):
        if axis not in fields:
            raise CloudFormatError(f"wrong field layout: no {axis!r} field in FIELDS {' '.join(fields)}")
        if counts[fields.index(axis)] != 1:
            raise CloudFormatError(f"wrong field layout: field {axis!r} has COUNT > 1")
    for key in ("WIDTH", "HEIGHT", "POINTS"):
        if key in entries and len(entries[key]) != 1:
            raise CloudFormatError(f"{key} must be one integer, got {' '.join(entries[key])!r}")
    (width,), (height,) = integers("WIDTH"), integers("HEIGHT")
    points = integers("POINTS")[0] if "POINTS" in entries else width * height
    if width < 0 or height < 0 or points < 0:
        raise CloudFormatError("WIDTH, HEIGHT and POINTS must not be negative")
    if width * height != points:
        raise CloudFormatError(f"WIDTH*HEIGHT = {width}*{height} = {width * height} but POINTS = {points}")
    data = entries["DATA"][0].lower()
    if data not in ("ascii", "binary", "binary_compressed"):
        raise CloudFormatError(f"unsupported DATA {data!r}")
    colour = _pcd_colour_fields(fields, sizes, types, counts)
    return _PcdHeader(fields, sizes, types, counts, width, height, points, data, colour)


def _pcd_colour_fields(fields: list[str], sizes: list[int], types: list[str], counts: list[int]) -> tuple[str, ...]:
    """The fields that hold the colour: a packed ``rgb`` (or ``rgba``), else ``r g b`` bytes, else none.

    The layout is checked here, with the rest of the header, so that a colour field the readers would
    misread (an ``rgb`` of 1 byte, say) is refused before any data is touched rather than decoded as noise.
    """
    for name in ("rgb", "rgba"):
        if name in fields:
            index = fields.index(name)
            if sizes[index] != 4 or counts[index] != 1 or types[index] not in ("F", "U", "I"):
                raise CloudFormatError(
                    f"colour field {name!r} must be one packed 4-byte value (SIZE 4, TYPE F, U or I, COUNT 1), "
                    f"got SIZE {sizes[index]} TYPE {types[index]} COUNT {counts[index]}")
            return (name,)
    if all(name in fields for name in ("r", "g", "b")):
        for name in ("r", "g", "b"):
            index = fields.index(name)
            if (sizes[index], types[index], counts[index]) != (1, "U", 1):
                raise CloudFormatError(
                    f"colour field {name!r} must be one byte (SIZE 1, TYPE U, COUNT 1), got SIZE {sizes[index]} "
                    f"TYPE {types[index]} COUNT {counts[index]}")
        return ("r", "g", "b")
    return ()


def _unpack_packed(record_bytes: np.ndarray, offset: int) -> np.ndarray:
    """(N, 3) RGB from the little-endian packed ``0xAARRGGBB`` at byte ``offset`` of each (N, k) uint8 row.

    The bytes are copied directly (b, g, r lie at offsets 0, 1, 2) rather than shifted and masked out of a
    uint32: three column copies are ~4x faster than three shift-and-mask passes on a 640x480 frame, and give
    a C-ordered array (a fancy index over the columns gives a Fortran-ordered one, which later row filters
    copy three times slower). The same bytes serve PCL's float ``rgb``, whose 4 bytes are the packed value
    bit-cast to float32.
    """
    colours = np.empty((len(record_bytes), 3), dtype=np.uint8)
    for channel, byte in enumerate((offset + 2, offset + 1, offset)):
        colours[:, channel] = record_bytes[:, byte]
    return colours


def _read_pcd(data: bytes, max_points: int) -> Cloud:
    lines, start = _header_lines(data, _PCD_DATA_LINE)
    header = _parse_pcd_header(lines)
    if header.points > max_points:
        raise CloudFormatError(f"{header.points} points is over the limit of {max_points}")
    if header.points == 0:
        raise CloudFormatError("PCD has no points (POINTS 0)")
    body = memoryview(data)[start:]
    if header.data == "ascii":
        columns = _pcd_ascii_columns(body, header)
    elif header.data == "binary":
        columns = _pcd_binary_columns(body, header)
    else:
        columns = _pcd_compressed_columns(body, header)
    return _cloud_from_columns(columns, header.width, header.height)


def _column_offsets(header: _PcdHeader, unit: str) -> dict[str, int]:
    """Offset of each wanted field's first element, in bytes (``unit='bytes'``) or values (``'values'``)."""
    offsets: dict[str, int] = {}
    position = 0
    for name, size, count in zip(header.fields, header.sizes, header.counts, strict=True):
        offsets.setdefault(name, position)
        position += size * count if unit == "bytes" else count
    return offsets


_WANTED = ("x", "y", "z", "normal_x", "normal_y", "normal_z", "curvature")


def _pcd_ascii_columns(body: memoryview, header: _PcdHeader) -> dict[str, np.ndarray]:
    values_per_point = sum(header.counts)
    rows = bytes(body).split(b"\n")
    rows = [row for row in rows if row.strip()]
    if len(rows) < header.points:
        raise CloudFormatError(f"truncated PCD: {len(rows)} data rows but POINTS = {header.points}")
    tokens = b" ".join(rows[: header.points]).split()
    if len(tokens) != header.points * values_per_point:
        raise CloudFormatError(
            f"wrong field layout: {len(tokens)} values in {header.points} rows, expected "
            f"{values_per_point} per row")
    try:
        table = np.array(tokens, dtype=np.float64).reshape(header.points, values_per_point)
    except ValueError:
        raise CloudFormatError("ASCII data holds something that is not a number") from None
    offsets = _column_offsets(header, "values")
    columns = {}
    for name in _WANTED:
        if name in offsets:
            index = header.fields.index(name)
            # Round to the declared type, as PCL does: ASCII "F 4" values are float32.
            columns[name] = table[:, offsets[name]].astype(_PCD_TYPES[(header.types[index], header.sizes[index])])
    if len(header.colour) == 1:
        name = header.colour[0]
        packed = _ascii_packed(table[:, offsets[name]], header.types[header.fields.index(name)])
        columns["colours"] = _unpack_packed(packed.astype("<u4").view(np.uint8).reshape(-1, 4), 0)
    elif header.colour:
        with np.errstate(invalid="ignore"):
            channels = [np.nan_to_num(table[:, offsets[name]]).clip(0, 255) for name in header.colour]
        columns["colours"] = np.column_stack(channels).astype(np.uint8)
    return columns


def _ascii_packed(values: np.ndarray, kind: str) -> np.ndarray:
    """The uint32 packed colours of an ASCII ``rgb`` column (parsed as float64).

    Writers disagree on how to print a TYPE F ``rgb``: PCL >= 1.8 prints the uint32 (a fully opaque colour
    bit-cast to float is NaN, so the float text would lose it), older PCL and other writers print the float
    whose bits are the colour (``4.2108e-39``). An integer text is therefore taken as the packed value and
    anything else as the float32 to bit-cast. The two agree at 0; a float that is itself an integer >= 1 has
    an alpha byte of at least 0x3F, which no colour writer emits with a float field. Text that cannot hold a
    colour (NaN, out of range) gives black rather than refusing the whole cloud over its colour.
    """
    with np.errstate(invalid="ignore", over="ignore"):
        values = np.where(np.isfinite(values), values, 0.0)
        integral = (values == np.floor(values)) & (values >= -(2.0**31)) & (values < 2.0**32)
        whole = np.where(integral, values, 0.0)
        packed = np.where(whole < 0, whole + 2.0**32, whole).astype(np.uint32)  # TYPE I: signed
        if kind == "F":
            bits = np.where(integral | (np.abs(values) > 3.4e38), 0.0, values).astype(np.float32).view(np.uint32)
            packed = np.where(integral, packed, bits)
    return packed


def _pcd_dtype(header: _PcdHeader) -> np.dtype:
    """Structured dtype of one binary PCD record (fields renamed, as PCL repeats the padding name ``_``)."""
    names, formats, offsets = [], [], []
    position = 0
    for index, (size, kind, count) in enumerate(zip(header.sizes, header.types, header.counts, strict=True)):
        names.append(f"field{index}")
        base = "<" + _PCD_TYPES[(kind, size)]
        formats.append(base if count == 1 else (base, (count,)))
        offsets.append(position)
        position += size * count
    return np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": position})


def _pcd_binary_columns(body: memoryview, header: _PcdHeader) -> dict[str, np.ndarray]:
    record_size = sum(size * count for size, count in zip(header.sizes, header.counts, strict=True))
    if len(body) < header.points * record_size:
        raise CloudFormatError(
            f"truncated PCD: {len(body) // record_size} points of data but POINTS = {header.points}")
    record = _pcd_dtype(header)
    table = np.frombuffer(body, dtype=record, count=header.points)
    columns = {}
    for name in _WANTED:
        if name in header.fields:
            columns[name] = table[f"field{header.fields.index(name)}"]
    if header.colour:
        offsets = _column_offsets(header, "bytes")
        record_bytes = np.frombuffer(body, dtype=np.uint8, count=header.points * record.itemsize)
        record_bytes = record_bytes.reshape(header.points, record.itemsize)
        if len(header.colour) == 1:
            columns["colours"] = _unpack_packed(record_bytes, offsets[header.colour[0]])
        else:
            columns["colours"] = np.ascontiguousarray(record_bytes[:, [offsets[name] for name in header.colour]])
    return columns


def _pcd_compressed_columns(body: memoryview, header: _PcdHeader) -> dict[str, np.ndarray]:
    if len(body) < 8:
        raise CloudFormatError("truncated PCD: binary_compressed data has no size words")
    compressed_size, uncompressed_size = np.frombuffer(body[:8], dtype="<u4")
    record_size = sum(size * count for size, count in zip(header.sizes, header.counts, strict=True))
    if uncompressed_size != header.points * record_size:
        raise CloudFormatError(
            f"binary_compressed data unpacks to {uncompressed_size} bytes, not POINTS*record = "
            f"{header.points * record_size}")
    if len(body) - 8 < compressed_size:
        raise CloudFormatError(
            f"truncated PCD: {len(body) - 8} bytes of compressed data, header says {compressed_size}")
    # An LZF token of 3 bytes yields at most 264, so a larger claim is corrupt (and would waste memory).
    if uncompressed_size > 88 * int(compressed_size) + 32:
        raise CloudFormatError(
            f"corrupt binary_compressed data ({compressed_size} bytes cannot unpack to {uncompressed_size})")
    raw = lzf_decompress(bytes(body[8: 8 + int(compressed_size)]), int(uncompressed_size))
    # The unpacked data is stored field by field (all x, then all y, ...), not point by point.
    columns = {}
    offsets = _column_offsets(header, "bytes")
    for name in _WANTED:
        if name in offsets:
            index = header.fields.index(name)
            kind = "<" + _PCD_TYPES[(header.types[index], header.sizes[index])]
            columns[name] = np.frombuffer(raw, dtype=kind, count=header.points,
                                          offset=offsets[name] * header.points)
    if len(header.colour) == 1:
        packed = np.frombuffer(raw, dtype=np.uint8, count=4 * header.points,
                               offset=offsets[header.colour[0]] * header.points)
        columns["colours"] = _unpack_packed(packed.reshape(header.points, 4), 0)
    elif header.colour:
        columns["colours"] = np.column_stack([
            np.frombuffer(raw, dtype=np.uint8, count=header.points, offset=offsets[name] * header.points)
            for name in header.colour])
    return columns


def lzf_decompress(data: bytes, expected_size: int) -> bytes:
    """Unpack LZF (liblzf's format, used by PCD ``binary_compressed``) into exactly ``expected_size`` bytes.

    Every length is checked against the input and the output, so corrupt data raises
    :class:`CloudFormatError` instead of reading or writing out of bounds.
    """
    output = bytearray(expected_size)
    source, target, end = 0, 0, len(data)
    try:
        while source < end:
            control = data[source]
            source += 1
            if control < 32:  # a run of control + 1 literal bytes
                length = control + 1
                if source + length > end or target + length > expected_size:
                    raise CloudFormatError("corrupt binary_compressed data (literal run out of bounds)")
                output[target: target + length] = data[source: source + length]
                source += length
                target += length
                continue
            length = control >> 5  # a back reference
            if length == 7:
                length += data[source]
                source += 1
            reference = target - ((control & 0x1F) << 8) - data[source] - 1
            source += 1
            length += 2
            if reference < 0 or target + length > expected_size:
                raise CloudFormatError("corrupt binary_compressed data (back reference out of bounds)")
            distance = target - reference
            if distance >= length:
                output[target: target + length] = output[reference: reference + length]
            else:  # the reference overlaps the bytes being written: repeat its period
                period = bytes(output[reference:target])
                output[target: target + length] = (period * (length // distance + 1))[:length]
            target += length
    except IndexError:
        raise CloudFormatError("corrupt binary_compressed data (ends inside a back reference)") from None
    if target != expected_size:
        raise CloudFormatError(f"corrupt binary_compressed data ({target} of {expected_size} bytes unpacked)")
    return bytes(output)


def _cloud_from_columns(columns: dict[str, np.ndarray], width: int, height: int) -> Cloud:
    points = np.column_stack([columns["x"], columns["y"], columns["z"]]).astype(np.float64)
    normals = None
    if all(name in columns for name in ("normal_x", "normal_y", "normal_z")):
        normals = np.column_stack([columns["normal_x"], columns["normal_y"], columns["normal_z"]])
        normals = normals.astype(np.float64)
    curvature = columns["curvature"].astype(np.float64) if "curvature" in columns else None
    colours = columns.get("colours")  # (N, 3) uint8, already a copy (not a view of the file's bytes)
    if height > 1:
        return Cloud(points, normals, width, height, curvature, colours)
    finite = np.isfinite(points).all(axis=1)
    if not finite.all():
        # np.compress copies the kept rows ~4x faster than boolean indexing (5 -> 1 ms per array at 640x480),
        # which pays for filtering the colours too.
        points = np.compress(finite, points, axis=0)
        normals = None if normals is None else np.compress(finite, normals, axis=0)
        curvature = None if curvature is None else np.compress(finite, curvature)
        colours = None if colours is None else np.compress(finite, colours, axis=0)
    return Cloud(points, normals, len(points), 1, curvature, colours)


# --- PLY -------------------------------------------------------------------------------------------------

_PLY_END = re.compile(rb"^end_header[ \t]*\r?\n", re.MULTILINE)
_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


@dataclass
class _PlyElement:
    name: str
    count: int
    properties: list[tuple[str, str]]  # (name, numpy kind); lists make the element unreadable here
    has_list: bool = False


def _parse_ply_header(lines: list[str]) -> tuple[str, list[_PlyElement]]:
    file_format = ""
    elements: list[_PlyElement] = []
    for line in lines[1:]:
        words = line.split()
        if not words or words[0] in ("comment", "obj_info", "end_header"):
            continue
        if words[0] == "format" and len(words) >= 2:
            file_format = words[1]
        elif words[0] == "element" and len(words) == 3:
            try:
                elements.append(_PlyElement(words[1], int(words[2]), []))
            except ValueError:
                raise CloudFormatError(f"bad element line {line!r}") from None
        elif words[0] == "property" and elements:
            if len(words) == 5 and words[1] == "list":
                elements[-1].has_list = True
                elements[-1].properties.append((words[4], "list"))
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1].properties.append((words[2], _PLY_TYPES[words[1]]))
            else:
                raise CloudFormatError(f"bad property line {line!r}")
        else:
            raise CloudFormatError(f"unexpected PLY header line {line!r}")
    if file_format not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise CloudFormatError(f"unsupported PLY format {file_format or '(none)'!r}")
    return file_format, elements


def _read_ply(data: bytes, max_points: int) -> Cloud:
    lines, start = _header_lines(data, _PLY_END)
    file_format, elements = _parse_ply_header(lines)
    names = [element.name for element in elements]
    if "vertex" not in names:
        raise CloudFormatError("PLY has no vertex element")
    vertex = elements[names.index("vertex")]
    if vertex.count > max_points:
        raise CloudFormatError(f"{vertex.count} points is over the limit of {max_points}")
    if vertex.count == 0:
        raise CloudFormatError("PLY has no vertices")
    if vertex.has_list:
        raise CloudFormatError("PLY vertex element has a list property")
    property_names = [name for name, _ in vertex.properties]
    for axis in ("x", "y", "z"):
        if axis not in property_names:
            raise CloudFormatError(f"wrong field layout: vertex element has no {axis!r} property")
    colour = _ply_colour_properties(vertex)
    before = elements[: names.index("vertex")]
    if any(element.has_list for element in before):
        raise CloudFormatError("PLY elements with list properties before the vertices are not supported")
    body = memoryview(data)[start:]
    if file_format == "ascii":
        skip = sum(element.count for element in before)
        rows = bytes(body).split(b"\n")
        rows = [row for row in rows if row.strip()][skip: skip + vertex.count]
        if len(rows) < vertex.count:
            raise CloudFormatError(f"truncated PLY: {len(rows)} vertex rows but {vertex.count} declared")
        tokens = b" ".join(rows).split()
        if len(tokens) != vertex.count * len(vertex.properties):
            raise CloudFormatError("wrong field layout: vertex rows do not match the vertex properties")
        try:
            table = np.array(tokens, dtype=np.float64).reshape(vertex.count, len(vertex.properties))
        except ValueError:
            raise CloudFormatError("ASCII PLY data holds something that is not a number") from None
        # Round to the declared types ("float" is float32), as binary data would be.
        columns = {name: table[:, index].astype(kind) for index, (name, kind) in enumerate(vertex.properties)
                   if kind != "list"}
    else:
        order = "<" if file_format == "binary_little_endian" else ">"
        offset = sum(element.count * np.dtype([(n, order + k) for n, k in element.properties]).itemsize
                     for element in before)
        record = np.dtype([(f"p{i}", order + kind) for i, (_, kind) in enumerate(vertex.properties)])
        if len(body) < offset + vertex.count * record.itemsize:
            raise CloudFormatError(f"truncated PLY: data shorter than {vertex.count} vertices")
        table = np.frombuffer(body, dtype=record, count=vertex.count, offset=offset)
        columns = {name: table[f"p{i}"] for i, (name, _) in enumerate(vertex.properties)}
    renamed = {"x": columns["x"], "y": columns["y"], "z": columns["z"]}
    if all(name in columns for name in ("nx", "ny", "nz")):
        renamed |= {"normal_x": columns["nx"], "normal_y": columns["ny"], "normal_z": columns["nz"]}
    if colour:
        renamed["colours"] = np.column_stack([_ply_channel(columns[name]) for name in colour])
    return _cloud_from_columns(renamed, vertex.count, 1)


_PLY_COLOURS = (("red", "green", "blue"), ("diffuse_red", "diffuse_green", "diffuse_blue"), ("r", "g", "b"))


def _ply_colour_properties(vertex: _PlyElement) -> tuple[str, ...]:
    """The vertex properties that hold the colour (the first complete naming of the three), or ().

    Colours are uchar by convention; float colours in [0, 1] (written by some tools) are accepted too. Any
    other type is refused from the header, as it has no agreed scale to turn into a byte.
    """
    kinds = dict(vertex.properties)
    for names in _PLY_COLOURS:
        if all(name in kinds for name in names):
            for name in names:
                if kinds[name] not in ("u1", "f4", "f8"):
                    raise CloudFormatError(f"colour property {name!r} must be uchar (or float in [0, 1]), "
                                           f"is {np.dtype(kinds[name]).name}")
            return names
    return ()


def _ply_channel(values: np.ndarray) -> np.ndarray:
    """One colour channel as uint8: bytes as they are, floats in [0, 1] scaled (clipped, NaN black)."""
    if values.dtype.kind == "u":
        return values
    return np.nan_to_num(np.round(values.astype(np.float64) * 255.0)).clip(0, 255).astype(np.uint8)


# --- depth images ----------------------------------------------------------------------------------------


def read_intrinsics(path: str | os.PathLike[str]) -> CameraIntrinsics:
    """Read intrinsics JSON: Open3D's ``PinholeCameraIntrinsic`` layout (``width``, ``height`` and a
    column-major ``intrinsic_matrix``), optionally with ``depth_scale_units_per_metre``; plain ``fx fy cx cy``
    keys are accepted too."""
    path = Path(path)
    try:
        document = json.loads(path.read_text())
        width, height = int(document["width"]), int(document["height"])
        if "intrinsic_matrix" in document:
            matrix = np.asarray(document["intrinsic_matrix"], dtype=np.float64)
            if matrix.size != 9:
                raise CloudFormatError(f"{path}: intrinsic_matrix must have 9 numbers")
            matrix = matrix.reshape(3, 3).T  # stored column-major by Open3D
            fx, fy, cx, cy = matrix[0, 0], matrix[1, 1], matrix[0, 2], matrix[1, 2]
        else:
            fx, fy, cx, cy = (float(document[key]) for key in ("fx", "fy", "cx", "cy"))
        scale = document.get("depth_scale_units_per_metre", document.get("depth_scale"))
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise CloudFormatError(f"{path}: not an intrinsics JSON ({error})") from None
    return CameraIntrinsics(width, height, float(fx), float(fy), float(cx), float(cy),
                            None if scale is None else float(scale))


def read_depth_image(path: str | os.PathLike[str], intrinsics: CameraIntrinsics | str | os.PathLike[str] |
                     None = None, depth_scale: float | None = None,
                     colour: str | os.PathLike[str] | None = None) -> Cloud:
    """Back-project a depth image into an organised cloud (camera optical frame, metres).

    ``depth_scale`` is depth units per metre; by default the intrinsics' own, else 1000 (millimetres) for
    integer images and 1 for float images. Pixels with depth 0 or not finite become NaN points.
    ``intrinsics`` is a :class:`CameraIntrinsics`, a path to an intrinsics JSON, or None for Kinect v1.
    ``colour`` is an 8-bit RGB image registered to the depth image (same size, pixel for pixel, as NYU
    Depth v2's and TUM's colour frames are), which fills ``Cloud.colours`` one row per pixel; there is no
    reprojection, so an unregistered colour image must be registered first.
    """
    path = Path(path)
    if intrinsics is None:
        intrinsics = KINECT_V1
    elif not isinstance(intrinsics, CameraIntrinsics):
        intrinsics = read_intrinsics(intrinsics)
    depth = _read_depth_pixels(path)
    height, width = depth.shape
    if (width, height) != (intrinsics.width, intrinsics.height):
        raise CloudFormatError(
            f"{path}: image is {width}x{height} but the intrinsics are for "
            f"{intrinsics.width}x{intrinsics.height}")
    if depth_scale is None:
        depth_scale = intrinsics.depth_scale
    if depth_scale is None:
        depth_scale = 1.0 if np.issubdtype(depth.dtype, np.floating) else 1000.0
    z = depth.astype(np.float64) / depth_scale
    z[(z <= 0) | ~np.isfinite(z)] = np.nan
    columns, rows = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    x = (columns - intrinsics.cx) * z / intrinsics.fx
    y = (rows - intrinsics.cy) * z / intrinsics.fy
    points = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    colours = None if colour is None else _read_colour_pixels(Path(colour), width, height)
    return Cloud(points, None, width, height, None, colours)


def _read_colour_pixels(path: Path, width: int, height: int) -> np.ndarray:
    """The (width * height, 3) uint8 RGB of a colour image, refused unless it is ``width`` x ``height``.

    The size is checked from the image header before the pixels are decoded; RGBA (and RGBX) images lose
    their alpha, but grey, palette and 16-bit images are refused, as they are more likely a wrong file (a
    depth image passed twice, say) than a colour frame.
    """
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as image:
            if image.mode not in ("RGB", "RGBA", "RGBX"):
                raise CloudFormatError(f"{path}: image mode {image.mode} is not an 8-bit RGB colour image")
            if image.size != (width, height):
                raise CloudFormatError(
                    f"{path}: colour image is {image.size[0]}x{image.size[1]} but the depth image is "
                    f"{width}x{height}")
            pixels = np.asarray(image.convert("RGB") if image.mode != "RGB" else image)
    except FileNotFoundError as error:
        raise CloudFormatError(f"{path}: cannot read: {error.strerror or error}") from None
    except (UnidentifiedImageError, OSError, Image.DecompressionBombError) as error:
        raise CloudFormatError(f"{path}: not a colour image ({error})") from None
    return np.ascontiguousarray(pixels, dtype=np.uint8).reshape(-1, 3)


def _read_depth_pixels(path: Path) -> np.ndarray:
    """The depth image as a 2-D array (uint16 or float), from PGM/PPM-less netpbm, PNG, TIFF or .npy."""
    try:
        head = path.open("rb").read(2)
    except OSError as error:
        raise CloudFormatError(f"{path}: cannot read: {error.strerror or error}") from error
    if not head:
        raise CloudFormatError(f"{path}: empty file")
    if head in (b"P5", b"P2"):
        return _read_pgm(path)
    if path.suffix.lower() == ".npy":
        try:
            depth = np.load(path, allow_pickle=False)
        except (OSError, ValueError) as error:
            raise CloudFormatError(f"{path}: not a depth image ({error})") from None
    else:
        from PIL import Image, UnidentifiedImageError

        try:
            with Image.open(path) as image:
                if image.mode not in ("I;16", "I;16B", "I;16L", "I", "F", "L"):
                    raise CloudFormatError(f"{path}: image mode {image.mode} is not a depth image")
                depth = np.asarray(image)
        except (UnidentifiedImageError, OSError) as error:
            raise CloudFormatError(f"{path}: not a depth image ({error})") from None
    if depth.ndim != 2:
        raise CloudFormatError(f"{path}: depth image must have one channel, has shape {depth.shape}")
    return depth


def _read_pgm(path: Path) -> np.ndarray:
    data = path.read_bytes()
    # Header: magic, width, height, maxval separated by whitespace (with # comments), then one whitespace.
    match = re.match(rb"(P[25])(?:\s+|#[^\n]*\n)+(\d+)(?:\s+|#[^\n]*\n)+(\d+)(?:\s+|#[^\n]*\n)+(\d+)\s",
                     data[:_MAX_HEADER_BYTES])
    if match is None:
        raise CloudFormatError(f"{path}: bad PGM header")
    magic, width, height, maxval = match.group(1), *map(int, match.groups()[1:])
    if not 0 < maxval < 65536 or width <= 0 or height <= 0:
        raise CloudFormatError(f"{path}: bad PGM size {width}x{height} maxval {maxval}")
    if width * height > DEFAULT_MAX_POINTS:
        raise CloudFormatError(f"{path}: {width * height} pixels is over the limit of {DEFAULT_MAX_POINTS}")
    body = data[match.end():]
    if magic == b"P2":
        values = body.split()
        if len(values) < width * height:
            raise CloudFormatError(f"{path}: truncated PGM")
        return np.array(values[: width * height], dtype=np.uint16).reshape(height, width)
    kind = ">u2" if maxval > 255 else "u1"  # netpbm stores 16-bit samples big-endian
    size = width * height * np.dtype(kind).itemsize
    if len(body) < size:
        raise CloudFormatError(f"{path}: truncated PGM ({len(body)} of {size} data bytes)")
    return np.frombuffer(body, dtype=kind, count=width * height).reshape(height, width).astype(np.uint16)


# ---------------------------------------------------------------------------------------------------------
# Writing


def _checked(points: np.ndarray, normals: np.ndarray | None) -> tuple[np.ndarray, np.ndarray | None]:
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must be (N, 3), got {points.shape}")
    if normals is not None:
        normals = np.asarray(normals, dtype=np.float64)
        if normals.shape != points.shape:
            raise ValueError(f"normals must have the shape of points {points.shape}, got {normals.shape}")
    return points, normals


def _checked_colours(colours: np.ndarray | None, count: int) -> np.ndarray | None:
    """``colours`` as (N, 3) uint8: bytes as given, integers in [0, 255], or floats in [0, 1] (Open3D's).

    Out-of-range values are refused rather than clipped or wrapped, as they mean the caller mixed up the
    two scales.
    """
    if colours is None:
        return None
    colours = np.asarray(colours)
    if colours.shape != (count, 3):
        raise ValueError(f"colours must be ({count}, 3), got {colours.shape}")
    if colours.dtype == np.uint8:
        return colours
    if colours.dtype.kind in "iu":
        if colours.size and (colours.min() < 0 or colours.max() > 255):
            raise ValueError("integer colours must be in [0, 255]")
        return colours.astype(np.uint8)
    if colours.dtype.kind == "f":
        if colours.size and not (np.isfinite(colours).all() and colours.min() >= 0 and colours.max() <= 1):
            raise ValueError("float colours must be in [0, 1]")
        return np.round(colours * 255.0).astype(np.uint8)
    raise ValueError(f"colours must be uint8, integers or floats, got {colours.dtype}")


def write_pcd(path: str | os.PathLike[str], points: np.ndarray, normals: np.ndarray | None = None,
              width: int | None = None, height: int | None = None, binary: bool = True,
              colours: np.ndarray | None = None) -> None:
    """Write a PCD v0.7 file with float32 fields ``x y z`` (and ``normal_x normal_y normal_z``, ``rgb``).

    ``width`` and ``height`` default to an unorganised cloud (N x 1); for an organised one they must
    multiply to N. ASCII output prints 9 significant digits, which reads back as the same float32.
    ``colours`` ((N, 3) uint8, or floats in [0, 1]) are written as ``rgb`` TYPE U SIZE 4, packed
    ``0x00RRGGBB``: PCL and Open3D read a U rgb as they read their own F one, and an integer survives ASCII
    output exactly where a bit-cast float (a denormal) needs care.
    """
    points, normals = _checked(points, normals)
    colours = _checked_colours(colours, len(points))
    count = len(points)
    if width is None and height is None:
        width, height = count, 1
    elif width is None:
        width = count // height if height else 0
    elif height is None:
        height = count // width if width else 0
    if width * height != count:
        raise ValueError(f"width*height = {width}*{height} does not match {count} points")
    table = points if normals is None else np.hstack([points, normals])
    table = table.astype(np.float32)
    fields = "x y z" + (" normal_x normal_y normal_z" if normals is not None else "")
    columns = table.shape[1]
    sizes, types = ["4"] * columns, ["F"] * columns
    packed = None
    if colours is not None:
        fields += " rgb"
        sizes, types, columns = sizes + ["4"], types + ["U"], columns + 1
        rgb = colours.astype(np.uint32)
        packed = ((rgb[:, 0] << 16) | (rgb[:, 1] << 8) | rgb[:, 2])[:, None]
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {fields}\nSIZE {' '.join(sizes)}\nTYPE {' '.join(types)}\n"
        f"COUNT {' '.join(['1'] * columns)}\nWIDTH {width}\nHEIGHT {height}\nVIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {count}\nDATA {'binary' if binary else 'ascii'}\n")
    _write_table(path, header, table, binary, packed)


def _write_table(path: str | os.PathLike[str], header: str, table: np.ndarray, binary: bool,
                 extra: np.ndarray | None = None) -> None:
    """The header, then the float32 rows of ``table`` followed by the integer columns of ``extra`` (the
    colour: (N, 1) uint32 packed for PCD, (N, 3) uint8 for PLY): little-endian binary or ASCII."""
    with open(path, "wb") as out:
        out.write(header.encode("ascii"))
        if extra is None:
            if binary:
                out.write(np.ascontiguousarray(table, dtype="<f4").tobytes())
            else:
                np.savetxt(out, table, fmt="%.9g")
            return
        if binary:
            record = np.dtype([("floats", "<f4", (table.shape[1],)),
                               ("extra", extra.dtype.newbyteorder("<"), (extra.shape[1],))])
            rows = np.empty(len(table), dtype=record)
            rows["floats"], rows["extra"] = table, extra
            out.write(rows.tobytes())
        else:
            # float64 holds both exactly: the float32 values (printed to 9 digits) and the integers (< 2**32).
            both = np.hstack([table.astype(np.float64), extra.astype(np.float64)])
            np.savetxt(out, both, fmt=["%.9g"] * table.shape[1] + ["%d"] * extra.shape[1])


def write_ply(path: str | os.PathLike[str], points: np.ndarray, normals: np.ndarray | None = None,
              binary: bool = True, colours: np.ndarray | None = None) -> None:
    """Write a PLY file with float32 vertex properties ``x y z`` (and ``nx ny nz``), and uchar ``red green
    blue`` when ``colours`` ((N, 3) uint8, or floats in [0, 1]) are given, the names Open3D and MeshLab use."""
    points, normals = _checked(points, normals)
    colours = _checked_colours(colours, len(points))
    table = (points if normals is None else np.hstack([points, normals])).astype(np.float32)
    names = ["x", "y", "z"] + (["nx", "ny", "nz"] if normals is not None else [])
    colour_names = ["red", "green", "blue"] if colours is not None else []
    header = (f"ply\nformat {'binary_little_endian' if binary else 'ascii'} 1.0\ncomment written by qsn3d\n"
              f"element vertex {len(points)}\n" + "".join(f"property float {n}\n" for n in names)
              + "".join(f"property uchar {n}\n" for n in colour_names) + "end_header\n")
    _write_table(path, header, table, binary, colours)
