"""Collapse costs and placements for the decimation engine (numba, inner kernels).

Five cost codes share one engine (:mod:`._engine`):

- ``COST_QEM`` — Garland & Heckbert 1997: each vertex carries a quadric Q (10 floats, the
  upper triangle of a symmetric 4×4 matrix) summing K_p = p pᵀ over the planes p = (a, b, c, d)
  of its triangles (optionally area-weighted) and, on the boundary, of planes through each
  boundary edge perpendicular to its face (weight ``boundary_weight``).  The edge (v1, v2) costs
  v̄ᵀ(Q1 + Q2)v̄ at the v̄ that minimises it (the 3×3 solve), or, when that system is
  ill-conditioned, at the best point of the segment v1v2 (closed-form 1D minimum, compared with
  both endpoints and the midpoint).
- ``COST_LENGTH`` — the edge length, collapse to the midpoint.
- ``COST_MELAX`` — Melax 1998 / seed 001: cost(u → v) = |u − v| × max_{f ∈ T_u} min_{g ∈ T_uv}
  (1 − n_f · n_g) / 2, a half-edge collapse (u removed, v kept where it is); the cheaper
  direction is used.
- ``COST_RING`` — seed 001's 1-ring distance: each vertex carries (n, Σ v_i, Σ v_iᵀv_i) of its
  1-ring, d(v) = n vᵀv − 2 vᵀΣ v_i + Σ v_iᵀv_i; the contraction point is the merged centroid
  (Σ v_i) / n, and the data add up on a collapse like quadrics.
- ``COST_QEM_ATTRIBUTES`` — Garland & Heckbert 1998: the QEM in R^n, n = 3 + m, over the
  position and m scaled vertex attributes; a quadric is (A, b, c) with A the packed upper
  triangle of a symmetric n×n matrix, Q(v) = vᵀAv + 2bᵀv + c, minimised by Gaussian
  elimination with partial pivoting (:func:`generalized_optimum`).  A vertex's row of
  ``quadrics`` holds its quadric, then its m attribute coordinates.  Not a user-facing
  cost name: ``decimate(cost="qem", quadric_attributes=...)`` selects it.

A locked endpoint (``state.locked_vertex``) must stay where it is: the placement is then that
endpoint, and the collapse direction removes the other one.  With seams (``seams`` non-empty,
see :func:`edge_cost`) an endpoint on a seam counts as locked for a collapse along a non-seam
edge, and a collapse along a seam edge stays on the input seam.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel

_inner = kernel(inner=True, refcount=False)
_small = kernel(inner=True, refcount=False, inline=True)  # one-liners and single call sites: inlined

COST_QEM = 0
COST_LENGTH = 1
COST_MELAX = 2
COST_RING = 3
COSTS = {"qem": COST_QEM, "length": COST_LENGTH, "melax": COST_MELAX, "ring": COST_RING}
COST_QEM_ATTRIBUTES = 4

SINGULAR = 1e-10
"""The 3×3 QEM system counts as ill-conditioned when |det A| ≤ SINGULAR × max|A_ij|³."""

FAR = 2.0
"""An optimal QEM point farther than FAR × the edge length from the edge midpoint is not trusted
(nearly flat regions put it far along the tangent); the segment fallback is used instead."""

MAX_QUADRIC_ATTRIBUTES = 9
"""At most this many attribute columns join the position in the attribute quadric (n ≤ 12: a
vertex quadric is then 91 floats; colour + UV + normal is 3 + 2 + 3 = 8)."""


@kernel  # an entry too: the engine's set-up sizes its buffers with it
def generalized_size(n: int) -> int:
    """Floats of a quadric in R^n: the n(n+1)/2 upper-triangle entries of A, then b (n), then c."""
    return n * (n + 1) // 2 + n + 1


# ---------------------------------------------------------------------- quadrics
@_inner
def add_plane(q: NDArray[np.float64], v: int, a: float, b: float, c: float, d: float, w: float) -> None:
    """Q[v] += w · p pᵀ for the plane p = (a, b, c, d)."""
    q[v, 0] += w * a * a
    q[v, 1] += w * a * b
    q[v, 2] += w * a * c
    q[v, 3] += w * a * d
    q[v, 4] += w * b * b
    q[v, 5] += w * b * c
    q[v, 6] += w * b * d
    q[v, 7] += w * c * c
    q[v, 8] += w * c * d
    q[v, 9] += w * d * d


@_inner
def vertex_quadrics(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
                    face_he: NDArray[np.int32], face_deleted: NDArray[np.bool_], edge_deleted: NDArray[np.bool_],
                    points: NDArray[np.float64], n_faces: int, n_edges: int, area_weighted: bool, boundary_planes: bool,
                    boundary_weight: float, quadrics: NDArray[np.float64]) -> None:
    """Q_v += Σ K_p over the planes of v's triangles (and, with ``boundary_planes``, of the planes
    through each boundary edge perpendicular to its face, weighted ``boundary_weight``)."""
    for f in range(n_faces):
        if face_deleted[f]:
            continue
        g = face_he[f]
        a, b, c = he_to[g ^ 1], he_to[g], he_to[he_next[g]]
        nx, ny, nz = face_cross(he_to, he_next, points, g)
        length = np.sqrt(nx * nx + ny * ny + nz * nz)
        if not length > 0.0:
            continue
        w = 0.5 * length if area_weighted else 1.0
        nx, ny, nz = nx / length, ny / length, nz / length
        d = -(nx * points[a, 0] + ny * points[a, 1] + nz * points[a, 2])
        add_plane(quadrics, a, nx, ny, nz, d, w)
        add_plane(quadrics, b, nx, ny, nz, d, w)
        add_plane(quadrics, c, nx, ny, nz, d, w)
    if not boundary_planes:
        return
    for h in range(2 * n_edges):
        if edge_deleted[h >> 1] or he_face[h] >= 0:
            continue
        ok, nx, ny, nz, d, length2 = boundary_plane(he_to, he_next, points, h)
        if not ok:
            continue
        w = boundary_weight * length2 if area_weighted else boundary_weight
        add_plane(quadrics, he_to[h ^ 1], nx, ny, nz, d, w)
        add_plane(quadrics, he_to[h], nx, ny, nz, d, w)


@_small
def boundary_plane(he_to: NDArray[np.int32], he_next: NDArray[np.int32], points: NDArray[np.float64],
                   h: int) -> tuple[bool, float, float, float, float, float]:
    """(ok, a, b, c, d, edge length²): the unit plane through the boundary half-edge h perpendicular
    to the face on its other side (ok False when degenerate)."""
    g = h ^ 1  # the interior side, from b to a
    a = he_to[h ^ 1]
    b = he_to[h]
    c = he_to[he_next[g]]
    ex, ey, ez = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
    vx, vy, vz = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
    fx, fy, fz = ey * vz - ez * vy, ez * vx - ex * vz, ex * vy - ey * vx  # face normal (any sign)
    nx, ny, nz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx  # ⟂ edge and face normal
    length = np.sqrt(nx * nx + ny * ny + nz * nz)
    if not length > 0.0:
        return False, 0.0, 0.0, 0.0, 0.0, 0.0
    nx, ny, nz = nx / length, ny / length, nz / length
    d = -(nx * points[a, 0] + ny * points[a, 1] + nz * points[a, 2])
    return True, nx, ny, nz, d, ex * ex + ey * ey + ez * ez


@_inner
def quadric_value(q: NDArray[np.float64], x: float, y: float, z: float) -> float:
    """vᵀ Q v for v = (x, y, z, 1); Q given as its 10 upper-triangle entries."""
    value: float = (q[0] * x * x + 2.0 * q[1] * x * y + 2.0 * q[2] * x * z + 2.0 * q[3] * x
                    + q[4] * y * y + 2.0 * q[5] * y * z + 2.0 * q[6] * y
                    + q[7] * z * z + 2.0 * q[8] * z + q[9])
    return value


@_small
def quadric_optimum(q: NDArray[np.float64]) -> tuple[bool, float, float, float]:
    """(ok, x, y, z): the minimiser of vᵀQv, solving A v = −b (Cramer); ok False when ill-conditioned."""
    a00, a01, a02, a11, a12, a22 = q[0], q[1], q[2], q[4], q[5], q[7]
    b0, b1, b2 = -q[3], -q[6], -q[8]
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    det = a00 * c00 + a01 * c01 + a02 * c02
    scale = max(abs(a00), max(abs(a11), max(abs(a22), max(abs(a01), max(abs(a02), abs(a12))))))
    if not abs(det) > SINGULAR * scale * scale * scale:
        return False, 0.0, 0.0, 0.0
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    inv = 1.0 / det
    x = (c00 * b0 + c01 * b1 + c02 * b2) * inv
    y = (c01 * b0 + c11 * b1 + c12 * b2) * inv
    z = (c02 * b0 + c12 * b1 + c22 * b2) * inv
    return True, x, y, z


@_inner
def qem_place(q: NDArray[np.float64], ax: float, ay: float, az: float, bx: float, by: float, bz: float,
              segment_only: bool) -> tuple[float, float, float, float]:
    """(cost, x, y, z) of the best QEM point for the merged quadric q on the edge a–b (on the
    segment a–b when ``segment_only``: a collapse along a seam)."""
    if not segment_only:
        ok, x, y, z = quadric_optimum(q)
        if ok:
            far2 = (x - 0.5 * (ax + bx)) ** 2 + (y - 0.5 * (ay + by)) ** 2 + (z - 0.5 * (az + bz)) ** 2
            if far2 <= FAR * FAR * ((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2):
                return max(quadric_value(q, x, y, z), 0.0), x, y, z
    placed: tuple[float, float, float, float] = _segment_place(q, ax, ay, az, bx, by, bz)
    return placed


@_small
def _segment_place(q: NDArray[np.float64], ax: float, ay: float, az: float, bx: float, by: float,
                   bz: float) -> tuple[float, float, float, float]:
    """(cost, x, y, z): the best point of the segment a–b for the quadric q — the closed-form 1D
    minimum q(a + t d) = q(a) + 2 t g + t² h clamped to [0, 1], compared with both endpoints and
    the midpoint."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    mx, my, mz = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
    best = quadric_value(q, ax, ay, az)
    px, py, pz = ax, ay, az
    cost = quadric_value(q, bx, by, bz)
    if cost < best:
        best, px, py, pz = cost, bx, by, bz
    cost = quadric_value(q, mx, my, mz)
    if cost < best:
        best, px, py, pz = cost, mx, my, mz
    hx = q[0] * dx + q[1] * dy + q[2] * dz
    hy = q[1] * dx + q[4] * dy + q[5] * dz
    hz = q[2] * dx + q[5] * dy + q[7] * dz
    h = dx * hx + dy * hy + dz * hz
    if h > 0.0:
        g = (dx * (q[0] * ax + q[1] * ay + q[2] * az + q[3]) + dy * (q[1] * ax + q[4] * ay + q[5] * az + q[6])
             + dz * (q[2] * ax + q[5] * ay + q[7] * az + q[8]))
        t = min(1.0, max(0.0, -g / h))
        x, y, z = ax + t * dx, ay + t * dy, az + t * dz
        cost = quadric_value(q, x, y, z)
        if cost < best:
            best, px, py, pz = cost, x, y, z
    return max(best, 0.0), px, py, pz


# ---------------------------------------------------------------------- quadrics in R^n (Garland & Heckbert 1998)
# A quadric in R^n is stored as generalized_size(n) floats: A's upper triangle row by row
# (A_ij, i ≤ j, at i·n − i(i−1)/2 + j − i), then b, then c.  The scratch ``w`` of the cost
# holds the merged quadric at [0, K) and then, at the offsets named below, the points a, b, the
# result x, two temporaries and the n × (n+1) elimination matrix (see ``generalized_scratch``).


@kernel  # an entry too: the engine's set-up sizes its buffers with it
def attribute_columns(width: int) -> int:
    """m for a row of ``width`` floats holding a quadric in R^(3+m) and then m attribute coordinates."""
    m = 0
    while generalized_size(3 + m) + m < width:
        m += 1
    return m


@kernel  # an entry too: the engine's set-up sizes its buffers with it
def generalized_scratch(n: int) -> int:
    """Floats of the attribute cost's scratch for R^n (the merged quadric, 5 points, the n × (n+1) system)."""
    floats: int = generalized_size(n) + 5 * n + n * (n + 1)
    return floats


@_inner
def _copy(w: NDArray[np.float64], source: int, target: int, n: int) -> None:
    for i in range(n):
        w[target + i] = w[source + i]


@_inner
def _upper(n: int, i: int, j: int) -> int:
    """Index of A_ij in the packed upper triangle (any order of i, j)."""
    if i > j:
        i, j = j, i
    return i * n - (i * (i - 1)) // 2 + j - i


@_inner
def add_generalized_face(q: NDArray[np.float64], v: int, n: int, w: NDArray[np.float64], p: int, e1: int, e2: int,
                         weight: float) -> None:
    """Q_v += weight · (A, b, c) of the plane through p spanned by the orthonormal e1, e2 (all in R^n,
    at offsets of ``w``): A = I − e1e1ᵀ − e2e2ᵀ, b = (p·e1)e1 + (p·e2)e2 − p,
    c = p·p − (p·e1)² − (p·e2)² — Q(v) is the squared distance of v from that plane."""
    pe1 = 0.0
    pe2 = 0.0
    pp = 0.0
    for i in range(n):
        pe1 += w[p + i] * w[e1 + i]
        pe2 += w[p + i] * w[e2 + i]
        pp += w[p + i] * w[p + i]
    k = 0
    for i in range(n):
        for j in range(i, n):
            a = -w[e1 + i] * w[e1 + j] - w[e2 + i] * w[e2 + j]
            if i == j:
                a += 1.0
            q[v, k] += weight * a
            k += 1
    for i in range(n):
        q[v, k + i] += weight * (pe1 * w[e1 + i] + pe2 * w[e2 + i] - w[p + i])
    q[v, k + n] += weight * (pp - pe1 * pe1 - pe2 * pe2)


@_inner
def add_generalized_plane(q: NDArray[np.float64], v: int, n: int, a: float, b: float, c: float, d: float,
                          weight: float) -> None:
    """Q_v += weight · K_p for the 3D plane p = (a, b, c, d), acting on the position only (the
    attributes are free): A_xyz += n nᵀ, b_xyz += d n, c += d²."""
    normal = (a, b, c)
    for i in range(3):
        for j in range(i, 3):
            q[v, _upper(n, i, j)] += weight * normal[i] * normal[j]
    t = n * (n + 1) // 2
    for i in range(3):
        q[v, t + i] += weight * d * normal[i]
    q[v, t + n] += weight * d * d


@kernel(inner=True)
def generalized_quadrics(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
                         face_he: NDArray[np.int32], face_deleted: NDArray[np.bool_], edge_deleted: NDArray[np.bool_],
                         points: NDArray[np.float64], n_faces: int, n_edges: int, area_weighted: bool,
                         boundary_planes: bool, boundary_weight: float, quadrics: NDArray[np.float64]) -> None:
    """The vertex quadrics in R^n, n = 3 + m, into the first columns of the rows of ``quadrics``
    (generalized_size(n) + m columns: the quadric, then the vertex's m scaled attributes).

    Each triangle (p, q, r) of points in R^n (position, then the scaled attributes) adds to its three vertices the quadric of the squared distance from its plane:
    e1 = (q − p)/|q − p|, e2 = (r − p − ((r − p)·e1)e1)/|r − p − ((r − p)·e1)e1|,
    A = I − e1e1ᵀ − e2e2ᵀ, b = (p·e1)e1 + (p·e2)e2 − p, c = p·p − (p·e1)² − (p·e2)², weighted
    by the triangle's area when ``area_weighted`` (else 1, as the 3D QEM).  For m = 0 this is the
    plane quadric of the 3D QEM.  The boundary planes are the 3D QEM's, acting on the position.

    M. Garland, P. Heckbert, "Simplifying surfaces with color and texture using quadric error
    metrics", IEEE Visualization 1998, section 4.
    """
    m = attribute_columns(quadrics.shape[1])
    n = 3 + m
    size = generalized_size(n)
    w = np.zeros(5 * n)
    p, e1, e2, u, r = 0, n, 2 * n, 3 * n, 4 * n
    for f in range(n_faces):
        if face_deleted[f]:
            continue
        g = face_he[f]
        vs = (he_to[g ^ 1], he_to[g], he_to[he_next[g]])
        nx, ny, nz = face_cross(he_to, he_next, points, g)
        area2 = np.sqrt(nx * nx + ny * ny + nz * nz)
        if not area2 > 0.0:
            continue  # the 3D QEM skips degenerate triangles too
        for slot, v in ((p, vs[0]), (u, vs[1]), (r, vs[2])):
            for i in range(3):
                w[slot + i] = points[v, i]
            for i in range(m):
                w[slot + 3 + i] = quadrics[v, size + i]
        length = 0.0
        for i in range(n):
            w[e1 + i] = w[u + i] - w[p + i]
            length += w[e1 + i] * w[e1 + i]
        length = np.sqrt(length)
        dot = 0.0
        for i in range(n):
            w[e1 + i] /= length
            dot += (w[r + i] - w[p + i]) * w[e1 + i]
        length = 0.0
        for i in range(n):
            w[e2 + i] = w[r + i] - w[p + i] - dot * w[e1 + i]
            length += w[e2 + i] * w[e2 + i]
        length = np.sqrt(length)
        if not length > 0.0:
            continue
        for i in range(n):
            w[e2 + i] /= length
        weight = 0.5 * area2 if area_weighted else 1.0
        for v in vs:
            add_generalized_face(quadrics, v, n, w, p, e1, e2, weight)
    if not boundary_planes:
        return
    for h in range(2 * n_edges):
        if edge_deleted[h >> 1] or he_face[h] >= 0:
            continue
        ok, nx, ny, nz, d, length2 = boundary_plane(he_to, he_next, points, h)
        if not ok:
            continue
        weight = boundary_weight * length2 if area_weighted else boundary_weight
        add_generalized_plane(quadrics, he_to[h ^ 1], n, nx, ny, nz, d, weight)
        add_generalized_plane(quadrics, he_to[h], n, nx, ny, nz, d, weight)


@_inner
def generalized_value(w: NDArray[np.float64], n: int, x: int) -> float:
    """Q(v) = vᵀAv + 2bᵀv + c for the quadric w[0:K] and v = w[x:x+n]."""
    t = n * (n + 1) // 2
    s: float = w[t + n]
    k = 0
    for i in range(n):
        vi = w[x + i]
        s += 2.0 * w[t + i] * vi + w[k] * vi * vi
        k += 1
        for j in range(i + 1, n):
            s += 2.0 * w[k] * vi * w[x + j]
            k += 1
    return s


@_inner
def generalized_optimum(w: NDArray[np.float64], n: int, x: int, mat: int) -> bool:
    """Solve A v = −b for the quadric w[0:K] into w[x:x+n]: Gaussian elimination with partial
    pivoting on the n × (n+1) matrix at w[mat:].  False when ill-conditioned: |det A| ≤ SINGULAR ×
    max|A_ij|^n (for n = 3 the test of :func:`quadric_optimum`), or a zero pivot."""
    t = n * (n + 1) // 2
    stride = n + 1
    k = 0
    scale = 0.0
    for i in range(n):
        for j in range(i, n):
            a = w[k]
            k += 1
            w[mat + i * stride + j] = a
            w[mat + j * stride + i] = a
            scale = max(scale, abs(a))
        w[mat + i * stride + n] = -w[t + i]
    if not scale > 0.0:
        return False
    det = 1.0  # det A / scale^n, as the product of the pivots over scale
    for col in range(n):
        row = col
        best = abs(w[mat + col * stride + col])
        for r in range(col + 1, n):
            value = abs(w[mat + r * stride + col])
            if value > best:
                best, row = value, r
        if not best > 0.0:
            return False
        if row != col:
            for c in range(col, n + 1):
                a = w[mat + col * stride + c]
                w[mat + col * stride + c] = w[mat + row * stride + c]
                w[mat + row * stride + c] = a
        pivot = w[mat + col * stride + col]
        det *= pivot / scale
        for r in range(col + 1, n):
            factor = w[mat + r * stride + col] / pivot
            if factor != 0.0:
                for c in range(col + 1, n + 1):
                    w[mat + r * stride + c] -= factor * w[mat + col * stride + c]
    if not abs(det) > SINGULAR:
        return False
    for i in range(n - 1, -1, -1):
        s = w[mat + i * stride + n]
        for j in range(i + 1, n):
            s -= w[mat + i * stride + j] * w[x + j]
        w[x + i] = s / w[mat + i * stride + i]
    return True


@_inner
def _generalized_place(w: NDArray[np.float64], n: int, segment_only: bool) -> float:
    """The cost of the best point in R^n for the merged quadric w[0:K] on the edge a–b (points at
    w[K:K+n], w[K+n:K+2n]); the point goes to w[K+2n:K+3n].  As :func:`qem_place`: the
    minimiser unless ill-conditioned, farther than FAR edge lengths from the midpoint or
    ``segment_only``; else the best point of the segment (both ends, the midpoint, the clamped
    1D minimum q(a + t d) = q(a) + 2 t g + t² h)."""
    K = generalized_size(n)
    a, b, x, y, d, mat = K, K + n, K + 2 * n, K + 3 * n, K + 4 * n, K + 5 * n
    if not segment_only and generalized_optimum(w, n, x, mat):
        far2 = 0.0
        length2 = 0.0
        for i in range(n):
            far2 += (w[x + i] - 0.5 * (w[a + i] + w[b + i])) ** 2
            length2 += (w[b + i] - w[a + i]) ** 2
        if far2 <= FAR * FAR * length2:
            return max(generalized_value(w, n, x), 0.0)
    best = generalized_value(w, n, a)
    _copy(w, a, x, n)
    cost = generalized_value(w, n, b)
    if cost < best:
        best = cost
        _copy(w, b, x, n)
    for i in range(n):
        w[y + i] = 0.5 * (w[a + i] + w[b + i])
        w[d + i] = w[b + i] - w[a + i]
    cost = generalized_value(w, n, y)
    if cost < best:
        best = cost
        _copy(w, y, x, n)
    t = n * (n + 1) // 2
    h = 0.0
    g = 0.0
    for i in range(n):
        ad = 0.0
        aa = w[t + i]
        for j in range(n):
            coefficient = w[_upper(n, i, j)]
            ad += coefficient * w[d + j]
            aa += coefficient * w[a + j]
        h += w[d + i] * ad
        g += w[d + i] * aa
    if h > 0.0:
        t1 = min(1.0, max(0.0, -g / h))
        for i in range(n):
            w[y + i] = w[a + i] + t1 * w[d + i]
        cost = generalized_value(w, n, y)
        if cost < best:
            best = cost
            _copy(w, y, x, n)
    return max(best, 0.0)


# ---------------------------------------------------------------------- Melax
@_small
def face_cross(he_to: NDArray[np.int32], he_next: NDArray[np.int32], points: NDArray[np.float64],
               g: int) -> tuple[float, float, float]:
    """(p_b − p_a) × (p_c − p_a) for the triangle a → b → c of half-edge g (a = its tail): twice the
    vector area."""
    a = he_to[g ^ 1]
    b = he_to[g]
    c = he_to[he_next[g]]
    ux, uy, uz = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
    vx, vy, vz = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@_inner
def _face_unit_normal(he_to: NDArray[np.int32], he_next: NDArray[np.int32], points: NDArray[np.float64],
                      g: int) -> tuple[float, float, float]:
    """Unit normal of the triangle of half-edge g (zero vector when degenerate)."""
    nx, ny, nz = face_cross(he_to, he_next, points, g)
    n = np.sqrt(nx * nx + ny * ny + nz * nz)
    if n > 0.0:
        return nx / n, ny / n, nz / n
    return 0.0, 0.0, 0.0


@_inner
def melax_curvature(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
                    vertex_he: NDArray[np.int32], points: NDArray[np.float64], h: int) -> float:
    """max_{f ∈ T_u} min_{g ∈ T_uv} (1 − n_f · n_g) / 2 for u = from(h), v = to(h).

    A boundary u on an interior edge counts 1 (the collapse would pull the boundary inwards).
    """
    fh = he_face[h]
    fo = he_face[h ^ 1]
    u = he_to[h ^ 1]
    if fh >= 0 and fo >= 0 and he_face[vertex_he[u]] < 0:
        return 1.0
    n1x = n1y = n1z = 0.0
    n2x = n2y = n2z = 0.0
    if fh >= 0:
        n1x, n1y, n1z = _face_unit_normal(he_to, he_next, points, h)
    if fo >= 0:
        n2x, n2y, n2z = _face_unit_normal(he_to, he_next, points, h ^ 1)
    curvature = 0.0
    g0 = vertex_he[u]
    g = g0
    while True:
        f = he_face[g]
        if f >= 0:
            nx, ny, nz = _face_unit_normal(he_to, he_next, points, g)
            smallest = 1.0
            if fh >= 0:
                smallest = min(smallest, 0.5 * (1.0 - (nx * n1x + ny * n1y + nz * n1z)))
            if fo >= 0:
                smallest = min(smallest, 0.5 * (1.0 - (nx * n2x + ny * n2y + nz * n2z)))
            curvature = max(curvature, smallest)
        g = he_next[g ^ 1]
        if g == g0:
            break
    return curvature


# ---------------------------------------------------------------------- one edge
# Seams: ``seams`` (uint8) holds one code per edge slot, then one flag per vertex slot (1: the
# vertex has seam edges); empty without seams.
NOT_SEAM = 0
SEAM = 1
"""A seam edge that is a chord of the input seam (an end moved, or it joins vertices that were
not neighbours on the input seam): a collapse along it keeps one of its ends."""
SEAM_SEGMENT = 2
"""A seam edge that is still a segment of the input seam between its input ends: a collapse
along it is placed at the best point of the segment."""


@_inner
def merges_seam(he_next: NDArray[np.int32], he_face: NDArray[np.int32], seams: NDArray[np.uint8], h: int) -> bool:
    """Collapsing h (from(h) removed) deletes a seam edge besides its own: a side of a triangle
    beside h at from(h) (the collapse merges it into the side at to(h)).  PMP's feature rule."""
    if he_face[h] >= 0 and seams[he_next[he_next[h]] >> 1] != NOT_SEAM:
        return True
    merges: bool = he_face[h ^ 1] >= 0 and seams[he_next[h ^ 1] >> 1] != NOT_SEAM
    return merges


@_inner
def edge_cost(e: int, he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
              vertex_he: NDArray[np.int32], points: NDArray[np.float64], locked_vertex: NDArray[np.bool_],
              locked_edge: NDArray[np.bool_], quadrics: NDArray[np.float64] | None,
              attribute_quadrics: NDArray[np.float64] | None, ring: NDArray[np.float64] | None, melax: bool | None,
              merged: NDArray[np.float64], place: NDArray[np.float64], best_h: NDArray[np.int32],
              seams: NDArray[np.uint8] | None) -> float:
    """Cost of collapsing edge e (inf when it cannot be collapsed); writes place[e] and best_h[e].

    The cost is chosen by its data: ``quadrics`` (QEM), ``attribute_quadrics`` (the attribute
    quadric), ``ring`` (the 1-ring sums) or ``melax`` (True: Melax's cost, which carries no
    vertex data) is given and the others are None; all None: the edge length.  numba drops the
    branches of a None argument before typing them, so an engine compiles only the cost it
    runs.  ``merged`` is a scratch buffer for the summed quadric / ring data (10 floats, or
    ``generalized_scratch(n)`` for the attribute quadric).  The state's arrays are passed one by
    one: a call taking the whole state marshals all of its arrays, which cost more than the QEM
    solve itself in the re-costing loop.

    Seams (``seams``: None, or the codes of the edge slots then the flags of the vertex slots,
    which start at ``len(best_h)``, the number of edge slots; empty when there are none): a
    seam vertex is removed only along a seam edge (PMP's feature rule), and not when the
    collapse would delete another seam edge (:func:`merges_seam`); across a non-seam edge it is
    kept where it is, like a locked vertex.  A collapse along a seam edge stays on the input
    seam: at the best point of the segment for a ``SEAM_SEGMENT``, at the cheaper end for a
    ``SEAM`` (a chord).
    """
    h = 2 * e
    a = he_to[h + 1]  # from(2e)
    b = he_to[h]      # to(2e)
    if locked_edge[e]:
        return np.inf
    lock_a = locked_vertex[a]
    lock_b = locked_vertex[b]
    along = False
    chord = False
    if seams is not None and len(seams) > 0:
        code = seams[e]
        along = code != NOT_SEAM
        if along:
            lock_a = lock_a or merges_seam(he_next, he_face, seams, h)
            lock_b = lock_b or merges_seam(he_next, he_face, seams, h + 1)
            chord = code == SEAM and not lock_a and not lock_b
        else:
            lock_a = lock_a or seams[len(best_h) + a] != 0
            lock_b = lock_b or seams[len(best_h) + b] != 0
    if lock_a and lock_b:
        return np.inf
    cost: float
    if quadrics is not None:
        cost = _qem_cost(e, h, a, b, lock_a, lock_b, along, chord, points, quadrics, merged, place, best_h)
        return cost
    if attribute_quadrics is not None:
        cost = _attribute_cost(e, h, a, b, lock_a, lock_b, along, chord, points, attribute_quadrics, merged, place,
                               best_h)
        return cost
    if ring is not None:
        cost = _ring_cost(e, h, a, b, lock_a, lock_b, along, chord, points, ring, merged, place, best_h)
        return cost
    if melax is not None:
        cost = _melax_cost(e, h, a, b, lock_a, lock_b, he_to, he_next, he_face, vertex_he, points, place, best_h)
        return cost
    cost = _length_cost(e, h, a, b, lock_a, lock_b, chord, points, place, best_h)
    return cost


# Symmetric costs (all but Melax's): the placement does not depend on the direction; a locked end
# is kept (and on a chord of a seam the cheaper end).
@_small
def _length_cost(e: int, h: int, a: int, b: int, lock_a: bool, lock_b: bool, chord: bool, points: NDArray[np.float64],
                 place: NDArray[np.float64], best_h: NDArray[np.int32]) -> float:
    """The edge length, collapsed to the midpoint."""
    ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
    bx, by, bz = points[b, 0], points[b, 1], points[b, 2]
    lock_b = lock_b or chord
    best_h[e] = h + 1 if lock_a else h
    if lock_a:
        x, y, z = ax, ay, az
    elif lock_b:
        x, y, z = bx, by, bz
    else:
        x, y, z = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
    place[e, 0], place[e, 1], place[e, 2] = x, y, z
    length: float = np.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    return length


@_small
def _melax_cost(e: int, h: int, a: int, b: int, lock_a: bool, lock_b: bool, he_to: NDArray[np.int32],
                he_next: NDArray[np.int32], he_face: NDArray[np.int32], vertex_he: NDArray[np.int32],
                points: NDArray[np.float64], place: NDArray[np.float64], best_h: NDArray[np.int32]) -> float:
    """Melax's cost in the cheaper direction: a half-edge collapse, the kept end stays where it is."""
    ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
    bx, by, bz = points[b, 0], points[b, 1], points[b, 2]
    length = np.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    c_ab = np.inf if lock_a else length * melax_curvature(he_to, he_next, he_face, vertex_he, points, h)      # a removed, b kept
    c_ba = np.inf if lock_b else length * melax_curvature(he_to, he_next, he_face, vertex_he, points, h + 1)  # b removed, a kept
    if c_ab <= c_ba:
        best_h[e] = h
        place[e, 0], place[e, 1], place[e, 2] = bx, by, bz
        return c_ab
    best_h[e] = h + 1
    place[e, 0], place[e, 1], place[e, 2] = ax, ay, az
    return c_ba


@_small
def _qem_cost(e: int, h: int, a: int, b: int, lock_a: bool, lock_b: bool, along: bool, chord: bool,
              points: NDArray[np.float64], quadrics: NDArray[np.float64], merged: NDArray[np.float64],
              place: NDArray[np.float64], best_h: NDArray[np.int32]) -> float:
    """The QEM cost of the merged quadric at the optimal point (on the segment along a seam)."""
    ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
    bx, by, bz = points[b, 0], points[b, 1], points[b, 2]
    for k in range(10):
        merged[k] = quadrics[a, k] + quadrics[b, k]
    if chord:
        lock_a = quadric_value(merged, ax, ay, az) <= quadric_value(merged, bx, by, bz)
    best_h[e] = h + 1 if lock_a else h
    if lock_a:
        x, y, z = ax, ay, az
        c = max(quadric_value(merged, x, y, z), 0.0)
    elif lock_b or chord:
        x, y, z = bx, by, bz
        c = max(quadric_value(merged, x, y, z), 0.0)
    else:
        c, x, y, z = qem_place(merged, ax, ay, az, bx, by, bz, along)
    place[e, 0], place[e, 1], place[e, 2] = x, y, z
    return c


@_small
def _ring_cost(e: int, h: int, a: int, b: int, lock_a: bool, lock_b: bool, along: bool, chord: bool,
               points: NDArray[np.float64], ring: NDArray[np.float64], merged: NDArray[np.float64],
               place: NDArray[np.float64], best_h: NDArray[np.int32]) -> float:
    """The 1-ring distance from the merged sums (n, Σx, Σy, Σz, Σ|v|²):
    d(v) = n|v|² − 2v·Σv_i + Σ|v_i|² = n|v − centroid|² + const, at the merged centroid."""
    ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
    bx, by, bz = points[b, 0], points[b, 1], points[b, 2]
    for k in range(5):
        merged[k] = ring[a, k] + ring[b, k]
    n = merged[0]
    cx, cy, cz = merged[1] / n, merged[2] / n, merged[3] / n
    if chord:
        lock_a = (ax - cx) ** 2 + (ay - cy) ** 2 + (az - cz) ** 2 <= (bx - cx) ** 2 + (by - cy) ** 2 + (bz - cz) ** 2
    best_h[e] = h + 1 if lock_a else h
    if lock_a:
        x, y, z = ax, ay, az
    elif lock_b or chord:
        x, y, z = bx, by, bz
    elif along:  # the best point of the segment: the clamped projection of the centroid
        dx, dy, dz = bx - ax, by - ay, bz - az
        length2 = dx * dx + dy * dy + dz * dz
        t = ((cx - ax) * dx + (cy - ay) * dy + (cz - az) * dz) / length2 if length2 > 0.0 else 0.0
        t = min(1.0, max(0.0, t))
        x, y, z = ax + t * dx, ay + t * dy, az + t * dz
    else:
        x, y, z = cx, cy, cz
    place[e, 0], place[e, 1], place[e, 2] = x, y, z
    c = n * (x * x + y * y + z * z) - 2.0 * (x * merged[1] + y * merged[2] + z * merged[3]) + merged[4]
    return max(c, 0.0)


@_small
def _attribute_cost(e: int, h: int, a: int, b: int, lock_a: bool, lock_b: bool, along: bool, chord: bool,
                    points: NDArray[np.float64], quadrics: NDArray[np.float64], merged: NDArray[np.float64],
                    place: NDArray[np.float64], best_h: NDArray[np.int32]) -> float:
    """The attribute quadric's cost of edge e = (a, b) = edge of h; place[e, :n] gets the point in
    R^n (position, then the scaled attributes)."""
    m = attribute_columns(quadrics.shape[1])
    n = 3 + m
    size = generalized_size(n)
    for k in range(size):
        merged[k] = quadrics[a, k] + quadrics[b, k]
    pa, pb, x = size, size + n, size + 2 * n
    for i in range(3):
        merged[pa + i] = points[a, i]
        merged[pb + i] = points[b, i]
    for i in range(m):
        merged[pa + 3 + i] = quadrics[a, size + i]
        merged[pb + 3 + i] = quadrics[b, size + i]
    if chord:
        lock_a = generalized_value(merged, n, pa) <= generalized_value(merged, n, pb)
        lock_b = not lock_a
    best_h[e] = h + 1 if lock_a else h
    if lock_a or lock_b:
        _copy(merged, pa if lock_a else pb, x, n)
        c = max(generalized_value(merged, n, x), 0.0)
    else:
        c = _generalized_place(merged, n, along)
    for i in range(n):
        place[e, i] = merged[x + i]
    return c
