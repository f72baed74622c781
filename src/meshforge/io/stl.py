"""STL, binary and ASCII.  STL stores separate triangles, so vertices are welded on reading.

Binary or ASCII is decided by the size check ``84 + 50 n == file size`` first (binary files may
start with the word ``solid``), then by the ``solid`` keyword.  Welding merges corners whose
three coordinates are exactly equal (``-0.0`` counts as ``0.0``) with a hash kernel; vertices
are numbered in order of first use.  ASCII files may hold several ``solid`` blocks: with more
than one, face attribute ``"solid"`` gives each face's block (0, 1, …).  A non-zero binary
attribute word becomes face attribute ``"stl_attribute"`` (uint16).
"""

from __future__ import annotations

import os
from typing import Any, NoReturn

import numpy as np
from numpy.typing import NDArray

from .._kernels import group_equal_rows
from .._numba import kernel
from ..errors import MeshIOError
from ..mesh import Mesh
from . import _files, _numbers
from ._numbers import FALLBACK, OK, OUT_OF_RANGE, parse_float

__all__ = ["read_stl", "write_stl", "is_binary_stl"]

#: (vertices, triangles, face attributes, report) of one read, before the mesh is made.
_Parts = tuple[NDArray[np.float64], NDArray[Any], dict[str, NDArray[Any]], dict[str, Any]]

_RECORD = np.dtype([("normal", "<f4", (3,)), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])


def _word(text: bytes) -> int:
    return int.from_bytes(text, "little")


_SOLID = _word(b"solid")
_FACET = _word(b"facet")
_OUTER = _word(b"outer")
_VERTEX = _word(b"vertex")
_ENDLOOP = _word(b"endloop")
_ENDFACET = _word(b"endfacet")
_ENDSOLID = _word(b"endsolid")

_E_NUMBER, _E_RANGE, _E_KEYWORD, _E_VERTICES, _E_OUTSIDE, _E_EOF, _E_COORDS, _E_INTERNAL = range(1, 9)


@kernel
def _stl_ascii_scan(buf: NDArray[np.uint8], fill: bool, corners: NDArray[np.float64], solid_of_face: NDArray[np.int32],
                    solid_lines: NDArray[np.int64], fallbacks: NDArray[np.int64], info: NDArray[np.int64]) -> None:
    """Count or fill ASCII STL: corner coordinates (3 rows per facet), each facet's solid.

    ``info = [facets, solids, fallbacks, error, error offset, error value]``.
    """
    n = len(buf)
    i = 0
    facets = 0
    solids = 0
    in_facet = False
    k = 0
    n_fallback = 0
    facet_at = 0
    while i < n:
        c = buf[i]
        if c == 32 or c == 9 or c == 10 or c == 13 or c == 11 or c == 12:
            i += 1
            continue
        start = i
        word: np.int64 | int = np.int64(0)
        length = 0
        while i < n and not (buf[i] == 32 or buf[i] == 9 or buf[i] == 10 or buf[i] == 13 or buf[i] == 11 or buf[i] == 12):
            if length < 8:
                word |= np.int64(buf[i] | 32) << (8 * length)
            length += 1
            i += 1
        if length > 8:
            word = -1
        if word == _VERTEX:
            if not in_facet:
                info[3] = _E_OUTSIDE
                info[4] = start
                return
            if k >= 3:
                info[3] = _E_VERTICES
                info[4] = facet_at
                info[5] = 4
                return
            for axis in range(3):
                while i < n and (buf[i] == 32 or buf[i] == 9):
                    i += 1
                if i >= n or buf[i] == 10 or buf[i] == 13:
                    info[3] = _E_COORDS
                    info[4] = start
                    info[5] = axis
                    return
                if fill:
                    if 3 * facets + k >= corners.shape[0]:
                        info[3] = _E_INTERNAL
                        info[4] = start
                        return
                    value, end, status = parse_float(buf, i, n)
                    if (status == OK or status == FALLBACK) and end < n:
                        d = buf[end]
                        if not (d == 32 or d == 9 or d == 10 or d == 13 or d == 11 or d == 12):
                            status = 1
                    if status == FALLBACK:
                        if n_fallback < fallbacks.shape[0]:
                            fallbacks[n_fallback, 0] = i
                            fallbacks[n_fallback, 1] = (3 * facets + k) * 3 + axis
                        n_fallback += 1
                        value = 0.0
                    elif status != OK:
                        info[3] = _E_RANGE if status == OUT_OF_RANGE else _E_NUMBER
                        info[4] = i
                        return
                    corners[3 * facets + k, axis] = value
                    i = end
                else:
                    while i < n and not (buf[i] == 32 or buf[i] == 9 or buf[i] == 10 or buf[i] == 13):
                        i += 1
            k += 1
            continue
        if word == _FACET:
            if in_facet:
                info[3] = _E_VERTICES
                info[4] = facet_at
                info[5] = k
                return
            in_facet = True
            k = 0
            facet_at = start
        elif word == _ENDFACET:
            if not in_facet or k != 3:
                info[3] = _E_VERTICES if in_facet else _E_OUTSIDE
                info[4] = facet_at if in_facet else start
                info[5] = k
                return
            in_facet = False
            if fill:
                if facets >= len(solid_of_face):
                    info[3] = _E_INTERNAL
                    info[4] = start
                    return
                solid_of_face[facets] = max(solids - 1, 0)
            facets += 1
        elif word == _SOLID:
            if in_facet:
                info[3] = _E_EOF
                info[4] = facet_at
                return
            if fill:
                if solids >= len(solid_lines):
                    info[3] = _E_INTERNAL
                    info[4] = start
                    return
                solid_lines[solids] = start
            solids += 1
        elif word == _ENDSOLID:
            if in_facet:
                info[3] = _E_EOF
                info[4] = facet_at
                return
        elif word != _OUTER and word != _ENDLOOP:
            info[3] = _E_KEYWORD
            info[4] = start
            return
        # the rest of the line (normal, loop, names) is not needed
        while i < n and buf[i] != 10 and buf[i] != 13:
            i += 1
    if in_facet:
        info[3] = _E_EOF
        info[4] = facet_at
        return
    info[0] = facets
    info[1] = solids
    info[2] = n_fallback


def weld(corners: NDArray[np.floating[Any]]) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """(vertices, triangles) from (3F, 3) corner coordinates by exact equality."""
    inverse, first = group_equal_rows(corners)  # compares -0.0 as 0.0
    return np.asarray(corners, dtype=np.float64)[first] + 0.0, inverse.reshape(-1, 3)


def is_binary_stl(buf: NDArray[np.uint8]) -> bool | None:
    """True/False when the size check decides, None when it does not fit either way."""
    if len(buf) < 84:
        return None
    n = int(buf[80:84].view("<u4")[0])
    return 84 + 50 * n == len(buf)


def _starts_with_solid(buf: NDArray[np.uint8]) -> bool:
    head = buf[:512].tobytes().lstrip()
    return head[:5].lower() == b"solid"


def _read_binary(path: str | os.PathLike[str], buf: NDArray[np.uint8]) -> _Parts:
    if len(buf) < 84:
        raise MeshIOError(path, f"too short for a binary STL ({len(buf)} bytes; the header alone has 84)", offset=len(buf))
    n = int(buf[80:84].view("<u4")[0])
    need = 84 + 50 * n
    if need > len(buf):
        raise MeshIOError(
            path,
            f"binary STL header says {n} triangles ({need} bytes) but the file has {len(buf)} bytes",
            offset=80,
        )
    records = np.frombuffer(buf, dtype=_RECORD, count=n, offset=84)
    corners = records["vertices"].reshape(-1, 3)
    finite = np.isfinite(corners).all(axis=1)
    if not finite.all():
        corner = int(np.flatnonzero(~finite)[0])
        raise MeshIOError(
            path,
            f"triangle {corner // 3} has a NaN or infinite coordinate ({int((~finite).sum())} such corners)",
            offset=84 + 50 * (corner // 3) + 12 + 12 * (corner % 3),
        )
    vertices, triangles = weld(corners)
    report: dict[str, Any] = {"format": "stl", "binary": True, "triangles": n}
    header = buf[:80].tobytes().split(b"\0", 1)[0].decode("latin-1").strip()
    if header:
        report["header"] = header
    if need < len(buf):
        report["trailing_bytes"] = len(buf) - need
    face_attributes: dict[str, NDArray[Any]] = {}
    attribute = records["attribute"]
    if attribute.any():
        face_attributes["stl_attribute"] = attribute.astype(np.uint16)
    return vertices, triangles, face_attributes, report


def _read_ascii(path: str | os.PathLike[str], buf: NDArray[np.uint8]) -> _Parts:
    info = np.zeros(6, dtype=np.int64)
    empty2 = np.zeros((0, 3))
    empty_i = np.zeros(0, dtype=np.int32)
    empty_l = np.zeros(0, dtype=np.int64)
    no_fb = np.zeros((0, 2), dtype=np.int64)
    _stl_ascii_scan(buf, False, empty2, empty_i, empty_l, no_fb, info)
    if info[3]:
        _raise_ascii(path, buf, info)
    facets, solids = int(info[0]), int(info[1])
    corners = np.empty((3 * facets, 3))
    solid_of_face = np.empty(facets, dtype=np.int32)
    solid_lines = np.empty(solids, dtype=np.int64)
    fallbacks = np.zeros((64, 2), dtype=np.int64)
    while True:
        info[:] = 0
        _stl_ascii_scan(buf, True, corners, solid_of_face, solid_lines, fallbacks, info)
        if info[3]:
            _raise_ascii(path, buf, info)
        if info[2] <= len(fallbacks):
            break
        fallbacks = np.zeros((int(info[2]), 2), dtype=np.int64)
    if info[2]:
        _numbers.apply_fallbacks(buf, fallbacks[: int(info[2])], corners.reshape(-1), path)
    vertices, triangles = weld(corners)
    names: list[str] = []
    for offset in solid_lines:
        line = buf[offset : offset + 300].tobytes().split(b"\n", 1)[0]
        names.append(line[5:].strip().decode("latin-1"))
    report: dict[str, Any] = {"format": "stl", "binary": False, "triangles": facets, "solids": solids, "solid_names": names}
    face_attributes: dict[str, NDArray[Any]] = {"solid": solid_of_face} if solids > 1 else {}
    return vertices, triangles, face_attributes, report


def _raise_ascii(path: str | os.PathLike[str], buf: NDArray[np.uint8], info: NDArray[np.int64]) -> NoReturn:
    code, at, value = int(info[3]), int(info[4]), int(info[5])
    token = _files.token_at(buf, at)
    messages = {
        _E_NUMBER: f"expected a number, found {token}",
        _E_RANGE: f"number {token} is out of the range of a double",
        _E_KEYWORD: f"expected solid, facet, outer loop, vertex, endloop, endfacet or endsolid, found {token}",
        _E_VERTICES: f"facet has {value} vertices; STL facets are triangles with exactly 3",
        _E_OUTSIDE: f"{token} outside a facet",
        _E_EOF: "facet is not closed by 'endfacet'",
        _E_COORDS: f"vertex has {value} coordinates; it needs x y z",
    }
    message = messages.get(code, f"internal error: cannot parse (status {code}); please report it")
    raise MeshIOError(path, message, line=_files.line_of(buf, at))


def read_stl(path: str | os.PathLike[str],
             buf: NDArray[np.uint8] | None = None) -> tuple[Mesh, dict[str, Any]]:
    """Read an STL file (binary or ASCII): ``(Mesh, report)``."""
    if buf is None:
        buf = _files.read_file(path)
    binary = is_binary_stl(buf)
    if binary:
        parts = _read_binary(path, buf)
    elif _starts_with_solid(buf):
        try:
            parts = _read_ascii(path, buf)
        except MeshIOError:
            # "solid" header but binary content with trailing bytes: some exporters do that
            n = int(buf[80:84].view("<u4")[0]) if len(buf) >= 84 else -1
            if n >= 0 and 84 + 50 * n <= len(buf) and np.any(buf[:4096] == 0):
                parts = _read_binary(path, buf)
            else:
                raise
    else:
        parts = _read_binary(path, buf)
    vertices, triangles, face_attributes, report = parts
    report["vertices"] = len(vertices)
    report["faces"] = len(triangles)
    report["welded_vertices"] = 3 * len(triangles) - len(vertices)
    mesh = _files.make_mesh(path, vertices, triangles, face_attributes=face_attributes)
    return mesh, report


def _triangles(mesh: Mesh, path: str | os.PathLike[str]) -> NDArray[np.int32]:
    if mesh.n_faces and not mesh.is_triangle_mesh:
        raise MeshIOError(
            path,
            "STL stores triangles only, but this mesh has faces of degrees "
            f"{', '.join(map(str, np.unique(mesh.face_degrees)))}; call mesh.triangulate() first "
            "(or `meshforge convert --triangulate`)",
        )
    return mesh.faces.reshape(-1, 3)


def write_stl(mesh: Mesh, path: str | os.PathLike[str], *, binary: bool = True) -> None:
    """Write a triangle mesh as binary STL (float32, the default) or ASCII STL (exact text).

    Polygon meshes raise :class:`MeshIOError` (triangulate first).  ASCII output writes one
    ``solid`` block per run of equal ``"solid"`` face attribute values.
    """
    triangles = _triangles(mesh, path)
    normals = mesh.face_normals if mesh.n_faces else np.zeros((0, 3))
    corners = mesh.vertices[triangles.ravel()].reshape(-1, 3, 3)
    if binary:
        records = np.zeros(len(triangles), dtype=_RECORD)
        with np.errstate(over="ignore"):
            records["vertices"] = corners.astype(np.float32)
            records["normal"] = normals.astype(np.float32)
        if not np.isfinite(records["vertices"]).all():
            raise MeshIOError(path, "coordinates exceed the float32 range of binary STL; save as ASCII (binary=False)")
        if "stl_attribute" in mesh.face_attributes:
            values = np.asarray(mesh.face_attributes["stl_attribute"]).reshape(-1)
            if values.size == len(records) and values.min(initial=0) >= 0 and values.max(initial=0) <= 0xFFFF:
                records["attribute"] = values.astype(np.uint16)
        header = b"binary STL written by meshforge".ljust(80, b" ")
        with _files.atomic_write(path) as handle:
            handle.write(header)
            handle.write(np.array([len(records)], dtype="<u4").tobytes())
            handle.write(records.tobytes())
        return
    rows = np.concatenate([normals[:, None, :], corners], axis=1).reshape(-1, 3)
    cycle = [
        (b"  facet normal ", b"\n    outer loop\n"),
        (b"      vertex ", b"\n"),
        (b"      vertex ", b"\n"),
        (b"      vertex ", b"\n    endloop\n  endfacet\n"),
    ]
    if "solid" in mesh.face_attributes and mesh.n_faces:
        solid = np.asarray(mesh.face_attributes["solid"]).reshape(-1)
        cuts = np.flatnonzero(solid[1:] != solid[:-1]) + 1
    else:
        cuts = np.zeros(0, dtype=np.int64)
    bounds = [0, *cuts.tolist(), len(triangles)]
    with _files.atomic_write(path) as handle:
        for block, (a, b) in enumerate(zip(bounds[:-1], bounds[1:])):
            name = f"meshforge_{block}" if len(bounds) > 2 else "meshforge"
            handle.write(f"solid {name}\n".encode())
            handle.write(_numbers.float_rows_bytes(b"", rows[4 * a : 4 * b], cycle=cycle))
            handle.write(f"endsolid {name}\n".encode())
