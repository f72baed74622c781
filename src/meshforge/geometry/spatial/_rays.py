"""Ray queries: the first hit and the number of hits, Möller–Trumbore tests under slab-tested boxes.

A hit needs barycentric coordinates in [0, 1] and ``t >= 0`` computed in float64 without
slack, and rays parallel to a triangle (|det| <= 1e-300) miss it.  A ray through a shared edge
or vertex can therefore count 0, 1 or 2 hits: parity from a hit count is reliable only for
rays in general position (winding numbers decide inside/outside robustly).

T. Möller, B. Trumbore, "Fast, minimum storage ray-triangle intersection", Journal of Graphics
Tools 2(1), 1997.
"""

from __future__ import annotations

import numpy as np

from ..._numba import kernel
from ._build import OK, STACK, STACK_OVERFLOW, _push_nearer_last


@kernel(inner=True)
def _ray_triangle(ox, oy, oz, dx, dy, dz, t, slot, out):
    """Möller–Trumbore: ray parameter of the hit (inf for none); writes (u, v) into ``out``."""
    ax, ay, az = t[slot, 0], t[slot, 1], t[slot, 2]
    e1x, e1y, e1z = t[slot, 3] - ax, t[slot, 4] - ay, t[slot, 5] - az
    e2x, e2y, e2z = t[slot, 6] - ax, t[slot, 7] - ay, t[slot, 8] - az
    px = dy * e2z - dz * e2y
    py = dz * e2x - dx * e2z
    pz = dx * e2y - dy * e2x
    det = e1x * px + e1y * py + e1z * pz
    if abs(det) <= 1e-300:
        return np.inf
    inv = 1.0 / det
    sx, sy, sz = ox - ax, oy - ay, oz - az
    u = (sx * px + sy * py + sz * pz) * inv
    if u < 0.0 or u > 1.0:
        return np.inf
    qx = sy * e1z - sz * e1y
    qy = sz * e1x - sx * e1z
    qz = sx * e1y - sy * e1x
    v = (dx * qx + dy * qy + dz * qz) * inv
    if v < 0.0 or u + v > 1.0:
        return np.inf
    hit = (e2x * qx + e2y * qy + e2z * qz) * inv
    if hit < 0.0:
        return np.inf
    out[0] = u
    out[1] = v
    return hit


@kernel(inner=True)
def _ray_box(box, node, ox, oy, oz, ix, iy, iz, t_max):
    """Entry parameter of the ray into the node box (slab test), inf when it misses before t_max."""
    t0 = 0.0
    t1 = t_max
    for k, o, inv in ((0, ox, ix), (1, oy, iy), (2, oz, iz)):
        a = (box[node, k] - o) * inv
        b = (box[node, 3 + k] - o) * inv
        if a > b:
            a, b = b, a
        if a > t0:
            t0 = a
        if b < t1:
            t1 = b
        if t0 > t1:
            return np.inf
    return t0


@kernel
def _first_hits(origins, directions, inverse, order, corners, box, left, right, start, count, t, face, bary):
    stack = np.empty(STACK, np.int32)
    stack_t = np.empty(STACK)
    uv = np.empty(2)
    for i in range(order.shape[0]):
        r = order[i]
        ox, oy, oz = origins[r, 0], origins[r, 1], origins[r, 2]
        dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
        ix, iy, iz = inverse[r, 0], inverse[r, 1], inverse[r, 2]
        best = np.inf
        best_slot = -1
        bu = 0.0
        bv = 0.0
        t_root = _ray_box(box, 0, ox, oy, oz, ix, iy, iz, np.inf)
        top = 0
        if t_root < np.inf:
            stack[0] = 0
            stack_t[0] = t_root
            top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            if stack_t[top] > best:
                continue
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    hit = _ray_triangle(ox, oy, oz, dx, dy, dz, corners, slot, uv)
                    if hit < best:
                        best = hit
                        best_slot = slot
                        bu = uv[0]
                        bv = uv[1]
                continue
            b = right[node]
            ta = _ray_box(box, a, ox, oy, oz, ix, iy, iz, best)
            tb = _ray_box(box, b, ox, oy, oz, ix, iy, iz, best)
            if top + 2 > STACK:
                return STACK_OVERFLOW
            top = _push_nearer_last(stack, stack_t, top, a, ta, b, tb, np.inf)
        if best_slot >= 0:
            t[r] = best
            face[r] = best_slot
            bary[r, 0] = 1.0 - bu - bv
            bary[r, 1] = bu
            bary[r, 2] = bv
    return OK


@kernel
def _hit_counts(origins, directions, inverse, order, corners, box, left, right, start, count, counts):
    stack = np.empty(STACK, np.int32)
    uv = np.empty(2)
    for i in range(order.shape[0]):
        r = order[i]
        ox, oy, oz = origins[r, 0], origins[r, 1], origins[r, 2]
        dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
        ix, iy, iz = inverse[r, 0], inverse[r, 1], inverse[r, 2]
        hits = 0
        top = 0
        if _ray_box(box, 0, ox, oy, oz, ix, iy, iz, np.inf) < np.inf:
            stack[0] = 0
            top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    if _ray_triangle(ox, oy, oz, dx, dy, dz, corners, slot, uv) < np.inf:
                        hits += 1
                continue
            if top + 2 > STACK:
                return STACK_OVERFLOW
            for child in (a, right[node]):
                if _ray_box(box, child, ox, oy, oz, ix, iy, iz, np.inf) < np.inf:
                    stack[top] = child
                    top += 1
        counts[r] = hits
    return OK
