"""Collapse costs and placements for the decimation engine (numba, inner kernels).

Four cost codes share one engine (:mod:`._engine`):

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

A locked endpoint (``state.locked_vertex``) must stay where it is: the placement is then that
endpoint, and the collapse direction removes the other one.
"""

from __future__ import annotations

import numpy as np

from .._numba import kernel

_inner = kernel(inner=True, refcount=False)

COST_QEM = 0
COST_LENGTH = 1
COST_MELAX = 2
COST_RING = 3
COSTS = {"qem": COST_QEM, "length": COST_LENGTH, "melax": COST_MELAX, "ring": COST_RING}

SINGULAR = 1e-10
"""The 3×3 QEM system counts as ill-conditioned when |det A| ≤ SINGULAR × max|A_ij|³."""

FAR = 2.0
"""An optimal QEM point farther than FAR × the edge length from the edge midpoint is not trusted
(nearly flat regions put it far along the tangent); the segment fallback is used instead."""


# ---------------------------------------------------------------------- quadrics
@_inner
def add_plane(q, v, a, b, c, d, w):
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
def vertex_quadrics(he_to, he_next, he_face, face_he, face_deleted, edge_deleted, points, n_faces, n_edges,
                    area_weighted, boundary_planes, boundary_weight, quadrics):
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
            continue
        nx, ny, nz = nx / length, ny / length, nz / length
        d = -(nx * points[a, 0] + ny * points[a, 1] + nz * points[a, 2])
        w = boundary_weight
        if area_weighted:
            w *= ex * ex + ey * ey + ez * ez
        add_plane(quadrics, a, nx, ny, nz, d, w)
        add_plane(quadrics, b, nx, ny, nz, d, w)


@_inner
def quadric_value(q, x, y, z):
    """vᵀ Q v for v = (x, y, z, 1); Q given as its 10 upper-triangle entries."""
    return (q[0] * x * x + 2.0 * q[1] * x * y + 2.0 * q[2] * x * z + 2.0 * q[3] * x
            + q[4] * y * y + 2.0 * q[5] * y * z + 2.0 * q[6] * y
            + q[7] * z * z + 2.0 * q[8] * z + q[9])


@_inner
def quadric_optimum(q):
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
def _qem_place(q, ax, ay, az, bx, by, bz):
    """(cost, x, y, z) of the best QEM point for the merged quadric q on the edge a–b."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    mx, my, mz = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
    length2 = dx * dx + dy * dy + dz * dz
    ok, x, y, z = quadric_optimum(q)
    if ok:
        far2 = (x - mx) ** 2 + (y - my) ** 2 + (z - mz) ** 2
        if far2 <= FAR * FAR * length2:
            return max(quadric_value(q, x, y, z), 0.0), x, y, z
    # Best point of the segment: q(a + t d) = q(a) + 2 t g + t² h.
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


# ---------------------------------------------------------------------- Melax
@_inner
def face_cross(he_to, he_next, points, g):
    """(p_b − p_a) × (p_c − p_a) for the triangle a → b → c of half-edge g (a = its tail): twice the
    vector area."""
    a = he_to[g ^ 1]
    b = he_to[g]
    c = he_to[he_next[g]]
    ux, uy, uz = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
    vx, vy, vz = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@_inner
def _face_unit_normal(he_to, he_next, points, g):
    """Unit normal of the triangle of half-edge g (zero vector when degenerate)."""
    nx, ny, nz = face_cross(he_to, he_next, points, g)
    n = np.sqrt(nx * nx + ny * ny + nz * nz)
    if n > 0.0:
        return nx / n, ny / n, nz / n
    return 0.0, 0.0, 0.0


@_inner
def melax_curvature(he_to, he_next, he_face, vertex_he, points, h):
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
@_inner
def edge_cost(cost_code, e, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge, quadrics, ring,
              merged, place, best_h):
    """Cost of collapsing edge e (inf when it cannot be collapsed); writes place[e] and best_h[e].

    ``merged`` is a (10,) scratch buffer for the summed quadric / ring data.  The state's arrays
    are passed one by one: a call taking the whole state marshals all of its arrays, which
    cost more than the QEM solve itself in the re-costing loop.
    """
    h = 2 * e
    a = he_to[h + 1]  # from(2e)
    b = he_to[h]      # to(2e)
    if locked_edge[e]:
        return np.inf
    lock_a = locked_vertex[a]
    lock_b = locked_vertex[b]
    if lock_a and lock_b:
        return np.inf
    ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
    bx, by, bz = points[b, 0], points[b, 1], points[b, 2]
    if cost_code == COST_MELAX:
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
    # Symmetric costs: the placement does not depend on the direction; a locked endpoint is kept.
    best_h[e] = h + 1 if lock_a else h
    if cost_code == COST_LENGTH:
        if lock_a:
            x, y, z = ax, ay, az
        elif lock_b:
            x, y, z = bx, by, bz
        else:
            x, y, z = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
        place[e, 0], place[e, 1], place[e, 2] = x, y, z
        return np.sqrt((bx - ax) ** 2 + (by - ay) ** 2 + (bz - az) ** 2)
    if cost_code == COST_QEM:
        for k in range(10):
            merged[k] = quadrics[a, k] + quadrics[b, k]
        if lock_a:
            x, y, z = ax, ay, az
            c = max(quadric_value(merged, x, y, z), 0.0)
        elif lock_b:
            x, y, z = bx, by, bz
            c = max(quadric_value(merged, x, y, z), 0.0)
        else:
            c, x, y, z = _qem_place(merged, ax, ay, az, bx, by, bz)
        place[e, 0], place[e, 1], place[e, 2] = x, y, z
        return c
    # COST_RING: (n, Σx, Σy, Σz, Σ|v|²)
    for k in range(5):
        merged[k] = ring[a, k] + ring[b, k]
    n = merged[0]
    if lock_a:
        x, y, z = ax, ay, az
    elif lock_b:
        x, y, z = bx, by, bz
    else:
        x, y, z = merged[1] / n, merged[2] / n, merged[3] / n
    place[e, 0], place[e, 1], place[e, 2] = x, y, z
    c = n * (x * x + y * y + z * z) - 2.0 * (x * merged[1] + y * merged[2] + z * merged[3]) + merged[4]
    return max(c, 0.0)
