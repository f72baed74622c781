"""Intersecting triangle pairs: a box-overlap traversal of two trees (or one against itself).

Two triangles intersect when one of the six edges comes within the tolerance of the other
triangle (for non-coplanar triangles the segment of intersection ends on such an edge; for
coplanar ones an edge crosses or one triangle contains the other's edges).  Within one mesh,
triangles that share vertices (by index) are judged beyond the shared element, see
:meth:`BVH.overlapping_pairs <meshforge.geometry.spatial.BVH.overlapping_pairs>`.

C. Ericson, *Real-Time Collision Detection*, Morgan Kaufmann 2005, §5.1.9 (segment–segment
distance).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ..._numba import kernel
from ._build import PAIR_STACK
from ._closest import _point_triangle


@kernel(inner=True)
def _segment_segment2(px: float, py: float, pz: float, qx: float, qy: float, qz: float, ax: float, ay: float,
                      az: float, bx: float, by: float, bz: float) -> float:
    """Squared distance between segments pq and ab (Ericson §5.1.9, degenerate cases guarded)."""
    d1x, d1y, d1z = qx - px, qy - py, qz - pz
    d2x, d2y, d2z = bx - ax, by - ay, bz - az
    rx, ry, rz = px - ax, py - ay, pz - az
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    if a <= 0.0 and e <= 0.0:
        s = 0.0
        t = 0.0
    elif a <= 0.0:
        s = 0.0
        t = min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= 0.0:
            t = 0.0
            s = min(max(-c / a, 0.0), 1.0)
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            den = a * e - b * b
            s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = min(max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t = 1.0
                s = min(max((b - c) / a, 0.0), 1.0)
    dx = px + d1x * s - (ax + d2x * t)
    dy = py + d1y * s - (ay + d2y * t)
    dz = pz + d1z * s - (az + d2z * t)
    distance2: float = dx * dx + dy * dy + dz * dz
    return distance2


@kernel(inner=True)
def _edge_meets_triangle(t1: NDArray[np.float64], i: int, c0: int, c1: int, t2: NDArray[np.float64], j: int, eps: float,
                         tmp: NDArray[np.float64]) -> bool:
    """Whether the edge from corner c0 to corner c1 of triangle i comes within ``eps`` of triangle j.

    The segment–triangle distance is 0 when the segment crosses the plane inside the triangle,
    else the least of its end points' distances to the triangle and its distances to the edges.
    """
    eps2 = eps * eps
    px, py, pz = t1[i, 3 * c0], t1[i, 3 * c0 + 1], t1[i, 3 * c0 + 2]
    qx, qy, qz = t1[i, 3 * c1], t1[i, 3 * c1 + 1], t1[i, 3 * c1 + 2]
    ax, ay, az = t2[j, 0], t2[j, 1], t2[j, 2]
    bx, by, bz = t2[j, 3], t2[j, 4], t2[j, 5]
    cx, cy, cz = t2[j, 6], t2[j, 7], t2[j, 8]
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    dp = nx * (px - ax) + ny * (py - ay) + nz * (pz - az)
    dq = nx * (qx - ax) + ny * (qy - ay) + nz * (qz - az)
    if (dp < 0.0 < dq) or (dq < 0.0 < dp):
        s = dp / (dp - dq)
        if _point_triangle(px + s * (qx - px), py + s * (qy - py), pz + s * (qz - pz), t2, j, tmp) <= eps2:
            return True
    if _point_triangle(px, py, pz, t2, j, tmp) <= eps2 or _point_triangle(qx, qy, qz, t2, j, tmp) <= eps2:
        return True
    near: bool = (_segment_segment2(px, py, pz, qx, qy, qz, ax, ay, az, bx, by, bz) <= eps2
                  or _segment_segment2(px, py, pz, qx, qy, qz, bx, by, bz, cx, cy, cz) <= eps2
                  or _segment_segment2(px, py, pz, qx, qy, qz, cx, cy, cz, ax, ay, az) <= eps2)
    return near


@kernel(inner=True)
def _separated_by_plane(t1: NDArray[np.float64], i: int, t2: NDArray[np.float64], j: int, eps: float, skip: int) -> bool:
    """The corners of triangle j (except those whose bit is set in ``skip``) all lie farther than
    ``eps`` on one side of the plane of triangle i."""
    ux, uy, uz = t1[i, 3] - t1[i, 0], t1[i, 4] - t1[i, 1], t1[i, 5] - t1[i, 2]
    vx, vy, vz = t1[i, 6] - t1[i, 0], t1[i, 7] - t1[i, 1], t1[i, 8] - t1[i, 2]
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    if length == 0.0:
        return False
    above = 0
    below = 0
    tested = 0
    for corner in range(3):
        if skip & (1 << corner):
            continue
        tested += 1
        d = (nx * (t2[j, 3 * corner] - t1[i, 0]) + ny * (t2[j, 3 * corner + 1] - t1[i, 1])
             + nz * (t2[j, 3 * corner + 2] - t1[i, 2])) / length
        if d > eps:
            above += 1
        elif d < -eps:
            below += 1
    return tested > 0 and (above == tested or below == tested)


@kernel(inner=True)
def _triangles_meet(t1: NDArray[np.float64], i: int, idx1: NDArray[np.int32], t2: NDArray[np.float64], j: int, idx2: NDArray[np.int32],
                    check_shared: bool, eps: float, tmp: NDArray[np.float64]) -> bool:
    """Whether triangles i (of t1) and j (of t2) intersect, judged beyond shared vertices when
    ``check_shared`` (see :meth:`BVH.overlapping_pairs`)."""
    shared = 0
    a = -1
    b = -1
    mask1 = 0
    mask2 = 0
    if check_shared:
        for ci in range(3):
            for cj in range(3):
                if idx1[i, ci] == idx2[j, cj]:
                    shared += 1
                    a = ci
                    b = cj
                    mask1 |= 1 << ci
                    mask2 |= 1 << cj
    # the shared corners lie on both planes; the others decide whether a triangle stays on one
    # side of the other's plane (then the two meet at most in what they share)
    if _separated_by_plane(t1, i, t2, j, eps, mask2) or _separated_by_plane(t2, j, t1, i, eps, mask1):
        return False
    if shared == 0:
        for k in range(3):
            if (_edge_meets_triangle(t1, i, k, (k + 1) % 3, t2, j, eps, tmp)
                    or _edge_meets_triangle(t2, j, k, (k + 1) % 3, t1, i, eps, tmp)):
                return True
        return False
    if shared == 1:
        # only the edges opposite the shared vertex can reach beyond it
        beyond: bool = (_edge_meets_triangle(t1, i, (a + 1) % 3, (a + 2) % 3, t2, j, eps, tmp)
                        or _edge_meets_triangle(t2, j, (b + 1) % 3, (b + 2) % 3, t1, i, eps, tmp))
        return beyond
    if shared == 2:
        folded: bool = _folded(t1, i, _free_corner(mask1), t2, j, _free_corner(mask2), eps)
        return folded
    return True  # the same three vertices: coincident triangles


@kernel(inner=True)
def _free_corner(mask: int) -> int:
    """The corner (0, 1, 2) whose bit is not set in a mask with two bits set."""
    if not mask & 1:
        return 0
    return 1 if not mask & 2 else 2


@kernel(inner=True)
def _folded(t1: NDArray[np.float64], i: int, free1: int, t2: NDArray[np.float64], j: int, free2: int, eps: float) -> bool:
    """Triangles sharing an edge overlap when coplanar within ``eps`` with their free corners
    (``free1`` of i, ``free2`` of j) on the same side of the edge."""
    e0 = (free1 + 1) % 3
    e1 = (free1 + 2) % 3
    ex = t1[i, 3 * e1] - t1[i, 3 * e0]
    ey = t1[i, 3 * e1 + 1] - t1[i, 3 * e0 + 1]
    ez = t1[i, 3 * e1 + 2] - t1[i, 3 * e0 + 2]
    fx = t1[i, 3 * free1] - t1[i, 3 * e0]
    fy = t1[i, 3 * free1 + 1] - t1[i, 3 * e0 + 1]
    fz = t1[i, 3 * free1 + 2] - t1[i, 3 * e0 + 2]
    gx = t2[j, 3 * free2] - t1[i, 3 * e0]
    gy = t2[j, 3 * free2 + 1] - t1[i, 3 * e0 + 1]
    gz = t2[j, 3 * free2 + 2] - t1[i, 3 * e0 + 2]
    nx, ny, nz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    if length == 0.0 or abs(nx * gx + ny * gy + nz * gz) / length > eps:
        return False
    # same side: the components of f and g along the in-plane edge normal e × n agree in sign
    sx, sy, sz = ey * nz - ez * ny, ez * nx - ex * nz, ex * ny - ey * nx
    same_side: bool = (sx * fx + sy * fy + sz * fz) * (sx * gx + sy * gy + sz * gz) > 0.0
    return same_side


@kernel(inner=True)
def _boxes_overlap(box1: NDArray[np.float64], a: int, box2: NDArray[np.float64], b: int, eps: float) -> bool:
    for k in range(3):
        if box1[a, k] > box2[b, 3 + k] + eps or box2[b, k] > box1[a, 3 + k] + eps:
            return False
    return True


@kernel
def _overlapping_pairs(t1: NDArray[np.float64], idx1: NDArray[np.int32], box1: NDArray[np.float64], left1: NDArray[np.int32], right1: NDArray[np.int32],
                       start1: NDArray[np.int32], count1: NDArray[np.int32], t2: NDArray[np.float64], box2: NDArray[np.float64],
                       left2: NDArray[np.int32], right2: NDArray[np.int32], start2: NDArray[np.int32], count2: NDArray[np.int32],
                       same: bool, eps: float, pairs: NDArray[np.int32]) -> int:
    """Box-overlap traversal of two trees (or one tree against itself when ``same``).

    Writes up to ``len(pairs)`` (slot in tree 1, slot in tree 2) rows and returns how many pairs
    there are (so the caller can retry with a larger buffer), or −1 when the stack overflows.
    """
    stack = np.empty((PAIR_STACK, 2), np.int32)
    tmp = np.empty(6)
    found = 0
    stack[0, 0] = 0
    stack[0, 1] = 0
    top = 1
    while top > 0:
        top -= 1
        a = stack[top, 0]
        b = stack[top, 1]
        if same and a == b:
            if left1[a] < 0:
                for i in range(start1[a], start1[a] + count1[a]):
                    for j in range(i + 1, start1[a] + count1[a]):
                        if _triangles_meet(t1, i, idx1, t1, j, idx1, True, eps, tmp):
                            found = _record(pairs, found, i, j)
                continue
            if top + 3 > PAIR_STACK:
                return -1
            la, ra = left1[a], right1[a]
            stack[top, 0], stack[top, 1] = la, la
            stack[top + 1, 0], stack[top + 1, 1] = ra, ra
            stack[top + 2, 0], stack[top + 2, 1] = la, ra
            top += 3
            continue
        if not _boxes_overlap(box1, a, box2, b, eps):
            continue
        leaf_a = left1[a] < 0
        leaf_b = left2[b] < 0
        if leaf_a and leaf_b:
            for i in range(start1[a], start1[a] + count1[a]):
                for j in range(start2[b], start2[b] + count2[b]):
                    # vertex indices are compared only within one mesh (``same``)
                    if _triangles_meet(t1, i, idx1, t2, j, idx1, same, eps, tmp):
                        found = _record(pairs, found, i, j)
            continue
        if top + 2 > PAIR_STACK:
            return -1
        if leaf_b or (not leaf_a and count1[a] >= count2[b]):
            stack[top, 0], stack[top, 1] = left1[a], b
            stack[top + 1, 0], stack[top + 1, 1] = right1[a], b
        else:
            stack[top, 0], stack[top, 1] = a, left2[b]
            stack[top + 1, 0], stack[top + 1, 1] = a, right2[b]
        top += 2
    return found


@kernel(inner=True)
def _record(pairs: NDArray[np.int32], found: int, i: int, j: int) -> int:
    """Store pair (i, j) as row ``found`` if there is room; the count goes on regardless."""
    if found < pairs.shape[0]:
        pairs[found, 0] = i
        pairs[found, 1] = j
    return found + 1
