"""Stanford PLY: ``ascii``, ``binary_little_endian`` and ``binary_big_endian``.

Reading: the header is parsed in Python; elements of fixed-size records are numpy structured
views of the file bytes, list elements whose records all have the same counts (triangle or quad
faces) too (checked after the view is made), and other list elements go through one small
kernel that finds where each record starts.  ASCII bodies are tokenised by the shared kernel.

Mapping: vertex ``x y z`` → positions (float64); ``nx ny nz`` → ``"normal"``; ``red green blue
[alpha]`` (or ``diffuse_*``) → ``"color"``; ``s t`` / ``u v`` / ``texture_u texture_v`` /
``texture_s texture_t`` → ``"uv"``; any other property → an attribute of its own name (lists
with one count for every record become (N, k) arrays).  Face list ``vertex_indices`` (or
``vertex_index``) → faces, face ``texcoord`` → corner ``"uv"``, face ``corner_<name>`` →
corner attribute ``<name>``; ``tristrips`` are decoded into triangles; other elements are
skipped and reported.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ..errors import InvalidMeshError, MeshIOError, ParameterError
from ..mesh import Mesh
from . import _files, _numbers

__all__ = ["read_ply", "write_ply"]

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "i2", "int16": "i2", "ushort": "u2", "uint16": "u2",
    "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}  # fmt: skip
_COUNT_CODES = {"i1": 0, "u1": 1, "i2": 2, "u2": 3, "i4": 4, "u4": 5}
_ENCODINGS = {"ascii": None, "binary_little_endian": "<", "binary_big_endian": ">"}
_UV_NAMES = (("s", "t"), ("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))
_COLOR_NAMES = (("red", "green", "blue", "alpha"), ("diffuse_red", "diffuse_green", "diffuse_blue", "diffuse_alpha"))
_FACE_LISTS = ("vertex_indices", "vertex_index")

Array = NDArray[Any]
#: The keyword arguments of :class:`MeshIOError` that locate record ``r`` (``line=`` or ``offset=``).
Where = Callable[[int], dict[str, int]]


@dataclass
class Property:
    name: str
    dtype: str  # item type code, e.g. "f4"
    count_dtype: str | None = None  # list count type, None for scalars

    @property
    def is_list(self) -> bool:
        return self.count_dtype is not None


@dataclass
class Element:
    name: str
    count: int
    line: int
    properties: list[Property] = field(default_factory=list)


class ListData:
    """A list property of all records: per-record counts and the items, flat or as (N, k) rows."""

    def __init__(self, values: Array | None, counts: NDArray[np.int64] | None, rows: Array | None = None) -> None:
        self._values = values
        self._counts = counts
        self._rows = rows  # (N, k) view when every record has k items

    @property
    def values(self) -> Array:
        if self._values is None:
            self._values = np.ascontiguousarray(self._rows).reshape(-1)  # rows is set when values is not
        return self._values

    @property
    def counts(self) -> NDArray[np.int64]:
        if self._counts is None:  # then rows is set
            self._counts = np.full(len(self._rows), self._rows.shape[1], dtype=np.int64)  # type: ignore[arg-type, union-attr]
        return self._counts

    def uniform(self) -> int | None:
        if self._rows is not None:
            width: int = self._rows.shape[1]
            return width
        counts = self.counts  # set when rows is not
        if len(counts) == 0:
            return 0
        k = int(counts[0])
        return k if np.all(counts == k) else None

    def rows(self) -> Array:
        if self._rows is None:  # callers ask only when uniform() is an int
            self._rows = self.values.reshape(len(self.counts), self.uniform())  # type: ignore[arg-type]
        return self._rows


#: The decoded properties of one element by name: arrays for scalars, :class:`ListData` for lists.
Columns = dict[str, Array | ListData]


# ----------------------------------------------------------------------------------- header


def _parse_header(path: str | os.PathLike[str], buf: NDArray[np.uint8]) -> tuple[str, list[Element], list[str], int]:
    head = buf[: 1 << 16].tobytes()
    if not head.startswith(b"ply"):
        raise MeshIOError(path, "not a PLY file: it does not start with 'ply'", line=1)
    end = head.find(b"end_header")
    if end < 0 and len(buf) > len(head):
        head = buf.tobytes()
        end = head.find(b"end_header")
    if end < 0:
        raise MeshIOError(path, "the PLY header has no 'end_header' line")
    newline = head.find(b"\n", end)
    data_start = len(head) if newline < 0 else newline + 1
    text = head[:end].decode("latin-1")
    encoding: str | None = None
    elements: list[Element] = []
    comments: list[str] = []
    for number, raw in enumerate(text.split("\n")[1:], start=2):
        line = raw.strip()
        if not line:
            continue
        words = line.split()
        keyword = words[0]
        if keyword in ("comment", "obj_info"):
            comments.append(line[len(keyword) :].strip())
        elif keyword == "format":
            if len(words) < 2 or words[1] not in _ENCODINGS:
                raise MeshIOError(
                    path, "expected 'format ascii|binary_little_endian|binary_big_endian 1.0'", line=number
                )
            encoding = words[1]
        elif keyword == "element":
            if len(words) != 3 or not re.fullmatch(r"[0-9]+", words[2], re.ASCII):
                raise MeshIOError(path, "expected 'element <name> <count>'", line=number)
            elements.append(Element(words[1], int(words[2]), number))
        elif keyword == "property":
            if not elements:
                raise MeshIOError(path, "property before any element", line=number)
            if len(words) == 5 and words[1] == "list":
                count_type, item_type = _TYPES.get(words[2]), _TYPES.get(words[3])
                if count_type is None or item_type is None:
                    bad = words[2] if count_type is None else words[3]
                    raise MeshIOError(path, f"unknown property type {bad!r}", line=number)
                if count_type not in _COUNT_CODES:
                    raise MeshIOError(path, f"list count type must be an integer type, got {words[2]!r}", line=number)
                elements[-1].properties.append(Property(words[4], item_type, count_type))
            elif len(words) == 3 and words[1] != "list":
                item_type = _TYPES.get(words[1])
                if item_type is None:
                    raise MeshIOError(path, f"unknown property type {words[1]!r}", line=number)
                elements[-1].properties.append(Property(words[2], item_type))
            else:
                raise MeshIOError(
                    path, "expected 'property <type> <name>' or 'property list <type> <type> <name>'", line=number
                )
        else:
            raise MeshIOError(path, f"unexpected header line {line[:40]!r}", line=number)
    if encoding is None:
        raise MeshIOError(path, "the PLY header has no 'format' line")
    return encoding, elements, comments, data_start


# ----------------------------------------------------------------------------------- binary


@kernel(inner=True)
def _read_uint(buf: NDArray[np.uint8], pos: int, size: int, big: bool) -> int | np.int64:
    value: int | np.int64 = 0
    if big:
        for b in range(size):
            value = (value << 8) | np.int64(buf[pos + b])
    else:
        for b in range(size - 1, -1, -1):
            value = (value << 8) | np.int64(buf[pos + b])
    return value


@kernel
def _scan_records(buf: NDArray[np.uint8], pos: int, n_records: int, kinds: NDArray[np.int64],
                  sizes: NDArray[np.int64], item_sizes: NDArray[np.int64], signed: NDArray[np.bool_], big: bool,
                  starts: NDArray[np.int64], info: NDArray[np.int64]) -> None:
    """Start offset of every record of a binary element with list properties.

    ``kinds[p]`` 0 scalar / 1 list, ``sizes[p]`` scalar or count size, ``item_sizes[p]`` list item
    size, ``signed[p]`` whether the count type is signed.  ``info = [status, offset, value]``:
    status 1 = truncated, 2 = negative count.
    """
    n = len(buf)
    for r in range(n_records):
        starts[r] = pos
        for p in range(len(kinds)):
            size = sizes[p]
            if kinds[p] == 0:
                pos += size
                continue
            if pos + size > n:
                info[0] = 1
                info[1] = pos
                info[2] = r
                return
            count = _read_uint(buf, pos, size, big)
            if signed[p] and count >= (np.int64(1) << (8 * size - 1)):
                count -= np.int64(1) << (8 * size)
            if count < 0:
                info[0] = 2
                info[1] = pos
                info[2] = count
                return
            pos += size + count * item_sizes[p]
        if pos > n:
            info[0] = 1
            info[1] = starts[r]
            info[2] = r
            return
    starts[n_records] = pos


def _gather(buf: NDArray[np.uint8], positions: NDArray[np.int64], dtype: np.dtype[Any]) -> Array:
    """Values of ``dtype`` at byte ``positions`` (vectorised, any alignment)."""
    size = dtype.itemsize
    raw = buf[positions[:, None] + np.arange(size)] if len(positions) else np.zeros((0, size), np.uint8)
    return np.ascontiguousarray(raw).view(dtype).ravel()


def _native(values: Array) -> Array:
    return values.astype(values.dtype.newbyteorder("="), copy=False)


def _list_extent(element: Element, endian: str) -> int:
    """Minimum bytes of one record (lists empty)."""
    return sum(np.dtype(p.count_dtype if p.is_list else p.dtype).itemsize for p in element.properties)


def _read_binary_element(path: str | os.PathLike[str], buf: NDArray[np.uint8], pos: int, element: Element,
                         endian: str) -> tuple[Columns, Callable[[int], int], int]:
    """Decode one binary element at ``pos``: (columns, record_offsets_fn, new pos)."""
    n = element.count
    remaining = len(buf) - pos
    props = element.properties
    if not any(p.is_list for p in props):
        dtype = np.dtype([(f"p{i}", endian + p.dtype) for i, p in enumerate(props)])
        need = n * dtype.itemsize
        if need > remaining:
            raise MeshIOError(
                path,
                f"element {element.name!r} claims {n} records of {dtype.itemsize} bytes ({need} bytes) "
                f"but only {remaining} bytes follow",
                offset=pos,
            )
        records = np.frombuffer(buf, dtype=dtype, count=n, offset=pos) if n else np.zeros(0, dtype)
        columns: Columns = {p.name: _native(records[f"p{i}"]) for i, p in enumerate(props)}
        return columns, (lambda r, pos=pos, size=dtype.itemsize: pos + r * size), pos + need
    minimum = _list_extent(element, endian)
    if n * minimum > remaining:
        raise MeshIOError(
            path,
            f"element {element.name!r} claims {n} records of at least {minimum} bytes "
            f"but only {remaining} bytes follow",
            offset=pos,
        )
    if n == 0:
        columns = {
            p.name: (ListData(np.zeros(0, np.dtype(p.dtype)), np.zeros(0, np.int64)) if p.is_list else np.zeros(0, p.dtype))
            for p in props
        }
        return columns, (lambda r: pos), pos
    # Fast path: every record has the counts of the first one -> one structured view.
    fields: list[tuple[str, str] | tuple[str, str, tuple[int]]]
    first_counts: list[int]
    fields, first_end, first_counts = [], pos, []
    for i, p in enumerate(props):
        if p.is_list:
            size = np.dtype(p.count_dtype).itemsize
            if first_end + size > len(buf):
                break
            k = int(np.frombuffer(buf, endian + p.count_dtype, 1, first_end)[0])  # type: ignore[operator]  # a list: count_dtype is set
            if k < 0 or first_end + size + k * np.dtype(p.dtype).itemsize > len(buf):
                break
            first_counts.append(k)
            fields.append((f"c{i}", endian + p.count_dtype))  # type: ignore[operator]  # as above
            fields.append((f"p{i}", endian + p.dtype, (k,)))
            first_end += size + k * np.dtype(p.dtype).itemsize
        else:
            fields.append((f"p{i}", endian + p.dtype))
            first_end += np.dtype(p.dtype).itemsize
    else:
        dtype = np.dtype(fields)
        need = n * dtype.itemsize
        if need <= remaining:
            records = np.frombuffer(buf, dtype=dtype, count=n, offset=pos)
            uniform = all(
                np.all(records[f"c{i}"] == k)
                for i, k in zip([i for i, p in enumerate(props) if p.is_list], first_counts)
            )
            if uniform:
                columns = {}
                for i, p in enumerate(props):
                    if p.is_list:
                        columns[p.name] = ListData(None, None, rows=_native(records[f"p{i}"]))
                    else:
                        columns[p.name] = _native(records[f"p{i}"])
                return columns, (lambda r, pos=pos, size=dtype.itemsize: pos + r * size), pos + need
    # General path: find the record starts, then gather each property.
    kinds = np.array([1 if p.is_list else 0 for p in props], dtype=np.int64)
    sizes = np.array([np.dtype(p.count_dtype if p.is_list else p.dtype).itemsize for p in props], dtype=np.int64)
    item_sizes = np.array([np.dtype(p.dtype).itemsize for p in props], dtype=np.int64)
    signed = np.array([p.is_list and np.dtype(p.count_dtype).kind == "i" for p in props], dtype=np.bool_)
    starts = np.empty(n + 1, dtype=np.int64)
    info = np.zeros(3, dtype=np.int64)
    _scan_records(buf, int(pos), int(n), kinds, sizes, item_sizes, signed, endian == ">", starts, info)
    if info[0] == 1:
        raise MeshIOError(
            path, f"file ends inside record {int(info[2])} of element {element.name!r} ({n} records declared)",
            offset=int(info[1]),
        )
    if info[0] == 2:
        raise MeshIOError(path, f"negative list length {int(info[2])} in element {element.name!r}", offset=int(info[1]))
    cursor = starts[:-1].copy()
    columns = {}
    for p in props:
        if p.is_list:
            counts = _gather(buf, cursor, np.dtype(endian + p.count_dtype)).astype(np.int64)  # type: ignore[operator]  # a list
            cursor += np.dtype(p.count_dtype).itemsize
            item = np.dtype(endian + p.dtype)
            total = int(counts.sum())
            first = np.repeat(cursor, counts)
            within = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
            values = _native(_gather(buf, first + within * item.itemsize, item))
            columns[p.name] = ListData(values, counts)
            cursor += counts * item.itemsize
        else:
            dtype = np.dtype(endian + p.dtype)
            columns[p.name] = _native(_gather(buf, cursor, dtype))
            cursor += dtype.itemsize
    return columns, (lambda r, starts=starts: int(starts[r])), int(starts[-1])


# ----------------------------------------------------------------------------------- ascii


def _typed(path: str | os.PathLike[str], values: NDArray[np.float64], code: str, where: Where) -> Array:
    dtype = np.dtype(code)
    if dtype.kind == "f":
        return values.astype(dtype)
    bad = values != np.floor(values)
    info = np.iinfo(dtype)
    bad |= (values < info.min) | (values > info.max)
    if bad.any():
        r = int(np.flatnonzero(bad)[0])
        raise MeshIOError(path, f"value {values[r]!r} is not a valid {code} integer", **where(r))
    return values.astype(dtype)


def _read_ascii_elements(path: str | os.PathLike[str], buf: NDArray[np.uint8], start: int,
                         elements: list[Element]) -> list[tuple[Columns, Where]]:
    total_lines = sum(e.count for e in elements)
    minimum = sum(e.count * max(1, 2 * len(e.properties) - 1) for e in elements)
    if minimum > len(buf) - start + 1:
        raise MeshIOError(
            path,
            f"the header declares {total_lines} records but only {len(buf) - start} bytes follow",
            offset=start,
        )
    info = np.zeros(6, dtype=np.int64)
    dummy_f = np.zeros(0)
    dummy_i = np.zeros(0, dtype=np.int64)
    dummy_fb = np.zeros((0, 2), dtype=np.int64)
    _numbers.tokenize_lines(buf, int(start), int(total_lines), -1, False, dummy_f, dummy_i, dummy_i, dummy_fb, info)
    lines, count = int(info[0]), int(info[1])
    values = np.empty(count)
    line_first = np.empty(lines + 1, dtype=np.int64)
    line_offset = np.empty(lines, dtype=np.int64)
    fallbacks = np.zeros((64, 2), dtype=np.int64)
    while True:
        info[:] = 0
        _numbers.tokenize_lines(
            buf, int(start), int(total_lines), -1, True, values, line_first, line_offset, fallbacks, info
        )
        if info[4]:
            _numbers.raise_tokenizer_error(path, buf, info)
        if info[3] <= len(fallbacks):
            break
        fallbacks = np.zeros((int(info[3]), 2), dtype=np.int64)
    if info[3]:
        _numbers.apply_fallbacks(buf, fallbacks[: int(info[3])], values, path)
    if lines < total_lines:
        raise MeshIOError(
            path, f"the file ends after {lines} records but the header declares {total_lines}", line=_files.line_of(buf, max(len(buf) - 1, 0))
        )
    decoded: list[tuple[Columns, Where]] = []
    l0 = 0
    for element in elements:
        n = element.count
        rec_start = line_first[l0 : l0 + n]
        rec_end = line_first[l0 + 1 : l0 + n + 1]
        offsets = line_offset[l0 : l0 + n]

        def where(r: int, offsets: NDArray[np.int64] = offsets) -> dict[str, int]:
            return {"line": _files.line_of(buf, int(offsets[r]))}

        cursor = rec_start.copy()
        columns: Columns = {}
        for p in element.properties:
            short = cursor >= rec_end
            if short.any():
                r = int(np.flatnonzero(short)[0])
                raise MeshIOError(path, f"{element.name} record {r} has too few numbers (property {p.name!r} missing)", **where(r))
            if p.is_list:
                counts = _typed(path, values[cursor], p.count_dtype, where).astype(np.int64)  # type: ignore[arg-type]  # a list
                over = cursor + 1 + counts > rec_end
                if over.any() or (counts < 0).any():
                    r = int(np.flatnonzero(over | (counts < 0))[0])
                    raise MeshIOError(
                        path, f"{element.name} record {r}: list {p.name!r} claims {int(counts[r])} items but the line has fewer", **where(r)
                    )
                total = int(counts.sum())
                first = np.repeat(cursor + 1, counts)
                within = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(counts) - counts, counts)
                items = values[first + within]
                record_of = np.repeat(np.arange(n), counts)
                columns[p.name] = ListData(_typed(path, items, p.dtype, lambda j: where(int(record_of[j]))), counts)
                cursor = cursor + 1 + counts
            else:
                columns[p.name] = _typed(path, values[cursor], p.dtype, where)
                cursor = cursor + 1
        extra = cursor != rec_end
        if extra.any():
            r = int(np.flatnonzero(extra)[0])
            raise MeshIOError(
                path,
                f"{element.name} record {r} has {int(rec_end[r] - rec_start[r])} numbers, expected {int(cursor[r] - rec_start[r])}",
                **where(r),
            )
        decoded.append((columns, where))
        l0 += n
    return decoded


# ----------------------------------------------------------------------------------- mesh


def _decode_strips(strips: ListData) -> tuple[NDArray[np.int64], int]:
    """Triangles of PLY triangle strips (-1 restarts a strip, so does every record)."""
    values = strips.values.astype(np.int64)
    if len(values) == 0:
        return np.zeros((0, 3), dtype=np.int64), 0
    n = len(values)
    restart = values < 0
    record_start = np.zeros(n, dtype=bool)
    record_start[(np.cumsum(strips.counts) - strips.counts)[strips.counts > 0]] = True
    # start of the current run of each position: after a -1, or a record start
    run_begin = np.where(restart, np.arange(n) + 1, np.where(record_start, np.arange(n), 0))
    run_begin = np.maximum.accumulate(run_begin)
    j = np.arange(n - 2)
    ok = (run_begin[j + 2] <= j) & ~restart[j] & ~restart[j + 1] & ~restart[j + 2]
    j = j[ok]
    odd = ((j - run_begin[j + 2]) % 2).astype(bool)
    a, b, c = values[j], values[j + 1], values[j + 2]
    tris = np.stack([np.where(odd, b, a), np.where(odd, a, b), c], axis=1)
    good = (tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])
    return tris[good], int((~good).sum())


def _group(columns: Columns, used: set[str], candidates: Iterable[Sequence[str]]) -> Array | None:
    """Stack the first complete group of scalar properties (e.g. red green blue [alpha])."""
    for names in candidates:
        required = names[:3] if len(names) >= 3 else names
        if not all(name in columns and not isinstance(columns[name], ListData) for name in required):
            continue
        chosen = list(required) + [
            name for name in names[len(required) :] if name in columns and not isinstance(columns[name], ListData)
        ]
        used.update(chosen)
        arrays: list[Array] = [columns[name] for name in chosen]  # type: ignore[misc]  # scalar properties (checked above)
        dtype = np.result_type(*arrays)
        return np.stack([a.astype(dtype) for a in arrays], axis=1)
    return None


def _other_attributes(columns: Columns, used: set[str], n: int, report_skips: list[str],
                      element: str) -> dict[str, Array]:
    attributes: dict[str, Array] = {}
    for name, data in columns.items():
        if name in used:
            continue
        if isinstance(data, ListData):
            k = data.uniform()
            if k is None:
                report_skips.append(f"{element} list property {name!r} (lengths differ between records)")
                continue
            attributes[name] = data.rows()
        else:
            attributes[name] = data
    return attributes


def read_ply(path: str | os.PathLike[str], buf: NDArray[np.uint8] | None = None) -> tuple[Mesh, dict[str, Any]]:
    """Read a PLY file: ``(Mesh, report)``."""
    if buf is None:
        buf = _files.read_file(path)
    encoding, elements, comments, data_start = _parse_header(path, buf)
    endian = _ENCODINGS[encoding]
    end: int | None
    decoded: list[tuple[Columns, Where]]
    if endian is None:
        decoded = _read_ascii_elements(path, buf, data_start, elements)
        end = None
    else:
        decoded = []
        pos = data_start
        for element in elements:
            columns, locate, pos = _read_binary_element(path, buf, pos, element, endian)

            def by_offset(r: int, locate: Callable[[int], int] = locate) -> dict[str, int]:
                return {"offset": locate(r)}

            decoded.append((columns, by_offset))
        end = pos
    report: dict[str, Any] = {
        "format": "ply",
        "binary": endian is not None,
        "encoding": encoding,
        "elements": {e.name: e.count for e in elements},
    }
    if comments:
        report["comments"] = comments
    if end is not None and end < len(buf):
        report["trailing_bytes"] = len(buf) - end
    by_name: dict[str, tuple[Element, Columns, Where]] = {}
    where: Where | None  # a face element's locator; None for decoded triangle strips (below)
    skipped: dict[str, int] = {}
    for element, (columns, where) in zip(elements, decoded):
        if element.name in ("vertex", "face", "tristrips") and element.name not in by_name:
            by_name[element.name] = (element, columns, where)
        else:
            skipped[element.name] = element.count
    if skipped:
        report["skipped_elements"] = skipped
    dropped: list[str] = []
    if "vertex" not in by_name:
        raise MeshIOError(path, "the PLY file has no 'vertex' element")
    v_element, v_columns, _ = by_name["vertex"]
    missing = [c for c in "xyz" if c not in v_columns or isinstance(v_columns[c], ListData)]
    if missing:
        raise MeshIOError(path, f"element 'vertex' lacks propert{'y' if len(missing) == 1 else 'ies'} {', '.join(missing)}", line=v_element.line)
    n_vertices = v_element.count
    vertices = _stack_view([v_columns[c] for c in "xyz"])  # type: ignore[misc]  # scalar properties (checked above)
    used = {"x", "y", "z"}
    vertex_attributes: dict[str, Array] = {}
    normal = _group(v_columns, used, (("nx", "ny", "nz"),))
    if normal is not None:
        vertex_attributes["normal"] = normal
    color = _group(v_columns, used, _COLOR_NAMES)
    if color is not None:
        vertex_attributes["color"] = color
    uv = _group(v_columns, used, _UV_NAMES)
    if uv is not None:
        vertex_attributes["uv"] = uv
    for name, values in _other_attributes(v_columns, used, n_vertices, dropped, "vertex").items():
        vertex_attributes.setdefault(name, values)

    face_lists: list[tuple[ListData, Where | None]] = []  # (vertex lists, locate) of face and strip elements
    face_attributes: dict[str, Array] = {}
    corner_attributes: dict[str, Array] = {}
    if "face" in by_name:
        f_element, f_columns, f_where = by_name["face"]
        list_name = next((name for name in _FACE_LISTS if isinstance(f_columns.get(name), ListData)), None)
        if list_name is None:
            raise MeshIOError(path, "element 'face' has no list property 'vertex_indices'", line=f_element.line)
        faces: ListData = f_columns[list_name]  # type: ignore[assignment]  # a ListData (found above)
        face_lists.append((faces, f_where))
        used = {list_name}
        texcoord = f_columns.get("texcoord")
        if isinstance(texcoord, ListData):
            used.add("texcoord")
            if np.array_equal(texcoord.counts, 2 * faces.counts):
                corner_attributes["uv"] = texcoord.values.reshape(-1, 2)
            else:
                dropped.append("face 'texcoord' (not two numbers per corner)")
        for name, data in f_columns.items():
            if name.startswith("corner_") and isinstance(data, ListData):
                used.add(name)
                total = int(faces.counts.sum())
                k = len(data.values) // total if total else 0
                if k and np.array_equal(data.counts, k * faces.counts):
                    corner_attributes[name[len("corner_") :]] = data.values.reshape(total, k)
                else:
                    dropped.append(f"face {name!r} (not the same number of values per corner)")
        color = _group(f_columns, used, _COLOR_NAMES)
        if color is not None:
            face_attributes["color"] = color
        normal = _group(f_columns, used, (("nx", "ny", "nz"),))
        if normal is not None:
            face_attributes["normal"] = normal
        for name, values in _other_attributes(f_columns, used, f_element.count, dropped, "face").items():
            face_attributes.setdefault(name, values)
    if "tristrips" in by_name:
        s_element, s_columns, s_where = by_name["tristrips"]
        strips: ListData | None = next((s_columns[name] for name in _FACE_LISTS if isinstance(s_columns.get(name), ListData)), None)  # type: ignore[assignment]  # a ListData
        if strips is None:
            raise MeshIOError(path, "element 'tristrips' has no list property 'vertex_indices'", line=s_element.line)
        values = strips.values.astype(np.int64)
        bad = (values < -1) | (values >= n_vertices)
        if bad.any():
            j = int(np.flatnonzero(bad)[0])
            record = int(np.searchsorted(np.cumsum(strips.counts), j, side="right"))
            raise MeshIOError(
                path,
                f"triangle strip refers to vertex {int(values[j])} but only {n_vertices} vertices are defined",
                **s_where(record),
            )
        tris, degenerate = _decode_strips(strips)
        report["strip_triangles"] = len(tris)
        report["skipped_degenerate_strip_triangles"] = degenerate
        if face_attributes or corner_attributes:
            dropped.append("face attributes (the file also has triangle strips)")
            face_attributes, corner_attributes = {}, {}
        face_lists.append((ListData(None, None, rows=tris), None))
    if dropped:
        report["dropped"] = dropped
    faces_arg: Array | None
    offsets_arg: Array | None
    if len(face_lists) == 1 and face_lists[0][0].uniform() is not None and face_lists[0][0].uniform() >= 3:  # type: ignore[operator]  # not None: the same call just before
        faces_arg, offsets_arg = face_lists[0][0].rows(), None  # dense: Mesh makes the one copy
    elif face_lists:
        counts: NDArray[np.int64] = np.concatenate([lists.counts for lists, _ in face_lists])
        offsets_arg = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets_arg[1:])
        faces_arg = np.concatenate([lists.values.astype(np.int64, copy=False) for lists, _ in face_lists])
    else:
        faces_arg, offsets_arg = None, None
    n_faces = 0 if faces_arg is None else (len(faces_arg) if offsets_arg is None else len(offsets_arg) - 1)
    report["vertices"] = n_vertices
    report["faces"] = n_faces
    try:
        mesh = Mesh(
            vertices,
            faces_arg,
            face_offsets=offsets_arg,
            vertex_attributes=vertex_attributes,
            face_attributes=face_attributes,
            corner_attributes=corner_attributes,
            allow_degenerate_faces=True,
        )
    except InvalidMeshError as error:
        for lists, where in face_lists:
            if where is not None:
                _diagnose_faces(path, lists, n_vertices, where)
        raise MeshIOError(path, f"the file does not describe a valid mesh: {error}") from None
    return mesh, report


def _stack_view(columns: list[Array]) -> Array:
    """(N, 3) array of three columns: a strided view when they sit side by side in one record."""
    first = columns[0]
    n = len(first)
    if (
        n > 1
        and all(c.dtype == first.dtype and c.strides == first.strides and c.ndim == 1 for c in columns)
        and all(
            c.__array_interface__["data"][0] - first.__array_interface__["data"][0] == i * first.itemsize
            for i, c in enumerate(columns)
        )
    ):
        base = first
        while isinstance(base.base, np.ndarray):
            base = base.base
        return np.lib.stride_tricks.as_strided(first, shape=(n, len(columns)), strides=(first.strides[0], first.itemsize), writeable=False)
    return np.stack([c.astype(np.float64) for c in columns], axis=1)


def _diagnose_faces(path: str | os.PathLike[str], lists: ListData, n_vertices: int, where: Where) -> None:
    """Raise a located MeshIOError for the first bad face of ``lists`` (if there is one)."""
    counts = lists.counts
    short = counts < 3
    if short.any():
        face = int(np.flatnonzero(short)[0])
        raise MeshIOError(path, f"face {face} has {int(counts[face])} vertices; a face needs at least 3", **where(face))
    indices = lists.values.astype(np.int64)
    bad = (indices < 0) | (indices >= n_vertices)
    if bad.any():
        corner = int(np.flatnonzero(bad)[0])
        face = int(np.searchsorted(np.cumsum(counts), corner, side="right"))
        raise MeshIOError(
            path,
            f"face {face} refers to vertex {int(indices[corner])} but only {n_vertices} vertices are defined",
            **where(face),
        )


# ----------------------------------------------------------------------------------- writing

_GROUPS: dict[str, dict[int, tuple[str, ...]]] = {
    "normal": {3: ("nx", "ny", "nz")},
    "color": {3: ("red", "green", "blue"), 4: ("red", "green", "blue", "alpha")},
}
#: A property to write: (name, dtype, values (n,) or (n, k), whether it is a list).
_Column = tuple[str, np.dtype[Any], Array, bool]
#: A corner attribute to write as a face list: (property name, dtype, (corners, k) values).
_CornerList = tuple[str, np.dtype[Any], Array]
#: One field of binary records: (dtype, values (n,) or (n, k), per-record counts of a ragged list or None).
_Part = tuple[np.dtype[Any], Array, NDArray[np.int64] | None]
_PLY_NAMES = {"i1": "char", "u1": "uchar", "i2": "short", "u2": "ushort", "i4": "int", "u4": "uint", "f4": "float", "f8": "double"}


def _ply_dtype(path: str | os.PathLike[str], name: str, values: Array) -> np.dtype[Any]:
    """The PLY-representable dtype for an attribute (ints narrowed when they fit)."""
    dtype = values.dtype
    if dtype.kind == "b":
        return np.dtype("u1")
    if dtype.kind == "f":
        return np.dtype("f8") if dtype.itemsize > 4 else np.dtype("f4")
    if dtype.kind in "iu":
        code = dtype.kind + str(dtype.itemsize)
        if code in _PLY_NAMES:
            return np.dtype(code)
        for candidate in ("i4", "u4"):
            limits = np.iinfo(candidate)
            if values.size == 0 or (values.min() >= limits.min and values.max() <= limits.max):
                return np.dtype(candidate)
        raise MeshIOError(path, f"attribute {name!r} has values outside the 32-bit range; PLY has no 64-bit integers")
    raise MeshIOError(path, f"attribute {name!r} has dtype {dtype}, which PLY cannot store")


def _check_name(path: str | os.PathLike[str], name: str) -> None:
    if not name or any(c.isspace() for c in name):
        raise MeshIOError(path, f"attribute name {name!r} cannot be a PLY property name (no spaces allowed)")


def _columns_for(path: str | os.PathLike[str], attributes: Mapping[str, Array], n: int,
                 names: Mapping[str, Mapping[int, tuple[str, ...]]]) -> list[_Column]:
    """[(property name, dtype, values (n,) or (n, k) -> list)] for an element's attributes."""
    columns: list[_Column] = []
    for name, values in attributes.items():
        values = np.asarray(values)
        dtype = _ply_dtype(path, name, values)
        values = values.astype(dtype)
        if name in names and values.ndim == 2 and values.shape[1] in names[name]:
            for i in range(values.shape[1]):
                columns.append((names[name][values.shape[1]][i], dtype, values[:, i], False))
            continue
        _check_name(path, name)
        if values.ndim == 1:
            columns.append((name, dtype, values, False))
        else:
            flat = values.reshape(n, -1)
            if flat.shape[1] > 255:
                raise MeshIOError(path, f"attribute {name!r} has {flat.shape[1]} values per element; at most 255")
            columns.append((name, dtype, flat, True))
    return columns


def _pack_records(n: int, parts: list[_Part], endian: Literal["<", ">"]) -> NDArray[np.uint8] | bytes:
    """Binary records from parts ``(dtype, values (n,) | (n, k), counts or None)``."""
    if all(counts is None for _, _, counts in parts):
        fields: list[tuple[str, str, tuple[int, ...]]] = []
        for i, (dtype, values, _) in enumerate(parts):
            shape = () if values.ndim == 1 else (values.shape[1],)
            fields.append((f"p{i}", endian + dtype.str[1:], shape))
        records = np.empty(n, dtype=np.dtype(fields))
        for i, (_, values, _) in enumerate(parts):
            records[f"p{i}"] = values
        return records.view(np.uint8) if n else b""
    # ragged: scatter each part's bytes at per-record positions
    sizes = np.zeros(n, dtype=np.int64)
    blobs: list[tuple[NDArray[np.uint8], NDArray[np.int64]]] = []
    for dtype, values, counts in parts:
        raw = np.ascontiguousarray(values.astype(dtype.newbyteorder(endian))).view(np.uint8)
        if counts is None:
            per = np.full(n, dtype.itemsize * (1 if values.ndim == 1 else values.shape[1]), dtype=np.int64)
        else:
            per = counts * dtype.itemsize
        blobs.append((raw.ravel(), per))
        sizes += per
    starts = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(sizes, out=starts[1:])
    out = np.empty(int(starts[-1]), dtype=np.uint8)
    cursor = starts[:-1].copy()
    for raw, per in blobs:
        total = int(per.sum())
        within = np.arange(total, dtype=np.int64) - np.repeat(np.cumsum(per) - per, per)
        out[np.repeat(cursor, per) + within] = raw
        cursor += per
    return out


def write_ply(mesh: Mesh, path: str | os.PathLike[str], *, binary: bool = True, byteorder: str = "little") -> None:
    """Write ``mesh`` as PLY (binary little endian by default; ``binary=False`` for ASCII,
    ``byteorder="big"`` for big endian).  Positions are doubles; attributes become properties."""
    if byteorder not in ("little", "big"):
        raise ParameterError("byteorder must be 'little' or 'big'")
    endian: Literal["<", ">"] = "<" if byteorder == "little" else ">"
    encoding = ("binary_little_endian" if endian == "<" else "binary_big_endian") if binary else "ascii"
    n_v, n_f = mesh.n_vertices, mesh.n_faces
    v_columns: list[_Column] = [("x", np.dtype("f8"), mesh.vertices[:, 0], False), ("y", np.dtype("f8"), mesh.vertices[:, 1], False),
                 ("z", np.dtype("f8"), mesh.vertices[:, 2], False)]  # fmt: skip
    v_columns += _columns_for(path, dict(mesh.vertex_attributes), n_v, {**_GROUPS, "uv": {2: ("s", "t")}})
    degrees = mesh.face_degrees.astype(np.int64)
    max_degree = int(degrees.max(initial=0))
    count_type = np.dtype("u1") if max_degree <= 255 else np.dtype("i4")
    f_columns = _columns_for(path, dict(mesh.face_attributes), n_f, _GROUPS)
    corner_lists: list[_CornerList] = []
    for name, values in mesh.corner_attributes.items():
        values = np.asarray(values)
        dtype = _ply_dtype(path, name, values)
        flat = _files.as_rows(values.astype(dtype), mesh.n_corners)
        prop = "texcoord" if name == "uv" and flat.shape[1] == 2 else f"corner_{name}"
        _check_name(path, prop)
        if int(flat.shape[1] * max_degree) > 255 and count_type.itemsize == 1:
            raise MeshIOError(path, f"corner attribute {name!r} has too many values per face for a PLY list")
        corner_lists.append((prop, dtype, flat))
    header = ["ply", f"format {encoding} 1.0", "comment written by meshforge", f"element vertex {n_v}"]
    for name, dtype, values, is_list in v_columns:
        header.append(f"property list uchar {_PLY_NAMES[dtype.str[1:]]} {name}" if is_list else f"property {_PLY_NAMES[dtype.str[1:]]} {name}")
    if n_f or not n_v:
        header.append(f"element face {n_f}")
        header.append(f"property list {_PLY_NAMES[count_type.str[1:]]} int vertex_indices")
        for prop, dtype, _ in corner_lists:
            header.append(f"property list {_PLY_NAMES[count_type.str[1:]]} {_PLY_NAMES[dtype.str[1:]]} {prop}")
        for name, dtype, values, is_list in f_columns:
            header.append(f"property list uchar {_PLY_NAMES[dtype.str[1:]]} {name}" if is_list else f"property {_PLY_NAMES[dtype.str[1:]]} {name}")
    header.append("end_header")
    header_bytes = ("\n".join(header) + "\n").encode("ascii")
    with _files.atomic_write(path) as handle:
        handle.write(header_bytes)
        if binary:
            parts: list[_Part] = []
            for _, dtype, values, is_list in v_columns:
                if is_list:
                    parts.append((np.dtype("u1"), np.full(n_v, values.shape[1], dtype=np.uint8), None))
                parts.append((dtype, values, None))
            handle.write(_pack_records(n_v, parts, endian))  # type: ignore[arg-type, unused-ignore]  # ndarray.__buffer__: Python >= 3.12 stubs
            if n_f or not n_v:
                parts = []
                uniform = mesh.uniform_degree
                index_values = mesh.faces if uniform is not None else mesh.face_indices
                parts.append((count_type, degrees.astype(count_type), None))
                parts.append((np.dtype("i4"), index_values, None if uniform is not None else degrees))
                for _, dtype, flat in corner_lists:
                    k = flat.shape[1]
                    parts.append((count_type, (degrees * k).astype(count_type), None))
                    if uniform is not None:
                        parts.append((dtype, flat.reshape(n_f, uniform * k), None))
                    else:
                        parts.append((dtype, flat.ravel(), degrees * k))
                for _, dtype, values, is_list in f_columns:
                    if is_list:
                        parts.append((np.dtype("u1"), np.full(n_f, values.shape[1], dtype=np.uint8), None))
                    parts.append((dtype, values, None))
                handle.write(_pack_records(n_f, parts, endian))  # type: ignore[arg-type, unused-ignore]  # as above
        else:
            matrix: list[Array] = []
            for _, dtype, values, is_list in v_columns:
                if is_list:
                    matrix.append(np.full((n_v, 1), values.shape[1], dtype=np.float64))
                matrix.append(values.reshape(n_v, -1).astype(np.float64))
            handle.write(_numbers.float_rows_bytes(b"", np.hstack(matrix) if matrix else np.zeros((n_v, 0))))
            if n_f or not n_v:
                tail_columns: list[Array] = []
                for _, dtype, values, is_list in f_columns:
                    if is_list:
                        tail_columns.append(np.full((n_f, 1), values.shape[1], dtype=np.float64))
                    tail_columns.append(values.reshape(n_f, -1).astype(np.float64))
                tail = np.hstack(tail_columns) if tail_columns else None
                if not corner_lists:
                    handle.write(_numbers.index_rows_bytes(b"", mesh.face_indices, mesh.face_offsets, count_first=True, tail=tail))
                else:
                    handle.write(_ascii_faces_with_corners(mesh, corner_lists, tail))


def _ascii_faces_with_corners(mesh: Mesh, corner_lists: list[_CornerList], tail: Array | None) -> bytes:
    """ASCII face records with corner lists (exact ``repr`` text; not the fast path)."""
    lines = []
    offsets = mesh.face_offsets
    for f in range(mesh.n_faces):
        a, b = int(offsets[f]), int(offsets[f + 1])
        parts = [str(b - a)] + [str(int(i)) for i in mesh.face_indices[a:b]]
        for _, dtype, flat in corner_lists:
            values = flat[a:b].ravel()
            parts.append(str(len(values)))
            parts += [str(int(v)) if dtype.kind in "iu" else repr(float(v)) for v in values]
        if tail is not None:
            parts += [repr(float(v)) for v in tail[f]]
        lines.append(" ".join(parts) + "\n")
    return "".join(lines).encode("ascii")
