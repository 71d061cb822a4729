"""A strict PLY reader (ascii, binary little- and big-endian): every declared element is
counted, so a truncated or miscounted file is reported, not silently read in part.

Open3D's reader accepts a truncated file with a library warning and returns the part it
read; this one parses the header itself, reads the data with numpy and compares what is
there with what the header declares. Polygons are fan-triangulated.
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from scenesit.errors import InputError
from scenesit.reconstruct.types import Scan

_log = logging.getLogger(__name__)

_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
          "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
          "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}
_FORMATS = {"ascii": "", "binary_little_endian": "<", "binary_big_endian": ">"}
_MAX_HEADER_LINES = 2000
_MAX_COUNT = 10**10  # elements; more is a corrupt header
_SLACK_BYTES = 64  # trailing bytes after the last element tolerated silently (padding, newlines)


@dataclass(frozen=True)
class _Property:
    name: str
    dtype: str  # numpy type code without byte order, e.g. 'f4'
    count_dtype: str | None = None  # list properties: the type of the per-item count


@dataclass(frozen=True)
class _Element:
    name: str
    count: int
    properties: tuple[_Property, ...]

    @property
    def fixed(self) -> bool:
        return all(p.count_dtype is None for p in self.properties)


@dataclass(frozen=True)
class PlyHeader:
    """A parsed PLY header.

    Attributes:
        format: 'ascii', 'binary_little_endian' or 'binary_big_endian'.
        elements: the declared elements in file order (name, count, properties).
        data_offset: byte offset of the first data byte.
    """

    format: str
    elements: tuple[_Element, ...]
    data_offset: int

    def count(self, name: str) -> int:
        """Declared number of ``name`` elements (0 when absent)."""
        return next((e.count for e in self.elements if e.name == name), 0)


def read_header(path: Path, data: bytes) -> PlyHeader:
    """Parse the header of a PLY file held in ``data``.

    Raises:
        InputError: no magic line, no end_header, an unknown format or type, a bad count.
    """
    if not data.startswith(b"ply"):
        raise InputError(f"{path}: not a PLY file (no 'ply' magic line)")
    end = data.find(b"end_header")
    if end < 0:
        raise InputError(f"{path}: the PLY header has no end_header line (truncated or not a PLY file)")
    eol = data.find(b"\n", end)
    offset = len(data) if eol < 0 else eol + 1
    lines = data[:end].decode("latin-1").splitlines()[1:]
    if len(lines) > _MAX_HEADER_LINES:
        raise InputError(f"{path}: the PLY header has {len(lines)} lines: corrupt")
    fmt, elements, props = None, [], None
    for number, line in enumerate(lines, start=2):
        words = line.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        bad = f"{path}: PLY header line {number} {line.strip()[:60]!r}"
        if words[0] == "format":
            if len(words) < 2 or words[1] not in _FORMATS:
                raise InputError(f"{bad}: unknown format (ascii, binary_little_endian, binary_big_endian)")
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit() or int(words[2]) > _MAX_COUNT:
                raise InputError(f"{bad}: expected 'element NAME COUNT' with a count of 0 to {_MAX_COUNT}")
            if props is not None:
                elements.append(props)
            props = _Element(words[1], int(words[2]), ())
        elif words[0] == "property":
            if props is None:
                raise InputError(f"{bad}: a property before any element")
            props = _Element(props.name, props.count, props.properties + (_parse_property(words, bad),))
        else:
            raise InputError(f"{bad}: not a PLY header keyword")
    if props is not None:
        elements.append(props)
    if fmt is None:
        raise InputError(f"{path}: the PLY header has no format line")
    return PlyHeader(format=fmt, elements=tuple(elements), data_offset=offset)


def _parse_property(words: list[str], bad: str) -> _Property:
    if len(words) == 3 and words[1] in _TYPES:
        return _Property(words[2], _TYPES[words[1]])
    if len(words) == 5 and words[1] == "list" and words[2] in _TYPES and words[3] in _TYPES:
        return _Property(words[4], _TYPES[words[3]], count_dtype=_TYPES[words[2]])
    raise InputError(f"{bad}: expected 'property TYPE NAME' or 'property list TYPE TYPE NAME' "
                     f"with TYPE one of {' '.join(sorted(set(_TYPES)))}")


def read_ply(path: Path, *, allow_partial: bool = False) -> Scan:
    """Read a PLY point cloud or mesh: x y z, colours (red green blue) and normals (nx ny nz)
    of the vertex element, triangles (fan-triangulated polygons) of the face element.

    Args:
        path: the file.
        allow_partial: a truncated file (fewer elements than declared) gives a warning and
            what was read, instead of an error.

    Returns:
        The scan in the file's frame and units; ``faces`` set when it has any.

    Raises:
        InputError: a malformed header, no vertex element or x y z, non-numeric data, or
            (without ``allow_partial``) a file holding fewer or more elements than declared.
    """
    data = path.read_bytes()
    header = read_header(path, data)
    if not any(e.name == "vertex" for e in header.elements):
        raise InputError(f"{path}: the PLY header declares no vertex element")
    reader = _AsciiData(path, data, header.data_offset) if header.format == "ascii" \
        else _BinaryData(path, data, header.data_offset, _FORMATS[header.format])
    arrays: dict[str, dict[str, np.ndarray]] = {}
    short = None
    for element in header.elements:
        if short is not None:  # everything after a truncated element is missing
            arrays[element.name] = {}
            continue
        arrays[element.name], n = reader.read(element)
        if n < element.count:
            what = "points (vertices)" if element.name == "vertex" else f"{element.name} elements"
            short = f"read {n} of {element.count} {what} the header declares"
            if element.name != "vertex":
                short += f" (all {header.count('vertex')} vertices)"
    if short is None and reader.trailing() > _SLACK_BYTES:
        short = (f"{reader.trailing()} bytes follow the {header.count('vertex')} vertices the header declares "
                 f"(a wrong count in the header?)")
    if short is not None:
        if not allow_partial:
            raise InputError(f"{path}: truncated or miscounted PLY: {short}; --allow-partial reads what is there")
        _log.warning("%s: truncated or miscounted PLY: %s; using what was read", path, short)
    return _to_scan(path, arrays.get("vertex", {}), arrays.get("face", {}))


class _BinaryData:
    """Element-by-element reads of a binary PLY body."""

    def __init__(self, path: Path, data: bytes, offset: int, order: str) -> None:
        self.path, self.data, self.pos, self.order = path, data, offset, order

    def trailing(self) -> int:
        return max(0, len(self.data) - self.pos)

    def read(self, element: _Element) -> tuple[dict[str, np.ndarray], int]:
        """({property: array}, number of complete items read)."""
        if element.fixed:
            dtype = np.dtype([(p.name, self.order + p.dtype) for p in element.properties])
            n = min(element.count, max(0, len(self.data) - self.pos) // max(dtype.itemsize, 1))
            rec = np.frombuffer(self.data, dtype, count=n, offset=self.pos) if n else np.zeros(0, dtype)
            self.pos += element.count * dtype.itemsize
            return {name: rec[name] for name in dtype.names or ()}, n
        return self._read_lists(element)

    def _read_lists(self, element: _Element) -> tuple[dict[str, np.ndarray], int]:
        """Elements with list properties: one vectorised read when every list has the length of
        the first (triangles), else item by item."""
        uniform = self._uniform_dtype(element)
        if uniform is not None:
            dtype, names = uniform
            n = min(element.count, max(0, len(self.data) - self.pos) // dtype.itemsize)
            rec = np.frombuffer(self.data, dtype, count=n, offset=self.pos)
            if all((rec[f"{p}__n"] == rec[f"{p}__n"][0]).all() for p in names) if n else True:
                self.pos += n * dtype.itemsize if n < element.count else element.count * dtype.itemsize
                return {p.name: (rec[p.name] if p.count_dtype is None or p.name not in names
                                 else rec[p.name].reshape(n, -1)) for p in element.properties}, n
        out: dict[str, list] = {p.name: [] for p in element.properties}
        for i in range(element.count):
            for p in element.properties:
                size = 1
                if p.count_dtype:
                    item = self._take(p.count_dtype, 1)
                    if item is None:
                        return {k: _ragged(v) for k, v in out.items()}, i
                    size = int(item[0])
                    if not 0 <= size <= 1_000_000:
                        raise InputError(f"{self.path}: PLY {element.name} {i} has a list of {size} items: corrupt")
                value = self._take(p.dtype, size)
                if value is None:
                    return {k: _ragged(v) for k, v in out.items()}, i
                out[p.name].append(value if p.count_dtype else value[0])
        return {k: _ragged(v) for k, v in out.items()}, element.count

    def _uniform_dtype(self, element: _Element):
        fields, names, pos = [], [], self.pos
        for p in element.properties:
            if p.count_dtype is None:
                fields.append((p.name, self.order + p.dtype))
                pos += np.dtype(p.dtype).itemsize
                continue
            size = np.dtype(p.count_dtype).itemsize
            if pos + size > len(self.data):
                return None
            k = int(np.frombuffer(self.data, self.order + p.count_dtype, count=1, offset=pos)[0])
            if k <= 0 or k > 64:
                return None
            fields += [(f"{p.name}__n", self.order + p.count_dtype), (p.name, self.order + p.dtype, (k,))]
            names.append(p.name)
            pos += size + k * np.dtype(p.dtype).itemsize
        return np.dtype(fields), names

    def _take(self, code: str, n: int) -> np.ndarray | None:
        dtype = np.dtype(self.order + code)
        if self.pos + n * dtype.itemsize > len(self.data):
            self.pos = len(self.data)
            return None
        out = np.frombuffer(self.data, dtype, count=n, offset=self.pos)
        self.pos += n * dtype.itemsize
        return out


class _AsciiData:
    """Element-by-element reads of an ascii PLY body: one element per line."""

    def __init__(self, path: Path, data: bytes, offset: int) -> None:
        self.path = path
        self.lines = [line for line in data[offset:].split(b"\n") if line.strip()]
        self.ends_with_newline = data[offset:].rstrip(b" \t\r").endswith(b"\n")
        self.pos = 0

    def trailing(self) -> int:
        return sum(len(line) + 1 for line in self.lines[self.pos:])

    def read(self, element: _Element) -> tuple[dict[str, np.ndarray], int]:
        start = self.pos
        rows = [line.split() for line in self.lines[start:start + element.count]]
        self.pos += element.count
        n = len(rows)
        if element.fixed:
            width = len(element.properties)
            n = next((i for i, r in enumerate(rows) if len(r) != width), n)
            if n < len(rows) and not self._last(start + n):  # a bad line inside the data, not its cut end
                raise InputError(f"{self.path}: PLY {element.name} {n} (data line {start + n + 1}) has "
                                 f"{len(rows[n])} values, expected {width}")
            table = self._numbers(rows[:n], element.name).reshape(n, width)
            return {p.name: table[:, j] for j, p in enumerate(element.properties)}, n
        out: dict[str, list] = {p.name: [] for p in element.properties}
        for i, row in enumerate(rows):
            values, k = self._numbers([row], element.name), 0
            for p in element.properties:
                size = 1 if p.count_dtype is None else int(values[k]) if k < len(values) else -1
                k += 0 if p.count_dtype is None else 1
                if size < 0 or k + size > len(values):
                    if self._last(start + i):  # the last line cut short: truncation
                        return {key: _ragged(v) for key, v in out.items()}, i
                    raise InputError(f"{self.path}: PLY {element.name} {i} (data line {start + i + 1}) "
                                     f"has too few values")
                out[p.name].append(values[k:k + size] if p.count_dtype else values[k])
                k += size
        return {key: _ragged(v) for key, v in out.items()}, n

    def _last(self, line: int) -> bool:
        """Whether data line ``line`` is the file's last one and has no newline: a cut end."""
        return line == len(self.lines) - 1 and not self.ends_with_newline

    def _numbers(self, rows: list[list[bytes]], name: str) -> np.ndarray:
        try:
            return np.array([v for row in rows for v in row], dtype=np.float64)
        except ValueError as exc:
            raise InputError(f"{self.path}: PLY {name} data is not numeric ({exc})") from None


def _ragged(values: list) -> np.ndarray:
    if values and isinstance(values[0], np.ndarray):
        return np.array(values, dtype=object) if len({len(v) for v in values}) > 1 else np.array(values)
    return np.asarray(values)


def _to_scan(path: Path, vertex: dict[str, np.ndarray], face: dict[str, np.ndarray]) -> Scan:
    if not {"x", "y", "z"} <= set(vertex):
        raise InputError(f"{path}: the PLY vertex element has no x y z properties")
    points = np.stack([vertex[k].astype(np.float64) for k in "xyz"], axis=1)
    colors = next((np.stack([vertex[k] for k in keys], axis=1) for keys in
                   (("red", "green", "blue"), ("r", "g", "b"), ("diffuse_red", "diffuse_green", "diffuse_blue"))
                   if set(keys) <= set(vertex)), None)
    if colors is not None:
        kind = colors.dtype
        colors = colors.astype(np.float64)
        if kind.kind in "iu":
            colors = colors / float(np.iinfo(kind).max)
    normals = np.stack([vertex[k].astype(np.float64) for k in ("nx", "ny", "nz")], axis=1) \
        if {"nx", "ny", "nz"} <= set(vertex) else None
    lists = next((face[k] for k in ("vertex_indices", "vertex_index") if k in face), None)
    faces = None if lists is None or len(lists) == 0 else _triangulate(lists)
    return Scan(points=points, colors=colors, normals=normals, faces=faces)


def _triangulate(lists: np.ndarray) -> np.ndarray:
    """(m, 3) int64 triangles from polygons: (f, k) int array, or an object array of index lists."""
    if lists.dtype != object:
        polys = lists.astype(np.int64).reshape(len(lists), -1)
        k = polys.shape[1]
        if k < 3:
            return np.zeros((0, 3), np.int64)
        return np.concatenate([polys[:, [0, j, j + 1]] for j in range(1, k - 1)]).reshape(-1, 3)
    tris = [[int(p[0]), int(p[j]), int(p[j + 1])] for p in lists for j in range(1, len(p) - 1)]
    return np.asarray(tris, dtype=np.int64).reshape(-1, 3)
