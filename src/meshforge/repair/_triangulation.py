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

Liepa's DP is not exact for this weight: the angle between triangle (v_i, v_m, v_k) and its
parent across (v_i, v_k) is decided after λ(i, k) was chosen without it, and the lexicographic
sum is not monotone (a smaller angle may carry a larger area).  Up to :data:`EXACT_LIMIT`
corners the programme therefore runs over triples instead — the triangulations of v_i … v_k
whose triangle on (v_i, v_k) is (v_i, v_m, v_k) — in two passes: the least reachable largest
angle a* (a bottleneck programme, exact), then the least area among the triangulations whose
every angle is ≤ a*.  That is the lexicographic minimum over all Catalan(n−2)
triangulations, in O(n⁴) time and O(n³) memory; above the limit Liepa's O(n³) programme runs.

P. Liepa, "Filling Holes in Meshes", Eurographics Symposium on Geometry Processing 2003;
G. Barequet, M. Sharir, "Filling gaps in the boundary of a polyhedron", CAGD 12(2), 1995.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._numba import kernel
from ..errors import ParameterError

__all__ = ["minimum_weight_triangulation", "ANGLE_TIE", "EXACT_LIMIT"]

EXACT_LIMIT = 50
"""Polygons of at most this many corners get the exact (O(n⁴)) minimum; longer ones Liepa's DP."""

ANGLE_TIE = 1e-9
"""Dihedral angles closer than this (radians; relatively, in Liepa's programme) count as equal,
so that the area decides: rounding makes the angles of a flat patch differ by ~1e-16, not by 0."""


def minimum_weight_triangulation(points: ArrayLike, *, edge_normals: ArrayLike | None = None,
                                 forbidden: ArrayLike | None = None,
                                 exact: bool | None = None) -> tuple[NDArray[np.int32] | None, float, float]:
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
    exact : bool, optional
        The exact minimum (O(n⁴) time, O(n³) memory) or Liepa's programme (O(n³), O(n²)).
        Default: exact up to :data:`EXACT_LIMIT` corners.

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
    exact = n <= EXACT_LIMIT if exact is None else bool(exact)
    ok = (_exact_dp if exact else _liepa_dp)(p, normals, blocked, ANGLE_TIE, triangles, weight)
    if not ok:
        return None, math.inf, math.inf
    return triangles, float(weight[0]), float(weight[1])


# ---------------------------------------------------------------------------------------- kernels
@kernel(inner=True)
def _normal(p: NDArray[np.float64], a: int, b: int, c: int) -> tuple[float, float, float]:
    ux, uy, uz = p[b, 0] - p[a, 0], p[b, 1] - p[a, 1], p[b, 2] - p[a, 2]
    vx, vy, vz = p[c, 0] - p[a, 0], p[c, 1] - p[a, 1], p[c, 2] - p[a, 2]
    return uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx


@kernel
def _liepa_dp(p: NDArray[np.float64], edge_normals: NDArray[np.float64], forbidden: NDArray[np.bool_], tie: float, triangles: NDArray[np.int32], weight: NDArray[np.float64]) -> bool:
    """Liepa's O(n³) programme of the module docstring; writes the triangles and (angle, area);
    False if impossible.  Angles are compared as spreads |n₁ − n₂|² of unit normals (monotone),
    and the unit normal of the triangle chosen for each pair (i, k) is kept for its parent.  Every
    table is kept twice, as [i, k] and as [k, i], so that the inner loop over m reads rows [i, m]
    and [k, m]: contiguous memory (3-4x faster than reading the column [m, k])."""
    n = p.shape[0]
    spread = np.full((n, n), np.inf)
    area = np.full((n, n), np.inf)
    best_m = np.full((n, n), -1, np.int32)
    chosen_normal = np.zeros((n, n, 3))  # symmetric: [i, k] and [k, i] hold the same values
    en = np.zeros((n, 3))
    for j in range(n):
        length = math.sqrt(edge_normals[j, 0] ** 2 + edge_normals[j, 1] ** 2 + edge_normals[j, 2] ** 2)
        if length > 0.0:
            for c in range(3):
                en[j, c] = edge_normals[j, c] / length
    for i in range(n - 1):
        spread[i, i + 1] = spread[i + 1, i] = 0.0
        area[i, i + 1] = area[i + 1, i] = 0.0
    for gap in range(2, n):
        for i in range(n - gap):
            k = i + gap
            closing = i == 0 and k == n - 1
            if forbidden[i, k] and not closing:
                continue
            best_s = np.inf
            best_a = np.inf
            chosen = -1
            bx = by = bz = 0.0
            for m in range(i + 1, k):
                if spread[i, m] == np.inf or spread[k, m] == np.inf:
                    continue
                nx, ny, nz = _normal(p, i, m, k)
                length = math.sqrt(nx * nx + ny * ny + nz * nz)
                a = 0.5 * length
                if length > 0.0:
                    nx /= length
                    ny /= length
                    nz /= length
                    w = max(spread[i, m], spread[k, m])
                    if m == i + 1:
                        w = max(w, _unit_spread(nx, ny, nz, en[i, 0], en[i, 1], en[i, 2]))
                    else:
                        w = max(w, _unit_spread(nx, ny, nz, chosen_normal[i, m, 0], chosen_normal[i, m, 1],
                                                chosen_normal[i, m, 2]))
                    if k == m + 1:
                        w = max(w, _unit_spread(nx, ny, nz, en[m, 0], en[m, 1], en[m, 2]))
                    else:
                        w = max(w, _unit_spread(nx, ny, nz, chosen_normal[k, m, 0], chosen_normal[k, m, 1],
                                                chosen_normal[k, m, 2]))
                    if closing:
                        w = max(w, _unit_spread(nx, ny, nz, en[n - 1, 0], en[n - 1, 1], en[n - 1, 2]))
                else:
                    w = 4.0  # a degenerate triangle has no normal: the worst angle
                a += area[i, m] + area[k, m]
                band = tie * max(w, best_s) + tie * tie
                if w < best_s - band or (w <= best_s + band and a < best_a):
                    best_s = w
                    best_a = a
                    chosen = m
                    bx, by, bz = nx, ny, nz
            if chosen >= 0:
                spread[i, k] = spread[k, i] = best_s
                area[i, k] = area[k, i] = best_a
                best_m[i, k] = chosen
                chosen_normal[i, k, 0] = chosen_normal[k, i, 0] = bx
                chosen_normal[i, k, 1] = chosen_normal[k, i, 1] = by
                chosen_normal[i, k, 2] = chosen_normal[k, i, 2] = bz
    if best_m[0, n - 1] < 0:
        return False
    weight[0] = 2.0 * math.asin(min(1.0, 0.5 * math.sqrt(spread[0, n - 1])))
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


@kernel(inner=True)
def _unit_spread(ax: float, ay: float, az: float, bx: float, by: float, bz: float) -> float:
    """|a − b|² for a unit normal a and a unit normal or zero b (0: nothing to compare with)."""
    if bx == 0.0 and by == 0.0 and bz == 0.0:
        return 0.0
    dx, dy, dz = ax - bx, ay - by, az - bz
    spread: float = dx * dx + dy * dy + dz * dz
    return spread


@kernel(inner=True)
def _spread(normals: NDArray[np.float64], s: int, t: int) -> float:
    """|n_s − n_t|² of unit normals = 4 sin²(θ/2): monotone in their angle θ and accurate near 0;
    4 (the largest) when either is zero (a degenerate triangle)."""
    ax, ay, az = normals[s, 0], normals[s, 1], normals[s, 2]
    bx, by, bz = normals[t, 0], normals[t, 1], normals[t, 2]
    if (ax == 0.0 and ay == 0.0 and az == 0.0) or (bx == 0.0 and by == 0.0 and bz == 0.0):
        return 4.0
    dx, dy, dz = ax - bx, ay - by, az - bz
    spread: float = dx * dx + dy * dy + dz * dz
    return spread


@kernel(inner=True)
def _spread_to(normals: NDArray[np.float64], s: int, ex: float, ey: float, ez: float) -> float:
    """:func:`_spread` against a given unit normal (0 when it is zero: nothing beyond the edge)."""
    if ex == 0.0 and ey == 0.0 and ez == 0.0:
        return 0.0
    ax, ay, az = normals[s, 0], normals[s, 1], normals[s, 2]
    if ax == 0.0 and ay == 0.0 and az == 0.0:
        return 4.0
    dx, dy, dz = ax - ex, ay - ey, az - ez
    spread: float = dx * dx + dy * dy + dz * dz
    return spread


@kernel(inner=True)
def _least_bottleneck(bottleneck: NDArray[np.float64], normals: NDArray[np.float64], s: int, first: int, count: int) -> float:
    """min over the sub-polygon's apex states t = first … first + count − 1 of
    max(bottleneck[t], spread between triangle s and triangle t)."""
    best = np.inf
    for t in range(first, first + count):
        best = min(best, max(bottleneck[t], _spread(normals, s, t)))
    return best


@kernel(inner=True)
def _least_area(best_area: NDArray[np.float64], normals: NDArray[np.float64], s: int, first: int, count: int,
                limit: float) -> tuple[float, int]:
    """(least area, offset of its state) over the apex states t = first … first + count − 1 whose
    triangle meets triangle s within the spread limit; (inf, −1) when none does."""
    least = np.inf
    at = -1
    for t in range(first, first + count):
        if best_area[t] < least and _spread(normals, s, t) <= limit:
            least = best_area[t]
            at = t - first
    return least, at


@kernel
def _exact_dp(p: NDArray[np.float64], edge_normals: NDArray[np.float64], forbidden: NDArray[np.bool_], tie: float, triangles: NDArray[np.int32], weight: NDArray[np.float64]) -> bool:
    """The exact two-pass programme over (i, k, apex m) of the module docstring."""
    n = p.shape[0]
    base = np.full((n, n), -1, np.int64)
    total = 0
    for i in range(n):
        for k in range(i + 2, n):
            base[i, k] = total
            total += k - i - 1
    normals = np.zeros((total, 3))
    area = np.zeros(total)
    local = np.zeros(total)
    en = np.zeros((n, 3))
    for j in range(n):
        length = math.sqrt(edge_normals[j, 0] ** 2 + edge_normals[j, 1] ** 2 + edge_normals[j, 2] ** 2)
        if length > 0.0:
            for c in range(3):
                en[j, c] = edge_normals[j, c] / length
    for i in range(n):
        for k in range(i + 2, n):
            for m in range(i + 1, k):
                s = base[i, k] + m - i - 1
                nx, ny, nz = _normal(p, i, m, k)
                length = math.sqrt(nx * nx + ny * ny + nz * nz)
                area[s] = 0.5 * length
                if length > 0.0:
                    normals[s, 0] = nx / length
                    normals[s, 1] = ny / length
                    normals[s, 2] = nz / length
                worst = 0.0 if length > 0.0 else 4.0
                if m == i + 1:
                    worst = max(worst, _spread_to(normals, s, en[i, 0], en[i, 1], en[i, 2]))
                if k == m + 1:
                    worst = max(worst, _spread_to(normals, s, en[m, 0], en[m, 1], en[m, 2]))
                if i == 0 and k == n - 1:
                    worst = max(worst, _spread_to(normals, s, en[n - 1, 0], en[n - 1, 1], en[n - 1, 2]))
                local[s] = worst
    # pass 1: the least reachable largest spread (bottleneck), per (i, k, apex)
    bottleneck = np.full(total, np.inf)
    for gap in range(2, n):
        for i in range(n - gap):
            k = i + gap
            if forbidden[i, k] and not (i == 0 and k == n - 1):
                continue
            for m in range(i + 1, k):
                s = base[i, k] + m - i - 1
                b = local[s]
                if m > i + 1:
                    b = max(b, _least_bottleneck(bottleneck, normals, s, base[i, m], m - i - 1))
                if k > m + 1:
                    b = max(b, _least_bottleneck(bottleneck, normals, s, base[m, k], k - m - 1))
                bottleneck[s] = b
    least = np.inf
    for m in range(1, n - 1):
        least = min(least, bottleneck[base[0, n - 1] + m - 1])
    if least == np.inf:
        return False
    angle = 2.0 * math.asin(min(1.0, 0.5 * math.sqrt(least)))
    # ties: spreads within the angle tolerance of the bottleneck count as equal
    limit = 4.0 * math.sin(0.5 * (angle + tie)) ** 2 if angle + tie < math.pi else np.inf
    # pass 2: the least area among the triangulations within the limit
    best_area = np.full(total, np.inf)
    left = np.full(total, -1, np.int32)
    right = np.full(total, -1, np.int32)
    for gap in range(2, n):
        for i in range(n - gap):
            k = i + gap
            if forbidden[i, k] and not (i == 0 and k == n - 1):
                continue
            for m in range(i + 1, k):
                s = base[i, k] + m - i - 1
                if local[s] > limit:
                    continue
                a_left = 0.0
                if m > i + 1:
                    a_left, at = _least_area(best_area, normals, s, base[i, m], m - i - 1, limit)
                    left[s] = i + 1 + at
                a_right = 0.0
                if k > m + 1:
                    a_right, at = _least_area(best_area, normals, s, base[m, k], k - m - 1, limit)
                    right[s] = m + 1 + at
                best_area[s] = area[s] + a_left + a_right
    chosen = -1
    least_area = np.inf
    for m in range(1, n - 1):
        s = base[0, n - 1] + m - 1
        if best_area[s] < least_area:
            least_area = best_area[s]
            chosen = m
    if chosen < 0:
        return False
    weight[0] = angle
    weight[1] = least_area
    stack = np.empty((n, 3), np.int64)
    stack[0, 0] = 0
    stack[0, 1] = n - 1
    stack[0, 2] = chosen
    top = 1
    written = 0
    while top > 0:
        top -= 1
        i = stack[top, 0]
        k = stack[top, 1]
        m = stack[top, 2]
        triangles[written, 0] = i
        triangles[written, 1] = m
        triangles[written, 2] = k
        written += 1
        s = base[i, k] + m - i - 1
        if m - i >= 2:
            stack[top, 0] = i
            stack[top, 1] = m
            stack[top, 2] = left[s]
            top += 1
        if k - m >= 2:
            stack[top, 0] = m
            stack[top, 1] = k
            stack[top, 2] = right[s]
            top += 1
    return True
