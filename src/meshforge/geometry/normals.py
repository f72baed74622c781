"""Vertex and corner normals with the weightings of the facet normals that Max (1999) compares.

For a vertex V0 with a corner in face f, let e1 = V_next − V0 and e2 = V_prev − V0 be the two
face edges leaving V0 there, r = |e|, α the angle between them and n_f the unit face normal.
The vertex normal is n0 ∝ Σ_corners w · n_f, normalised, with

========================  ===============================  ===========================================
``weights``               w                                 remark
========================  ===============================  ===========================================
``"uniform"``             1                                 Gouraud 1971
``"area"``                A_f (face area)                   = Σ vector areas; Σ ½ e1×e2 for triangles
``"angle"``               α                                 Thürmer & Wüthrich 1998
``"inverse-length"``      1 / (r1 r2)
``"max"``                 sin α / (r1 r2)                   Max 1999: Σ (e1 × e2) / (r1² r2²)
========================  ===============================  ===========================================

Max's weights are computed in his cross-product form (one cross product per corner, no
trigonometry) and are exact for any vertex whose 1-ring lies on a sphere through it
(N. Max, "Weights for computing vertex normals from facet normals", JGT 4(2), 1999).  For
polygons, n_f is the normal of the face's vector area; Max's weight uses the corner's own cross
product.  Degenerate corners (zero-length edges) and zero-area faces contribute nothing;
vertices without any contribution (isolated, or only degenerate faces) get the zero vector.
"""

from __future__ import annotations

import numpy as np

import warnings

from numpy.typing import NDArray

from .._deprecate import renamed_keyword
from .._numba import kernel
from ..errors import ParameterError
from ..mesh import Mesh

__all__ = ["WEIGHTS", "vertex_normals", "corner_normals"]

WEIGHTS = ("uniform", "area", "angle", "inverse-length", "max")
"""The facet-normal weightings, by the names ``weights`` takes."""
_CODES = {name: code for code, name in enumerate(WEIGHTS)}


def __getattr__(name: str) -> tuple[str, ...]:
    if name == "WEIGHTINGS":  # the name before 0.2
        warnings.warn("meshforge.geometry.normals.WEIGHTINGS is deprecated since meshforge 0.2, use WEIGHTS",
                      DeprecationWarning, stacklevel=2)
        return WEIGHTS
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


@renamed_keyword("weighting", "weights")
def vertex_normals(mesh: Mesh, *, weights: str = "angle") -> np.ndarray:
    """(V, 3) unit vertex normals: the normalised sum of facet normals weighted by ``weights``.

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh.
    weights : {"uniform", "area", "angle", "inverse-length", "max"}
        See the module docstring; ``"max"`` is the most accurate on smooth surfaces (Max 1999),
        ``"angle"`` the default because it does not depend on how faces are split.
        (``weighting`` is its deprecated name.)
    """
    code = _weights_code(weights)
    normals = np.zeros((mesh.n_vertices, 3))
    if mesh.is_triangle_mesh:
        _triangle_vertex_normals(mesh.vertices, mesh.triangles, code, normals)
    elif code == _CODES["area"]:  # Σ A_f n_f is the sum of the face vector areas
        _accumulate_faces(mesh.face_indices, mesh.face_offsets, np.ascontiguousarray(mesh.face_vector_areas), normals)
    else:
        _accumulate_rows(mesh.face_indices, _corner_contributions(mesh, code), normals)
    return _normalize_rows(normals)


@renamed_keyword("weighting", "weights")
@renamed_keyword("crease_angle", "feature_angle")
def corner_normals(mesh: Mesh, *, feature_angle: float = 30.0, weights: str = "angle") -> np.ndarray:
    """(C, 3) normals per face corner, split at sharp edges ("smoothing groups").

    Around each vertex, the corners of faces joined by a smooth edge share one normal: the
    weighted sum over that fan only.  An edge is smooth when it has exactly two faces whose
    normals differ by at most ``feature_angle`` degrees (not
    :func:`~meshforge.geometry.features.sharp_edges`); boundary and non-manifold edges always
    split.  With ``feature_angle >= 180`` this equals :func:`vertex_normals` gathered per
    corner; with 0 every corner of a curved surface gets its face normal.  (``crease_angle``
    and ``weighting`` are the deprecated names of ``feature_angle`` and ``weights``.)
    """
    from .features import sharp_edges

    code = _weights_code(weights)
    sharp = sharp_edges(mesh, feature_angle=feature_angle)
    contributions = _corner_contributions(mesh, code)
    groups = _smoothing_groups(mesh, ~sharp)
    sums = np.zeros((mesh.n_corners, 3))
    _accumulate_rows(groups, contributions, sums)
    return _normalize_rows(sums[groups])


def _weights_code(weights: str) -> int:
    try:
        return _CODES[weights]
    except KeyError:
        raise ParameterError(f"unknown weights {weights!r}; choose one of {', '.join(WEIGHTS)}") from None


def _smoothing_groups(mesh: Mesh, smooth: NDArray[np.bool_]) -> NDArray[np.int32]:
    """(C,) a group label per corner: the corners around a vertex joined across smooth edges.

    Across an edge with exactly two face corners c₁, c₂ (of different faces), the corner of
    each side at the same vertex joins: c₁ or its successor with c₂ or its successor,
    whichever pairs share a vertex (both ways round for inconsistently oriented faces).
    """
    from .._kernels import union_find

    offsets, corners = mesh.edge_corners
    two = (np.diff(offsets) == 2) & smooth
    c1 = corners[offsets[:-1][two]]
    c2 = corners[offsets[:-1][two] + 1]
    faces = mesh.corner_faces
    keep = faces[c1] != faces[c2]
    c1, c2 = c1[keep], c2[keep]
    n1, n2 = mesh.corner_next[c1], mesh.corner_next[c2]
    a = np.concatenate([c1, c1, n1, n1])
    b = np.concatenate([c2, n2, c2, n2])
    same = mesh.face_indices[a] == mesh.face_indices[b]
    labels: NDArray[np.int32]
    _, labels = union_find(mesh.n_corners, np.ascontiguousarray(a[same], dtype=np.int32),
                           np.ascontiguousarray(b[same], dtype=np.int32))
    return labels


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
def _normalize_rows_in_place(vectors: NDArray[np.float64]) -> None:
    """Unit rows; rows of zero length stay zero."""
    for i in range(len(vectors)):
        length = np.sqrt(vectors[i, 0] ** 2 + vectors[i, 1] ** 2 + vectors[i, 2] ** 2)
        if length > 0.0:
            vectors[i, 0] /= length
            vectors[i, 1] /= length
            vectors[i, 2] /= length


@kernel
def _corner_weighted_normals(points: NDArray[np.float64], face_indices: NDArray[np.int32], face_offsets: NDArray[np.int32], face_normals: NDArray[np.float64],
                             face_areas: NDArray[np.float64], code: int, out: NDArray[np.float64]) -> None:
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
def _corner_weight(code: int, area2: float, ax: float, ay: float, az: float, bx: float, by: float,
                   bz: float) -> float:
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
        weight: float = np.arctan2(area2, ax * bx + ay * by + az * bz) / area2
        return weight
    if code == 3:
        weight_area: float = 1.0 / (np.sqrt(ra2 * rb2) * area2)
        return weight_area
    return 1.0 / (ra2 * rb2)  # Max: the cross product itself over r1² r2²


@kernel
def _triangle_vertex_normals(points: NDArray[np.float64], triangles: NDArray[np.int32], code: int, out: NDArray[np.float64]) -> None:
    """One pass over triangles: face cross product c = (p1−p0)×(p2−p0) once, then w·c/|c| per corner.

    Angle weights take two atan2 per triangle, not three: the angle opposite the longest side
    (the largest, so the subtraction loses nothing relative to it) is π minus the other two.
    """
    for f in range(len(triangles)):
        i, j, k = triangles[f, 0], triangles[f, 1], triangles[f, 2]
        ux, uy, uz = points[j, 0] - points[i, 0], points[j, 1] - points[i, 1], points[j, 2] - points[i, 2]
        vx, vy, vz = points[k, 0] - points[i, 0], points[k, 1] - points[i, 1], points[k, 2] - points[i, 2]
        cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
        area2 = np.sqrt(cx * cx + cy * cy + cz * cz)
        if area2 == 0.0:
            continue
        wx, wy, wz = points[k, 0] - points[j, 0], points[k, 1] - points[j, 1], points[k, 2] - points[j, 2]
        if code == 2:
            sa, sb, sc = _triangle_angles(area2, ux, uy, uz, vx, vy, vz, wx, wy, wz)
            sa /= area2
            sb /= area2
            sc /= area2
        else:
            sa = _corner_weight(code, area2, ux, uy, uz, vx, vy, vz)
            sb = _corner_weight(code, area2, wx, wy, wz, -ux, -uy, -uz)
            sc = _corner_weight(code, area2, -vx, -vy, -vz, -wx, -wy, -wz)
        out[i, 0] += sa * cx
        out[i, 1] += sa * cy
        out[i, 2] += sa * cz
        out[j, 0] += sb * cx
        out[j, 1] += sb * cy
        out[j, 2] += sb * cz
        out[k, 0] += sc * cx
        out[k, 1] += sc * cy
        out[k, 2] += sc * cz


@kernel(inner=True)
def _triangle_angles(area2: float, ux: float, uy: float, uz: float, vx: float, vy: float, vz: float, wx: float,
                     wy: float, wz: float) -> tuple[float, float, float]:
    """The corner angles at p0, p1, p2 of a triangle with u = p1 − p0, v = p2 − p0, w = p2 − p1."""
    lu = ux * ux + uy * uy + uz * uz  # side opposite p2
    lv = vx * vx + vy * vy + vz * vz  # opposite p1
    lw = wx * wx + wy * wy + wz * wz  # opposite p0
    if lw >= lu and lw >= lv:
        b = np.arctan2(area2, -(wx * ux + wy * uy + wz * uz))
        c = np.arctan2(area2, vx * wx + vy * wy + vz * wz)
        return np.pi - b - c, b, c
    a = np.arctan2(area2, ux * vx + uy * vy + uz * vz)
    if lv >= lu:
        c = np.arctan2(area2, vx * wx + vy * wy + vz * wz)
        return a, np.pi - a - c, c
    b = np.arctan2(area2, -(wx * ux + wy * uy + wz * uz))
    return a, b, np.pi - a - b


@kernel
def _accumulate_rows(targets: NDArray[np.int32], values: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    for i in range(len(targets)):
        t = targets[i]
        out[t, 0] += values[i, 0]
        out[t, 1] += values[i, 1]
        out[t, 2] += values[i, 2]


@kernel
def _accumulate_faces(face_indices: NDArray[np.int32], face_offsets: NDArray[np.int32], values: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    for f in range(len(face_offsets) - 1):
        for c in range(face_offsets[f], face_offsets[f + 1]):
            t = face_indices[c]
            out[t, 0] += values[f, 0]
            out[t, 1] += values[f, 1]
            out[t, 2] += values[f, 2]
