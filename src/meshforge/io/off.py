"""Object File Format (Geomview OFF): ``OFF``, ``COFF``, ``NOFF``, ``CNOFF``, ``STOFF`` and combinations.

Header: the keyword ``[ST][C][N]OFF`` (may be missing), then ``vertices faces [edges]`` on the same
line or a later one; ``#`` starts a comment anywhere.  Vertex lines hold ``x y z [nx ny nz]
[r g b [a]] [s t]``; face lines ``n i_1 … i_n [r g b [a]]``.  Colours written as integers 0..255
load as ``uint8``, others as ``float64``.
"""

from __future__ import annotations

import os
import re
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import MeshIOError
from ..mesh import Mesh
from . import _files, _numbers

__all__ = ["read_off", "write_off"]

_INTEGER = re.compile(r"^[+-]?[0-9]+$", re.ASCII)
_KEYWORD = re.compile(r"^((?:ST|C|N|4|n)*)OFF(?![A-Za-z0-9_])", re.ASCII)


def _header(path: str | os.PathLike[str], buf: NDArray[np.uint8]) -> tuple[str, list[int], int, int]:
    """(keyword prefix, [counts], body byte offset, keyword line number)."""
    text = buf[: 1 << 14].tobytes()
    pos = 0
    keyword: str | None = None
    counts: list[int] = []
    line_number = 0
    keyword_line = 1
    while pos < len(text) and len(counts) < 2:
        end = text.find(b"\n", pos)
        end = len(text) if end < 0 else end
        raw = text[pos:end].split(b"#", 1)[0].decode("latin-1")
        line_number += 1
        pos = end + 1
        words = raw.split()
        if not words:
            continue
        if keyword is None and not counts:
            match = _KEYWORD.match(words[0])
            if match:
                keyword = match.group(1)
                keyword_line = line_number
                if "4" in keyword or "n" in keyword:
                    raise MeshIOError(path, f"{words[0]}: only 3-D OFF is supported", line=line_number)
                rest = words[1:]
                if rest and rest[0].upper() == "BINARY":
                    raise MeshIOError(path, "binary OFF is not supported; convert it to ASCII OFF or PLY", line=line_number)
                words = rest
                if not words:
                    continue
            elif not _INTEGER.match(words[0]):
                raise MeshIOError(path, f"not an OFF file: expected 'OFF' or the counts, found {words[0][:30]!r}", line=line_number)
            else:
                keyword = ""
        for word in words:
            if len(counts) >= 3:
                break
            if not _INTEGER.match(word) or word.startswith("-"):
                raise MeshIOError(path, f"expected the vertex and face counts, found {word[:30]!r}", line=line_number)
            counts.append(int(word))
        if len(counts) >= 2:
            # the body starts on the line after the counts
            return keyword or "", counts, min(pos, len(buf)), keyword_line
    raise MeshIOError(path, "the OFF header has no vertex and face counts", line=line_number or 1)


def _colors(values: NDArray[np.float64]) -> NDArray[np.uint8] | NDArray[np.float64]:
    """uint8 when the colours are integers 0..255 (and not all within 0..1), else float64."""
    if values.size and np.all(values == np.round(values)) and values.min() >= 0 and values.max() <= 255 and values.max() > 1:
        return values.astype(np.uint8)
    return values.astype(np.float64)


def read_off(path: str | os.PathLike[str],
             buf: NDArray[np.uint8] | None = None) -> tuple[Mesh, dict[str, Any]]:
    """Read an OFF file: ``(Mesh, report)``."""
    if buf is None:
        buf = _files.read_file(path)
    prefix, counts, body, keyword_line = _header(path, buf)
    nv, nf = counts[0], counts[1]
    has_st, has_c, has_n = "ST" in prefix, "C" in prefix, "N" in prefix
    remaining = len(buf) - body
    need = 2 * (nv + nf) - 1  # one line per element, at least a digit and a newline each
    if need > remaining:
        raise MeshIOError(
            path,
            f"the header declares {nv} vertices and {nf} faces, which need at least {need} bytes, "
            f"but only {remaining} bytes follow",
            line=keyword_line,
        )
    info = np.zeros(6, dtype=np.int64)
    empty_f = np.zeros(0)
    empty_i = np.zeros(0, dtype=np.int64)
    empty_fb = np.zeros((0, 2), dtype=np.int64)
    lines_wanted = int(nv + nf)
    _numbers.tokenize_lines(buf, int(body), lines_wanted, 35, False, empty_f, empty_i, empty_i, empty_fb, info)
    lines, count = int(info[0]), int(info[1])
    if lines < nv + nf:
        got_v, got_f = min(lines, nv), max(0, lines - nv)
        raise MeshIOError(
            path,
            f"the file ends after {got_v} vertices and {got_f} faces but the header declares {nv} and {nf}",
            line=_files.line_of(buf, max(len(buf) - 1, 0)),
        )
    values = np.empty(count)
    line_first = np.empty(lines + 1, dtype=np.int64)
    line_offset = np.empty(lines, dtype=np.int64)
    fallbacks = np.zeros((64, 2), dtype=np.int64)
    while True:
        info[:] = 0
        _numbers.tokenize_lines(buf, int(body), lines_wanted, 35, True, values, line_first, line_offset, fallbacks, info)
        if info[4]:
            _numbers.raise_tokenizer_error(path, buf, info)
        if info[3] <= len(fallbacks):
            break
        fallbacks = np.zeros((int(info[3]), 2), dtype=np.int64)
    if info[3]:
        _numbers.apply_fallbacks(buf, fallbacks[: int(info[3])], values, path)

    def line(k: int) -> int:
        return _files.line_of(buf, int(line_offset[k]))

    report = {"format": "off", "binary": False, "header": prefix + "OFF", "vertices": nv, "faces": nf}
    if len(counts) > 2:
        report["edges_declared"] = counts[2]
    dropped = []
    # ---- vertices
    v_first = line_first[:nv]
    v_count = line_first[1 : nv + 1] - v_first
    fixed = 3 + 3 * has_n + 2 * has_st
    min_count = fixed + (3 if has_c else 0)
    short = np.flatnonzero(v_count < min_count)
    if len(short):
        k = int(short[0])
        wanted = "x y z" + (" nx ny nz" if has_n else "") + (" r g b" if has_c else "") + (" s t" if has_st else "")
        raise MeshIOError(path, f"vertex {k} has {int(v_count[k])} numbers; {prefix}OFF vertices need {wanted}", line=line(k))
    vertices = values[v_first[:, None] + np.arange(3)] if nv else np.zeros((0, 3))
    vertex_attributes = {}
    column = 3
    if has_n:
        vertex_attributes["normal"] = values[v_first[:, None] + np.arange(3, 6)]
        column = 6
    if has_c:
        n_color = int((v_count - fixed).min()) if nv else 3
        n_color = min(n_color, 4)
        vertex_attributes["color"] = _colors(values[v_first[:, None] + column + np.arange(n_color)]) if nv else np.zeros((0, 3))
    if has_st:
        vertex_attributes["uv"] = values[v_first[:, None] + (v_count - 2)[:, None] + np.arange(2)] if nv else np.zeros((0, 2))
    if nv and not has_c and (v_count > fixed).any():
        report["ignored_vertex_values"] = int((v_count - fixed).sum())
    # ---- faces
    f_first = line_first[nv : nv + nf]
    f_count = line_first[nv + 1 : nv + nf + 1] - f_first
    degree_values = values[f_first]
    with np.errstate(invalid="ignore"):
        degrees = degree_values.astype(np.int64)
    bad = (degree_values != degrees) | (degrees < 3) | (degrees > f_count - 1)
    if bad.any():
        f = int(np.flatnonzero(bad)[0])
        d = degree_values[f]
        if d != int(d):
            message = f"face {f} starts with {d!r}; expected its number of vertices"
        elif d < 3:
            message = f"face {f} has {int(d)} vertices; a face needs at least 3"
        else:
            message = f"face {f} claims {int(d)} vertices but its line has only {int(f_count[f]) - 1} indices"
        raise MeshIOError(path, message, line=line(nv + f))
    offsets = np.zeros(nf + 1, dtype=np.int64)
    np.cumsum(degrees, out=offsets[1:])
    total = int(offsets[-1])
    within = np.arange(total, dtype=np.int64) - np.repeat(offsets[:-1], degrees)
    raw = values[np.repeat(f_first + 1, degrees) + within]
    with np.errstate(invalid="ignore"):
        indices = raw.astype(np.int64)
    bad = (raw != indices) | (indices < 0) | (indices >= nv)
    if bad.any():
        corner = int(np.flatnonzero(bad)[0])
        f = int(np.searchsorted(offsets, corner, side="right") - 1)
        if raw[corner] != indices[corner]:
            message = f"face {f} has vertex index {raw[corner]!r}; indices must be integers"
        else:
            message = f"face {f} refers to vertex {int(indices[corner])} but only {nv} vertices are defined (indices start at 0)"
        raise MeshIOError(path, message, line=line(nv + f))
    face_attributes = {}
    extra = f_count - 1 - degrees
    if nf and extra.max() > 0:
        k = int(extra.min())
        if k >= 3:
            k = min(k, 4)
            face_attributes["color"] = _colors(values[(f_first + 1 + degrees)[:, None] + np.arange(k)])
        else:
            kinds = "colour-map indices" if np.all((extra == 0) | (extra == 1)) else "face colours"
            dropped.append(f"{kinds} ({int((extra > 0).sum())} of {nf} faces have them)")
    if dropped:
        report["dropped"] = dropped
    if lines_wanted and int(info[2]) < len(buf):
        tail = buf[int(info[2]) :]
        if np.any((tail != 32) & (tail != 10) & (tail != 13) & (tail != 9)):
            report["trailing_data"] = True
    mesh = _files.make_mesh(
        path,
        vertices,
        indices.astype(np.int32),
        face_offsets=offsets.astype(np.int32),
        vertex_attributes=vertex_attributes,
        face_attributes=face_attributes,
    )
    return mesh, report


def write_off(mesh: Mesh, path: str | os.PathLike[str]) -> None:
    """Write ``mesh`` as OFF; ``"normal"``, ``"color"`` and ``"uv"`` vertex attributes give
    ``NOFF`` / ``COFF`` / ``STOFF`` (combined as ``STCNOFF``), a ``"color"`` face attribute
    goes after each face's indices.  Other attributes have no place in OFF."""
    columns = [mesh.vertices]
    prefix = ""
    attrs = mesh.vertex_attributes
    if "normal" in attrs and _files.as_rows(np.asarray(attrs["normal"]), mesh.n_vertices).shape[1] == 3:
        columns.append(np.asarray(attrs["normal"], dtype=np.float64).reshape(mesh.n_vertices, 3))
        prefix = "N" + prefix
    if "color" in attrs:
        color = _files.as_rows(np.asarray(attrs["color"]), mesh.n_vertices)
        if color.shape[1] in (3, 4):
            columns.append(color.astype(np.float64))
            prefix = "C" + prefix
    if "uv" in attrs and _files.as_rows(np.asarray(attrs["uv"]), mesh.n_vertices).shape[1] == 2:
        columns.append(np.asarray(attrs["uv"], dtype=np.float64).reshape(mesh.n_vertices, 2))
        prefix = "ST" + prefix
    tail = None
    if "color" in mesh.face_attributes:
        color = _files.as_rows(np.asarray(mesh.face_attributes["color"]), mesh.n_faces)
        if color.shape[1] in (3, 4):
            tail = color.astype(np.float64)
    header = f"{prefix}OFF\n{mesh.n_vertices} {mesh.n_faces} 0\n".encode("ascii")
    rows = np.hstack(columns) if len(columns) > 1 else mesh.vertices
    with _files.atomic_write(path) as handle:
        handle.write(header)
        handle.write(_numbers.float_rows_bytes(b"", rows))
        handle.write(_numbers.index_rows_bytes(b"", mesh.face_indices, mesh.face_offsets, count_first=True, tail=tail))
