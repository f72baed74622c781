"""Wavefront OBJ: ``v`` (with optional ``w`` or ``r g b``), ``vt``, ``vn`` and ``f`` of any degree.

Reading is one numba kernel run twice over the file's bytes (count, then fill).  Face corners
may be ``v``, ``v/vt``, ``v//vn`` or ``v/vt/vn``, with 1-based or negative (relative) indices.
Other statements (``o``, ``g``, ``s``, ``l``, ``usemtl``, ``mtllib`` …) are skipped and counted
in the report.  Texture coordinates and normals become vertex attributes ``"uv"`` / ``"normal"``
when every vertex always uses the same ``vt`` (``vn``) index, otherwise corner attributes.
"""

from __future__ import annotations

import os
from typing import Any, NoReturn

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ..errors import MeshIOError
from ..mesh import Mesh
from . import _files, _numbers
from ._numbers import FALLBACK, OK, OUT_OF_RANGE, parse_float, parse_int

__all__ = ["read_obj", "write_obj"]

# info slots
_NV, _NVT, _NVN, _NF, _NC, _NCOLOR, _NIGNORED, _NCVT, _NCVN, _NFALLBACK = range(10)
_ERR, _ERR_AT, _ERR_A, _ERR_B, _ERR_C = range(10, 15)
_INFO_SIZE = 16

(
    _E_NUMBER,
    _E_RANGE,
    _E_V_COUNT,
    _E_VT_COUNT,
    _E_VN_COUNT,
    _E_CORNER,
    _E_DEGREE,
    _E_INDEX,
    _E_ZERO,
    _E_RELATIVE,
    _E_INTERNAL,
) = range(1, 12)

_KNOWN_STATEMENTS = {
    "l", "p", "o", "g", "s", "usemtl", "mtllib", "vp", "cstype", "deg", "bmat", "step", "curv",
    "curv2", "surf", "parm", "trim", "hole", "scrv", "sp", "end", "con", "mg", "lod", "usemap",
    "maplib", "bevel", "c_interp", "d_interp", "shadow_obj", "trace_obj", "ctech", "stech",
    "call", "csh", "vc",
}  # fmt: skip


@kernel(inner=True)
def _eol(c: int) -> bool:
    return c == 10 or c == 13


@kernel(inner=True)
def _blank(c: int) -> bool:
    return c == 32 or c == 9 or c == 11 or c == 12


@kernel(inner=True)
def _skip_blanks(buf: NDArray[np.uint8], i: int, n: int) -> int:
    """Skip spaces, tabs and backslash line continuations."""
    while i < n:
        c = buf[i]
        if c == 32 or c == 9 or c == 11 or c == 12:
            i += 1
        elif c == 92 and i + 1 < n and (buf[i + 1] == 10 or buf[i + 1] == 13):
            i += 2
            if buf[i - 1] == 13 and i < n and buf[i] == 10:
                i += 1
        else:
            break
    return i


@kernel(inner=True)
def _resolve(index: int, defined: int, total: int, kind: int, at: int, info: NDArray[np.int64]) -> int:
    """0-based index of a 1-based/negative OBJ reference; -1 (and the error in info) if invalid."""
    if index > 0:
        if index > total:
            info[_ERR] = _E_INDEX
            info[_ERR_AT] = at
            info[_ERR_A] = index
            info[_ERR_B] = total
            info[_ERR_C] = kind
            return -1
        return index - 1
    if index < 0:
        r = defined + index
        if r < 0:
            info[_ERR] = _E_RELATIVE
            info[_ERR_AT] = at
            info[_ERR_A] = index
            info[_ERR_B] = defined
            info[_ERR_C] = kind
            return -1
        return r
    info[_ERR] = _E_ZERO
    info[_ERR_AT] = at
    info[_ERR_C] = kind
    return -1


@kernel
def _obj_scan(buf: NDArray[np.uint8], fill: bool, totals: NDArray[np.int64], v_out: NDArray[np.float64],
              color_out: NDArray[np.float64], vt_out: NDArray[np.float64], vn_out: NDArray[np.float64],
              fv: NDArray[np.int32], fvt: NDArray[np.int32], fvn: NDArray[np.int32], face_offsets: NDArray[np.int32],
              ignored: NDArray[np.int64], fallbacks: NDArray[np.int64], info: NDArray[np.int64]) -> None:
    """Count (``fill`` false) or fill the OBJ arrays; see the slot names above for ``info``."""
    n = len(buf)
    i = 0
    # Run-time zeros and kinds (int(...): numba types it as a plain int64, where a literal 0 or kind
    # reaching _resolve would compile it once more, for each literal).
    nv = int(0)
    nvt = int(0)
    nvn = int(0)
    nf = 0
    nc = 0
    n_color = 0
    n_ignored = 0
    n_cvt = 0
    n_cvn = 0
    n_fallback = 0
    keep_color = color_out.shape[0] > 0
    keep_vt = len(fvt) > 0
    keep_vn = len(fvn) > 0
    if fill:
        face_offsets[0] = 0
    while i < n:
        c = buf[i]
        if c == 32 or c == 9 or c == 10 or c == 13 or c == 11 or c == 12:
            i += 1
            continue
        if c == 35:  # comment
            while i < n and not _eol(buf[i]):
                i += 1
            continue
        line_start = i
        end = i
        while end < n and not (_blank(buf[end]) or _eol(buf[end])):
            end += 1
        length = end - i
        kind = -1
        if c == 118:  # v
            if length == 1:
                kind = 0
            elif length == 2 and buf[i + 1] == 116:
                kind = 1
            elif length == 2 and buf[i + 1] == 110:
                kind = 2
        elif c == 102 and length == 1:  # f
            kind = 3
        if fill and (
            (kind < 0 and n_ignored >= len(ignored))
            or (kind == 0 and nv >= v_out.shape[0])
            or (kind == 1 and nvt >= vt_out.shape[0])
            or (kind == 2 and nvn >= vn_out.shape[0])
            or (kind == 3 and nf + 1 >= len(face_offsets))
        ):
            info[_ERR] = _E_INTERNAL  # the passes disagree: never write past the arrays
            info[_ERR_AT] = line_start
            return
        if kind < 0:
            if fill:
                ignored[n_ignored] = line_start
            n_ignored += 1
            while i < n and not _eol(buf[i]):
                i += 1
            continue
        i = end
        if kind <= 2:
            k = 0
            while True:
                i = _skip_blanks(buf, i, n)
                if i >= n or _eol(buf[i]) or buf[i] == 35:
                    break
                if fill:
                    value, end, status = parse_float(buf, i, n)
                    if (status == OK or status == FALLBACK) and end < n:
                        d = buf[end]
                        if not (_blank(d) or _eol(d) or d == 35 or d == 92):
                            status = 1
                    if status == FALLBACK:
                        target = -1
                        index: int | np.int64 = 0
                        if kind == 0 and k < 3:
                            target = 0
                            index = nv * 3 + k
                        elif kind == 0 and k < 6 and keep_color:
                            target = 1
                            index = nv * 3 + k - 3
                        elif kind == 1 and k < 2:
                            target = 2
                            index = nvt * 2 + k
                        elif kind == 2 and k < 3:
                            target = 3
                            index = nvn * 3 + k
                        if target >= 0:
                            if n_fallback < fallbacks.shape[0]:
                                fallbacks[n_fallback, 0] = i
                                fallbacks[n_fallback, 1] = index
                                fallbacks[n_fallback, 2] = target
                            n_fallback += 1
                        value = 0.0
                    elif status != OK:
                        info[_ERR] = _E_RANGE if status == OUT_OF_RANGE else _E_NUMBER
                        info[_ERR_AT] = i
                        return
                    if kind == 0:
                        if k < 3:
                            v_out[nv, k] = value
                        elif k < 6 and keep_color:
                            color_out[nv, k - 3] = value
                    elif kind == 1:
                        if k < 2:
                            vt_out[nvt, k] = value
                    elif k < 3:
                        vn_out[nvn, k] = value
                    i = end
                else:
                    while i < n and not (_blank(buf[i]) or _eol(buf[i]) or buf[i] == 35):
                        i += 1
                k += 1
            if kind == 0:
                if k < 3:
                    info[_ERR] = _E_V_COUNT
                    info[_ERR_AT] = line_start
                    info[_ERR_A] = k
                    return
                if k == 6:
                    n_color += 1
                nv += 1
            elif kind == 1:
                if k < 1:
                    info[_ERR] = _E_VT_COUNT
                    info[_ERR_AT] = line_start
                    info[_ERR_A] = k
                    return
                if fill and k == 1:
                    vt_out[nvt, 1] = 0.0
                nvt += 1
            else:
                if k < 3:
                    info[_ERR] = _E_VN_COUNT
                    info[_ERR_AT] = line_start
                    info[_ERR_A] = k
                    return
                nvn += 1
            continue
        # a face
        corners = 0
        while True:
            i = _skip_blanks(buf, i, n)
            if i >= n or _eol(buf[i]) or buf[i] == 35:
                break
            at = i
            vi, i, ok = parse_int(buf, i, n)
            has_t = False
            has_n = False
            ti = 0
            ni = 0
            if ok and i < n and buf[i] == 47:
                i += 1
                if i < n and buf[i] == 47:
                    i += 1
                    ni, i, ok = parse_int(buf, i, n)
                    has_n = True
                else:
                    ti, i, ok = parse_int(buf, i, n)
                    has_t = True
                    if ok and i < n and buf[i] == 47:
                        i += 1
                        ni, i, ok = parse_int(buf, i, n)
                        has_n = True
            if ok and i < n and not (_blank(buf[i]) or _eol(buf[i]) or buf[i] == 35 or buf[i] == 92):
                ok = False
            if not ok:
                info[_ERR] = _E_CORNER
                info[_ERR_AT] = at
                return
            if fill:
                if nc + corners >= len(fv):
                    info[_ERR] = _E_INTERNAL
                    info[_ERR_AT] = at
                    return
                r = _resolve(vi, nv, totals[0], int(0), at, info)
                if r < 0:
                    return
                fv[nc + corners] = r
                if keep_vt:
                    if has_t:
                        r = _resolve(ti, nvt, totals[1], int(1), at, info)
                        if r < 0:
                            return
                        fvt[nc + corners] = r
                    else:
                        fvt[nc + corners] = -1
                if keep_vn:
                    if has_n:
                        r = _resolve(ni, nvn, totals[2], int(2), at, info)
                        if r < 0:
                            return
                        fvn[nc + corners] = r
                    else:
                        fvn[nc + corners] = -1
            if has_t:
                n_cvt += 1
            if has_n:
                n_cvn += 1
            corners += 1
        if corners < 3:
            info[_ERR] = _E_DEGREE
            info[_ERR_AT] = line_start
            info[_ERR_A] = corners
            return
        nc += corners
        nf += 1
        if fill:
            face_offsets[nf] = nc
    info[_NV] = nv
    info[_NVT] = nvt
    info[_NVN] = nvn
    info[_NF] = nf
    info[_NC] = nc
    info[_NCOLOR] = n_color
    info[_NIGNORED] = n_ignored
    info[_NCVT] = n_cvt
    info[_NCVN] = n_cvn
    info[_NFALLBACK] = n_fallback


_KIND_NAMES = ("vertex", "texture coordinate", "normal")
_KIND_PLURAL = ("vertices", "texture coordinates", "normals")


def _raise(path: str | os.PathLike[str], buf: NDArray[np.uint8], info: NDArray[np.int64]) -> NoReturn:
    code, at = int(info[_ERR]), int(info[_ERR_AT])
    a, b, kind = int(info[_ERR_A]), int(info[_ERR_B]), int(info[_ERR_C])
    token = _files.token_at(buf, at)
    if code == _E_NUMBER:
        message = f"expected a number, found {token}"
    elif code == _E_RANGE:
        message = f"number {token} is out of the range of a double"
    elif code == _E_V_COUNT:
        message = f"vertex has {a} coordinates; 'v' needs x y z"
    elif code == _E_VT_COUNT:
        message = "texture coordinate has no values; 'vt' needs u [v]"
    elif code == _E_VN_COUNT:
        message = f"normal has {a} components; 'vn' needs x y z"
    elif code == _E_CORNER:
        message = f"expected a face corner like 7, 7/2, 7//3 or 7/2/3, found {token}"
    elif code == _E_DEGREE:
        message = f"face has {a} vertices; a face needs at least 3"
    elif code == _E_INDEX:
        message = (
            f"face refers to {_KIND_NAMES[kind]} {a} but only {b} {_KIND_PLURAL[kind]} are defined"
        )
    elif code == _E_ZERO:
        message = f"face refers to {_KIND_NAMES[kind]} 0; OBJ indices start at 1 (or count back from -1)"
    elif code == _E_RELATIVE:
        message = (
            f"face refers to {_KIND_NAMES[kind]} {a} (relative) but only {b} {_KIND_PLURAL[kind]} "
            "are defined before this line"
        )
    else:  # pragma: no cover
        message = f"internal error: cannot parse (kernel status {code}); please report it"
    raise MeshIOError(path, message, line=_files.line_of(buf, at))


def _keywords(buf: NDArray[np.uint8], offsets: NDArray[np.int64]) -> dict[str, int]:
    """Count the first words of the lines starting at ``offsets`` (vectorised)."""
    if len(offsets) == 0:
        return {}
    width = 16
    index = np.minimum(offsets[:, None] + np.arange(width), len(buf) - 1)
    chunk = buf[index]
    chunk[offsets[:, None] + np.arange(width) >= len(buf)] = 0
    stop = np.isin(chunk, np.array([0, 9, 10, 11, 12, 13, 32], dtype=np.uint8))
    chunk[np.cumsum(stop, axis=1) > 0] = 0
    words, counts = np.unique(np.ascontiguousarray(chunk).view(f"S{width}").ravel(), return_counts=True)
    result: dict[str, int] = {}
    for word, count in zip(words, counts):
        key = word.decode("latin-1")
        result[key] = result.get(key, 0) + int(count)
    return dict(sorted(result.items(), key=lambda kv: -kv[1]))


def _per_vertex(indices: NDArray[np.int32], attribute_indices: NDArray[np.int32], values: NDArray[np.float64],
                n_vertices: int) -> NDArray[np.float64] | None:
    """Vertex attribute when each vertex always uses one attribute row, else ``None``."""
    if len(values) == n_vertices and np.array_equal(indices, attribute_indices):
        return values.copy()
    first = np.full(n_vertices, -1, dtype=np.int64)
    first[indices] = attribute_indices
    if not np.array_equal(first[indices], attribute_indices):
        return None
    result = np.zeros((n_vertices, values.shape[1]), dtype=values.dtype)
    used = first >= 0
    result[used] = values[first[used]]
    return result


def read_obj(path: str | os.PathLike[str],
             buf: NDArray[np.uint8] | None = None) -> tuple[Mesh, dict[str, Any]]:
    """Read an OBJ file: ``(Mesh, report)``."""
    if buf is None:
        buf = _files.read_file(path)
    info = np.zeros(_INFO_SIZE, dtype=np.int64)
    f8 = np.zeros((0, 3))
    f8_2 = np.zeros((0, 2))
    i4 = np.zeros(0, dtype=np.int32)
    i8 = np.zeros(0, dtype=np.int64)
    no_fallbacks = np.zeros((0, 3), dtype=np.int64)
    totals = np.zeros(3, dtype=np.int64)
    _obj_scan(buf, False, totals, f8, f8, f8_2, f8, i4, i4, i4, i4, i8, no_fallbacks, info)
    if info[_ERR]:
        _raise(path, buf, info)
    nv, nvt, nvn, nf, nc = (int(x) for x in info[[_NV, _NVT, _NVN, _NF, _NC]])
    n_color, n_ignored, n_cvt, n_cvn = (int(x) for x in info[[_NCOLOR, _NIGNORED, _NCVT, _NCVN]])
    if nc > np.iinfo(np.int32).max or nv > np.iinfo(np.int32).max:
        raise MeshIOError(path, f"{nv} vertices / {nc} face corners exceed meshforge's int32 index limit")
    keep_color = nv > 0 and n_color == nv
    vertices = np.empty((nv, 3))
    colors = np.empty((nv if keep_color else 0, 3))
    uvs = np.empty((nvt, 2))
    normals = np.empty((nvn, 3))
    fv = np.empty(nc, dtype=np.int32)
    fvt = np.empty(nc if n_cvt else 0, dtype=np.int32)
    fvn = np.empty(nc if n_cvn else 0, dtype=np.int32)
    offsets = np.empty(nf + 1, dtype=np.int32)
    ignored = np.empty(n_ignored, dtype=np.int64)
    totals[:] = (nv, nvt, nvn)
    fallbacks = np.zeros((64, 3), dtype=np.int64)
    while True:
        info[:] = 0
        _obj_scan(buf, True, totals, vertices, colors, uvs, normals, fv, fvt, fvn, offsets, ignored, fallbacks, info)
        if info[_ERR]:
            _raise(path, buf, info)
        if info[_NFALLBACK] <= len(fallbacks):
            break
        fallbacks = np.zeros((int(info[_NFALLBACK]), 3), dtype=np.int64)
    n_fallback = int(info[_NFALLBACK])
    if n_fallback:
        targets = [vertices.reshape(-1), colors.reshape(-1), uvs.reshape(-1), normals.reshape(-1)]
        _numbers.apply_fallbacks(buf, fallbacks[:n_fallback], targets, path)

    kinds = _keywords(buf, ignored)
    report: dict[str, Any] = {
        "format": "obj",
        "binary": False,
        "vertices": nv,
        "faces": nf,
        "ignored_lines": n_ignored,
        "ignored_line_kinds": kinds,
    }
    unknown = [k for k in kinds if k not in _KNOWN_STATEMENTS]
    if unknown:
        report["unknown_line_kinds"] = unknown
        if nv == 0 and nf == 0:
            first = int(ignored[0])
            raise MeshIOError(
                path,
                f"not an OBJ file: no 'v' or 'f' statements, and it starts with {_files.token_at(buf, first)}",
                line=_files.line_of(buf, first),
            )
    vertex_attributes: dict[str, NDArray[Any]] = {}
    corner_attributes: dict[str, NDArray[Any]] = {}
    if keep_color:
        vertex_attributes["color"] = colors
    elif n_color:
        report["dropped"] = report.get("dropped", []) + [f"vertex colours ({n_color} of {nv} vertices have r g b)"]
    for name, count, values, refs in (("uv", n_cvt, uvs, fvt), ("normal", n_cvn, normals, fvn)):
        if count == 0:
            continue
        if count < nc:
            report["dropped"] = report.get("dropped", []) + [f"{name} ({nc - count} of {nc} face corners lack one)"]
            continue
        per_vertex = _per_vertex(fv, refs, values, nv)
        if per_vertex is not None:
            vertex_attributes[name] = per_vertex
            report[name] = "vertex"
        else:
            corner_attributes[name] = values[refs]
            report[name] = "corner"
    if nvt and not n_cvt:
        report["unused_texture_coordinates"] = nvt
    if nvn and not n_cvn:
        report["unused_normals"] = nvn
    mesh = _files.make_mesh(
        path,
        vertices,
        fv,
        face_offsets=offsets,
        vertex_attributes=vertex_attributes,
        corner_attributes=corner_attributes,
    )
    return mesh, report


# ----------------------------------------------------------------------------------- writing


def _dedupe_rows(rows: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """Unique rows (bitwise, in order of first use) and each row's index into them."""
    rows = np.ascontiguousarray(rows, dtype=np.float64)
    if len(rows) == 0:
        return rows, np.zeros(0, dtype=np.int32)
    keys = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(order), dtype=np.int64)
    rank[order] = np.arange(len(order))
    return rows[first[order]], rank[inverse.ravel()].astype(np.int32)


def _colors_as_float(colors: NDArray[Any]) -> NDArray[np.float64]:
    colors = np.asarray(colors)
    if colors.dtype.kind in "iu":
        top = 255.0 if colors.dtype.itemsize == 1 else float(np.iinfo(colors.dtype).max)
        return colors[:, :3].astype(np.float64) / top
    if colors.dtype.kind == "b":
        return colors[:, :3].astype(np.float64)
    return colors[:, :3].astype(np.float64)


def _attribute_references(mesh: Mesh, name: str, width: int) -> tuple[NDArray[np.float64], NDArray[np.int32]] | tuple[None, None]:
    """(rows to write, per-corner 0-based references) for attribute ``name``, or (None, None)."""
    if name in mesh.corner_attributes:
        values = _files.as_rows(np.asarray(mesh.corner_attributes[name], dtype=np.float64), mesh.n_corners)
        return _dedupe_rows(values[:, :width])
    if name in mesh.vertex_attributes:
        values = _files.as_rows(np.asarray(mesh.vertex_attributes[name], dtype=np.float64), mesh.n_vertices)
        return values[:, :width], mesh.face_indices
    return None, None


def write_obj(mesh: Mesh, path: str | os.PathLike[str]) -> None:
    """Write ``mesh`` as OBJ: ``v`` (with ``r g b`` from a ``"color"`` vertex attribute), ``vt`` and
    ``vn`` from ``"uv"`` / ``"normal"`` (per vertex, or deduplicated per corner), then ``f``.

    Numbers are the shortest decimals that read back bit-identical.  Integer colours are
    scaled to 0..1.  Other attributes have no place in OBJ and are not written.
    """
    rows = mesh.vertices
    if "color" in mesh.vertex_attributes:
        colors = _files.as_rows(np.asarray(mesh.vertex_attributes["color"]), mesh.n_vertices)
        if colors.shape[1] >= 3:
            rows = np.hstack([rows, _colors_as_float(colors)])
    for name, width in (("uv", 2), ("normal", 3)):
        table = mesh.corner_attributes if name in mesh.corner_attributes else mesh.vertex_attributes
        if name in table and _files.as_rows(table[name], len(table[name])).shape[1] < width:
            raise MeshIOError(path, f"attribute {name!r} needs {width} columns to be written to OBJ")
    uv_rows, uv_refs = _attribute_references(mesh, "uv", 2)
    normal_rows, normal_refs = _attribute_references(mesh, "normal", 3)
    header = f"# meshforge OBJ: {mesh.n_vertices} vertices, {mesh.n_faces} faces\n".encode()
    with _files.atomic_write(path) as handle:
        handle.write(header)
        handle.write(_numbers.float_rows_bytes(b"v ", rows))
        if uv_rows is not None:
            handle.write(_numbers.float_rows_bytes(b"vt ", uv_rows))
        if normal_rows is not None:
            handle.write(_numbers.float_rows_bytes(b"vn ", normal_rows))
        handle.write(
            _numbers.index_rows_bytes(
                b"f ",
                mesh.face_indices,
                mesh.face_offsets,
                uv_indices=uv_refs,
                normal_indices=normal_refs,
                base=1,
            )
        )
