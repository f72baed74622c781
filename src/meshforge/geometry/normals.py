"""Vertex and corner normals with every weighting of the facet normals that seed 000 compares.

For a vertex V0 with a corner in face f, let e1 = V_next − V0 and e2 = V_prev − V0 be the two
face edges leaving V0 there, r = |e|, α the angle between them and n_f the unit face normal.
The vertex normal is n0 ∝ Σ_corners w · n_f, normalised, with

========================  ===============================  ===========================================
``weighting``             w                                 remark
========================  ===============================  ===========================================
``"uniform"``             1                                 Gouraud 1971
``"area"``                A_f (face area)                   = Σ vector areas; Σ ½ e1×e2 for triangles
``"angle"``               α                                 Thürmer & Wüthrich 1998
``"inverse-length"``      1 / (r1 r2)
``"max"``                 sin α / (r1 r2)                   Max 1999: Σ (e1 × e2) / (r1² r2²)
========================  ===============================  ===========================================

Max's weights are computed in the cross-product form of seed 000 (one cross product per corner,
no trigonometry) and are exact for any vertex whose 1-ring lies on a sphere through it
(N. Max, "Weights for computing vertex normals from facet normals", JGT 4(2), 1999).  For
polygons, n_f is the normal of the face's vector area; Max's weight uses the corner's own cross
product.  Degenerate corners (zero-length edges) and zero-area faces contribute nothing;
vertices without any contribution (isolated, or only degenerate faces) get the zero vector.
"""

from __future__ import annotations

import numpy as np

from .._numba import kernel
from ..mesh import Mesh
from ..errors import ParameterError

__all__ = ["WEIGHTINGS", "vertex_normals", "corner_normals"]

WEIGHTINGS = ("uniform", "area", "angle", "inverse-length", "max")
_CODES = {name: code for code, name in enumerate(WEIGHTINGS)}


def vertex_normals(mesh: Mesh, *, weighting: str = "angle") -> np.ndarray:
    """(V, 3) unit vertex normals: the normalised sum of facet normals weighted by ``weighting``.

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh.
    weighting : {"uniform", "area", "angle", "inverse-length", "max"}
        See the module docstring; ``"max"`` is the most accurate on smooth surfaces (Max 1999),
        ``"angle"`` the default because it does not depend on how faces are split.
    """
    code = _weighting_code(weighting)
    normals = np.zeros((mesh.n_vertices, 3))
    if mesh.is_triangle_mesh:
        _triangle_vertex_normals(mesh.vertices, mesh.triangles, code, normals)
    elif code == _CODES["area"]:  # Σ A_f n_f is the sum of the face vector areas
        _accumulate_faces(mesh.face_indices, mesh.face_offsets, np.ascontiguousarray(mesh.face_vector_areas), normals)
    else:
        _accumulate_rows(mesh.face_indices, _corner_contributions(mesh, code), normals)
    return _normalize_rows(normals)


def corner_normals(mesh: Mesh, *, crease_angle: float = 30.0, weighting: str = "angle") -> np.ndarray:
    """(C, 3) normals per face corner, split at sharp edges ("smoothing groups").

    Around each vertex, the corners of faces joined by a smooth edge (two faces whose normals
    differ by less than ``crease_angle`` degrees) share one normal: the weighted sum over that
    fan only.  Boundary and non-manifold edges always split.  With ``crease_angle >= 180`` this
    equals :func:`vertex_normals` gathered per corner; with 0 every corner gets its face normal.
    """
    code = _weighting_code(weighting)
    if not 0 <= crease_angle:
        raise ParameterError(f"crease_angle must be >= 0 degrees, got {crease_angle}")
    contributions = _corner_contributions(mesh, code)
    order = np.argsort(mesh.corner_edges, kind="stable").astype(np.int32)
    groups = _smoothing_groups(
        mesh.face_indices, mesh.corner_faces, mesh.corner_next, mesh.corner_edges, order,
        np.ascontiguousarray(mesh.face_normals), np.cos(np.radians(min(crease_angle, 180.0))),
    )
    sums = np.zeros((mesh.n_corners, 3))
    _accumulate_rows(groups, contributions, sums)
    return _normalize_rows(sums[groups])


def _weighting_code(weighting: str) -> int:
    try:
        return _CODES[weighting]
    except KeyError:
        raise ParameterError(f"unknown weighting {weighting!r}; choose one of {', '.join(WEIGHTINGS)}") from None


def _corner_contributions(mesh: Mesh, code: int) -> np.ndarray:
    """(C, 3) the weighted facet normal each corner adds to its vertex."""
    out = np.empty((mesh.n_corners, 3))
    _corner_weighted_normals(
        mesh.vertices, mesh.face_indices, mesh.face_offsets, np.ascontiguousarray(mesh.face_normals),
        np.ascontiguousarray(mesh.face_areas), code, out,
    )
    return out


def _normalize_rows(vectors: np.ndarray) -> np.ndarray:
    _normalize_rows_in_place(vectors)
    return vectors


@kernel
def _normalize_rows_in_place(vectors):
    """Unit rows; rows of zero length stay zero."""
    for i in range(len(vectors)):
        length = np.sqrt(vectors[i, 0] ** 2 + vectors[i, 1] ** 2 + vectors[i, 2] ** 2)
        if length > 0.0:
            vectors[i, 0] /= length
            vectors[i, 1] /= length
            vectors[i, 2] /= length


@kernel
def _corner_weighted_normals(points, face_indices, face_offsets, face_normals, face_areas, code, out):
    for f in range(len(face_offsets) - 1):
        start, end = face_offsets[f], face_offsets[f + 1]
        for c in range(start, end):
            v = face_indices[c]
            a = face_indices[c + 1 if c + 1 < end else start]
            b = face_indices[c - 1 if c > start else end - 1]
            e1x, e1y, e1z = points[a, 0] - points[v, 0], points[a, 1] - points[v, 1], points[a, 2] - points[v, 2]
            e2x, e2y, e2z = points[b, 0] - points[v, 0], points[b, 1] - points[v, 1], points[b, 2] - points[v, 2]
            if code == 0:
                w = 1.0
            elif code == 1:
                w = face_areas[f]
            else:
                r1 = np.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
                r2 = np.sqrt(e2x * e2x + e2y * e2y + e2z * e2z)
                if r1 == 0.0 or r2 == 0.0:
                    w = 0.0
                elif code == 2:
                    cx, cy, cz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
                    w = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), e1x * e2x + e1y * e2y + e1z * e2z)
                elif code == 3:
                    w = 1.0 / (r1 * r2)
                else:  # Max: the corner's own cross product over r1² r2²
                    s = 1.0 / (r1 * r1 * r2 * r2)
                    out[c, 0] = (e1y * e2z - e1z * e2y) * s
                    out[c, 1] = (e1z * e2x - e1x * e2z) * s
                    out[c, 2] = (e1x * e2y - e1y * e2x) * s
                    continue
            out[c, 0] = w * face_normals[f, 0]
            out[c, 1] = w * face_normals[f, 1]
            out[c, 2] = w * face_normals[f, 2]


@kernel(inner=True)
def _corner_weight(code, area2, ax, ay, az, bx, by, bz):
    """w/|n_f| scale for the corner with edges a, b of a triangle whose cross product has norm area2."""
    if code == 0:
        return 1.0 / area2
    if code == 1:
        return 0.5
    ra2 = ax * ax + ay * ay + az * az
    rb2 = bx * bx + by * by + bz * bz
    if ra2 == 0.0 or rb2 == 0.0:
        return 0.0
    if code == 2:
        return np.arctan2(area2, ax * bx + ay * by + az * bz) / area2
    if code == 3:
        return 1.0 / (np.sqrt(ra2 * rb2) * area2)
    return 1.0 / (ra2 * rb2)  # Max: the cross product itself over r1² r2²


@kernel
def _triangle_vertex_normals(points, triangles, code, out):
    """One pass over triangles: face cross product c = (p1−p0)×(p2−p0) once, then w·c/|c| per corner."""
    for f in range(len(triangles)):
        i, j, k = triangles[f, 0], triangles[f, 1], triangles[f, 2]
        ux, uy, uz = points[j, 0] - points[i, 0], points[j, 1] - points[i, 1], points[j, 2] - points[i, 2]
        vx, vy, vz = points[k, 0] - points[i, 0], points[k, 1] - points[i, 1], points[k, 2] - points[i, 2]
        cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        area2 = np.sqrt(cx * cx + cy * cy + cz * cz)
        if area2 == 0.0:
            continue
        wx, wy, wz = points[k, 0] - points[j, 0], points[k, 1] - points[j, 1], points[k, 2] - points[j, 2]
        s = _corner_weight(code, area2, ux, uy, uz, vx, vy, vz)
        out[i, 0] += s * cx
        out[i, 1] += s * cy
        out[i, 2] += s * cz
        s = _corner_weight(code, area2, wx, wy, wz, -ux, -uy, -uz)
        out[j, 0] += s * cx
        out[j, 1] += s * cy
        out[j, 2] += s * cz
        s = _corner_weight(code, area2, -vx, -vy, -vz, -wx, -wy, -wz)
        out[k, 0] += s * cx
        out[k, 1] += s * cy
        out[k, 2] += s * cz


@kernel
def _accumulate_rows(targets, values, out):
    for i in range(len(targets)):
        t = targets[i]
        out[t, 0] += values[i, 0]
        out[t, 1] += values[i, 1]
        out[t, 2] += values[i, 2]


@kernel
def _accumulate_faces(face_indices, face_offsets, values, out):
    for f in range(len(face_offsets) - 1):
        for c in range(face_offsets[f], face_offsets[f + 1]):
            t = face_indices[c]
            out[t, 0] += values[f, 0]
            out[t, 1] += values[f, 1]
            out[t, 2] += values[f, 2]


@kernel(inner=True)
def _find(parent, i):
    root = i
    while parent[root] != root:
        root = parent[root]
    while parent[i] != root:  # path compression
        parent[i], i = root, parent[i]
    return root


@kernel
def _smoothing_groups(face_indices, corner_faces, corner_next, corner_edges, order, face_normals, cos_crease):
    """Union corners around each vertex across smooth manifold edges; returns a root corner per corner."""
    n = len(face_indices)
    parent = np.arange(n, dtype=np.int32)
    i = 0
    while i < n:
        j = i
        while j + 1 < n and corner_edges[order[j + 1]] == corner_edges[order[i]]:
            j += 1
        if j == i + 1:  # a manifold edge: exactly two face corners run along it
            c1, c2 = order[i], order[j]
            f1, f2 = corner_faces[c1], corner_faces[c2]
            cos_angle = (face_normals[f1, 0] * face_normals[f2, 0] + face_normals[f1, 1] * face_normals[f2, 1]
                         + face_normals[f1, 2] * face_normals[f2, 2])
            if f1 != f2 and cos_angle >= cos_crease:
                # each edge corner and its successor sit at the two edge endpoints
                for x in (c1, corner_next[c1]):
                    for y in (c2, corner_next[c2]):
                        if face_indices[x] == face_indices[y]:
                            rx, ry = _find(parent, x), _find(parent, y)
                            if rx != ry:
                                parent[max(rx, ry)] = min(rx, ry)
        i = j + 1
    for c in range(n):
        parent[c] = _find(parent, c)
    return parent
