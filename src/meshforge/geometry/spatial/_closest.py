"""Closest points on the surface: Ericson's point–triangle regions under a nearest-child-first traversal.

Each query descends nearest child first and prunes nodes whose box is farther than the best
distance so far; queries are visited in Morton order and each starts from the previous query's
nearest triangle, so the first bound is already tight.  Exact up to rounding; degenerate
triangles are handled (their closest point is on their segment or point).

C. Ericson, *Real-Time Collision Detection*, Morgan Kaufmann 2005, §5.1.5.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..._numba import kernel
from ._build import OK, STACK, STACK_OVERFLOW, _push_nearer_last


@kernel(inner=True)
def _point_triangle(px: float, py: float, pz: float, t: NDArray[np.float64], slot: int, out: NDArray[np.float64]) -> float:
    """Ericson's region method: closest point of triangle ``slot`` to p.

    Writes (x, y, z, weight a, weight b, weight c) into ``out``; returns the squared distance.
    Degenerate triangles are handled: every division is guarded and the interior branch is
    reached only with positive weights.
    """
    ax, ay, az = t[slot, 0], t[slot, 1], t[slot, 2]
    abx, aby, abz = t[slot, 3] - ax, t[slot, 4] - ay, t[slot, 5] - az
    acx, acy, acz = t[slot, 6] - ax, t[slot, 7] - ay, t[slot, 8] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    u = 1.0
    v = 0.0
    w = 0.0
    if d1 <= 0.0 and d2 <= 0.0:
        pass
    else:
        bpx, bpy, bpz = px - t[slot, 3], py - t[slot, 4], pz - t[slot, 5]
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        cpx, cpy, cpz = px - t[slot, 6], py - t[slot, 7], pz - t[slot, 8]
        d5 = abx * cpx + aby * cpy + abz * cpz
        d6 = acx * cpx + acy * cpy + acz * cpz
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            u, v, w = 0.0, 1.0, 0.0
        elif d6 >= 0.0 and d5 <= d6:
            u, v, w = 0.0, 0.0, 1.0
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            den = d1 - d3
            s = d1 / den if den > 0.0 else 0.0
            u, v, w = 1.0 - s, s, 0.0
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            den = d2 - d6
            s = d2 / den if den > 0.0 else 0.0
            u, v, w = 1.0 - s, 0.0, s
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            den = (d4 - d3) + (d5 - d6)
            s = (d4 - d3) / den if den > 0.0 else 0.0
            u, v, w = 0.0, 1.0 - s, s
        else:
            den = va + vb + vc
            v = vb / den
            w = vc / den
            u = 1.0 - v - w
    qx = ax + v * abx + w * acx
    qy = ay + v * aby + w * acy
    qz = az + v * abz + w * acz
    out[0] = qx
    out[1] = qy
    out[2] = qz
    out[3] = u
    out[4] = v
    out[5] = w
    dx, dy, dz = px - qx, py - qy, pz - qz
    distance2: float = dx * dx + dy * dy + dz * dz
    return distance2


@kernel(inner=True)
def _box_distance2(box: NDArray[np.float64], node: int, px: float, py: float, pz: float) -> float:
    d2 = 0.0
    for k, p in ((0, px), (1, py), (2, pz)):
        if p < box[node, k]:
            d = box[node, k] - p
            d2 += d * d
        elif p > box[node, 3 + k]:
            d = p - box[node, 3 + k]
            d2 += d * d
    return d2


@kernel
def _closest_points(points: NDArray[np.float64], order: NDArray[np.int32], corners: NDArray[np.float64], box: NDArray[np.float64], left: NDArray[np.int32],
                    right: NDArray[np.int32], start: NDArray[np.int32], count: NDArray[np.int32], dist2: NDArray[np.float64],
                    face: NDArray[np.int32], closest: NDArray[np.float64], bary: NDArray[np.float64]) -> int:
    stack = np.empty(STACK, np.int32)
    stack_d = np.empty(STACK)
    best_out = np.empty(6)
    tmp = np.empty(6)
    previous = 0  # warm start: the previous query's nearest triangle
    for i in range(order.shape[0]):
        q = order[i]
        px, py, pz = points[q, 0], points[q, 1], points[q, 2]
        best = _point_triangle(px, py, pz, corners, previous, best_out)
        best_slot = previous
        stack[0] = 0
        stack_d[0] = _box_distance2(box, 0, px, py, pz)
        top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            if stack_d[top] >= best:
                continue
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    d2 = _point_triangle(px, py, pz, corners, slot, tmp)
                    if d2 < best:
                        best = d2
                        best_slot = slot
                        for k in range(6):
                            best_out[k] = tmp[k]
                continue
            b = right[node]
            da = _box_distance2(box, a, px, py, pz)
            db = _box_distance2(box, b, px, py, pz)
            if top + 2 > STACK:
                return STACK_OVERFLOW
            top = _push_nearer_last(stack, stack_d, top, a, da, b, db, best)
        previous = best_slot
        dist2[q] = best
        face[q] = best_slot
        for k in range(3):
            closest[q, k] = best_out[k]
            bary[q, k] = best_out[3 + k]
    return OK
