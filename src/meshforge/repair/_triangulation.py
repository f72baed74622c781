"""Minimum-weight triangulation of a closed 3-D polygon by dynamic programming (Liepa 2003).

The weight of a triangulation is the pair (largest dihedral angle, total area), compared
lexicographically: the triangulation with the smallest worst dihedral angle between adjacent
triangles (and between a triangle and the surface across a polygon edge), and among those the
one of least area.  Over sub-polygons v_i … v_k (Barequet & Sharir 1995, Liepa 2003):

    W(i, i+1) = (0, 0)
    W(i, k)   = min over i < m < k of  W(i, m) ⊕ W(m, k) ⊕ Ω(v_i, v_m, v_k)

where (a₁, A₁) ⊕ (a₂, A₂) = (max(a₁, a₂), A₁ + A₂), Ω(v_i, v_m, v_k) is (the largest angle
between the normal of triangle (v_i, v_m, v_k) and those of its neighbours — the triangles
λ(i, m), λ(m, k) chosen for the sub-polygons, or the given surface normal across a polygon
edge — , its area), and λ(i, k) = the minimising m.  O(n³) time, O(n²) memory; the answer
W(0, n−1) has n − 2 triangles.

P. Liepa, "Filling Holes in Meshes", Eurographics Symposium on Geometry Processing 2003;
G. Barequet, M. Sharir, "Filling gaps in the boundary of a polyhedron", CAGD 12(2), 1995.
"""

from __future__ import annotations

import math

import numpy as np

from .._numba import kernel
from ..errors import ParameterError

__all__ = ["minimum_weight_triangulation", "ANGLE_TIE"]

ANGLE_TIE = 1e-9
"""Dihedral angles (radians) closer than this count as equal, so that the area decides: rounding
makes the angles of a flat patch differ by ~1e-16, not by 0."""

# the weight of an impossible sub-polygon (an edge that would exist twice): CGAL's sentinel
_NO_TRIANGULATION = np.inf


def minimum_weight_triangulation(points, *, edge_normals=None, forbidden=None):
    """Triangles (n−2, 3) of the minimum (max dihedral, area) triangulation of a closed polygon.

    Formula and citation in the module docstring.  Triangles (i, m, k) have i < m < k, so they
    run the way the polygon does: their normals point to the side from which the polygon turns
    counter-clockwise.

    Parameters
    ----------
    points : (n, 3) float
        The polygon's corners in order (n ≥ 3); the last joins the first.
    edge_normals : (n, 3) float, optional
        Row j: the unit normal of the surface beyond polygon edge (j, j+1 mod n), which a
        triangle on that edge is compared with (zeros: nothing beyond).  For a hole, the face
        across each boundary edge.
    forbidden : (n, n) bool, optional
        Diagonals (i, k) that must not be used (edges that exist in the mesh already, which
        would become non-manifold).

    Returns
    -------
    (triangles, max_angle, area)
        ``triangles`` int32 (n−2, 3) corner positions, or None when every triangulation uses a
        forbidden diagonal; ``max_angle`` in radians.
    """
    p = np.ascontiguousarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 3:
        raise ParameterError(f"points must be an (n, 3) array with n >= 3, got shape {p.shape}")
    n = len(p)
    normals = np.zeros((n, 3)) if edge_normals is None else np.ascontiguousarray(edge_normals, dtype=np.float64)
    if normals.shape != (n, 3):
        raise ParameterError(f"edge_normals must have shape ({n}, 3), got {normals.shape}")
    blocked = np.zeros((n, n), np.bool_) if forbidden is None else np.ascontiguousarray(forbidden, dtype=np.bool_)
    if blocked.shape != (n, n):
        raise ParameterError(f"forbidden must have shape ({n}, {n}), got {blocked.shape}")
    triangles = np.empty((n - 2, 3), np.int32)
    weight = np.empty(2)
    ok = _liepa_dp(p, normals, blocked, ANGLE_TIE, triangles, weight)
    if not ok:
        return None, math.inf, math.inf
    return triangles, float(weight[0]), float(weight[1])


# ---------------------------------------------------------------------------------------- kernels
@kernel(inner=True)
def _normal(p, a, b, c):
    ux, uy, uz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    vx, vy, vz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@kernel(inner=True)
def _dihedral(ax, ay, az, bx, by, bz):
    """atan2(|a × b|, a · b): the angle between the normals; π when either is zero (degenerate)."""
    cx, cy, cz = ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx
    s = math.sqrt(cx * cx + cy * cy + cz * cz)
    d = ax * bx + ay * by + az * bz
    if s == 0.0 and d <= 0.0:
        return math.pi
    return math.atan2(s, d)


@kernel
def _liepa_dp(p, edge_normals, forbidden, tie, triangles, weight):
    """The DP of the module docstring; writes the triangles and (angle, area); False if impossible."""
    n = p.shape[0]
    angle = np.full((n, n), np.inf)
    area = np.full((n, n), np.inf)
    best_m = np.full((n, n), -1, np.int32)
    for i in range(n - 1):
        angle[i, i + 1] = 0.0
        area[i, i + 1] = 0.0
    for gap in range(2, n):
        for i in range(n - gap):
            k = i + gap
            closing = i == 0 and k == n - 1
            if forbidden[i, k] and not closing:
                continue
            best_a = np.inf
            best_s = np.inf
            chosen = -1
            for m in range(i + 1, k):
                if angle[i, m] == np.inf or angle[m, k] == np.inf:
                    continue
                nx, ny, nz = _normal(p, i, m, k)
                s = 0.5 * math.sqrt(nx * nx + ny * ny + nz * nz)
                a = max(angle[i, m], angle[m, k])
                if m == i + 1:
                    ex, ey, ez = edge_normals[i, 0], edge_normals[i, 1], edge_normals[i, 2]
                else:
                    ex, ey, ez = _normal(p, i, best_m[i, m], m)
                if ex != 0.0 or ey != 0.0 or ez != 0.0:
                    a = max(a, _dihedral(nx, ny, nz, ex, ey, ez))
                if k == m + 1:
                    ex, ey, ez = edge_normals[m, 0], edge_normals[m, 1], edge_normals[m, 2]
                else:
                    ex, ey, ez = _normal(p, m, best_m[m, k], k)
                if ex != 0.0 or ey != 0.0 or ez != 0.0:
                    a = max(a, _dihedral(nx, ny, nz, ex, ey, ez))
                if closing:
                    ex, ey, ez = edge_normals[n - 1, 0], edge_normals[n - 1, 1], edge_normals[n - 1, 2]
                    if ex != 0.0 or ey != 0.0 or ez != 0.0:
                        a = max(a, _dihedral(nx, ny, nz, ex, ey, ez))
                if s == 0.0:
                    a = math.pi  # a degenerate triangle has no normal: the worst angle
                s += area[i, m] + area[m, k]
                if a < best_a - tie or (a <= best_a + tie and s < best_s):
                    best_a = a
                    best_s = s
                    chosen = m
            if chosen >= 0:
                angle[i, k] = best_a
                area[i, k] = best_s
                best_m[i, k] = chosen
    if best_m[0, n - 1] < 0:
        return False
    weight[0] = angle[0, n - 1]
    weight[1] = area[0, n - 1]
    stack = np.empty((n, 2), np.int32)
    stack[0, 0] = 0
    stack[0, 1] = n - 1
    top = 1
    written = 0
    while top > 0:
        top -= 1
        i = stack[top, 0]
        k = stack[top, 1]
        m = best_m[i, k]
        triangles[written, 0] = i
        triangles[written, 1] = m
        triangles[written, 2] = k
        written += 1
        if m - i >= 2:
            stack[top, 0] = i
            stack[top, 1] = m
            top += 1
        if k - m >= 2:
            stack[top, 0] = m
            stack[top, 1] = k
            top += 1
    return True
