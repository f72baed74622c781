"""Ray queries: first hits, hit counts and signed crossings, by a watertight ray–triangle test.

Each ray is put in its own frame (Woop, Benthin & Wald 2013): the axis of the largest
direction component becomes z′, the other two are sheared so that the ray is the z′ axis
through the origin.  Every vertex is transformed once per ray by the same floating-point
expression, so a vertex shared by several triangles lands at the same 2-D point in all of
them.  A triangle is hit when the origin lies inside its 2-D image: the three edge functions
E(P, Q) = P_x Q_y − P_y Q_x have one sign.  Those signs are computed *exactly* (a floating-point
filter, then Dekker's error-free products and Shewchuk's expansion arithmetic), and a zero is
resolved by moving the query infinitesimally to (ε, ε²) (symbolic perturbation): an edge shared
by two triangles then gets opposite signs in the two, so a ray through an edge or a vertex hits
exactly one of the triangles around it, never none or two.  On a closed surface the signed
count of crossings (+1 where the ray leaves through the outward side) is then the exact winding
number of the (per-ray rounded) vertices, which :meth:`BVH.contains` uses.  The depth t >= 0 is
decided in floating point: only a query within rounding distance of the surface can go either way.

S. Woop, C. Benthin, I. Wald, "Watertight ray/triangle intersection", Journal of Computer
Graphics Techniques 2(1), 2013; J. R. Shewchuk, "Adaptive precision floating-point arithmetic
and fast robust geometric predicates", Discrete & Computational Geometry 18, 1997;
H. Edelsbrunner, E. P. Mücke, "Simulation of simplicity", ACM Transactions on Graphics 9(1), 1990.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ..._kernels import two_product
from ..._numba import kernel
from ._build import OK, STACK, STACK_OVERFLOW
from ._wide import COUNT, REF, WIDTH

SLAB_SLACK = 1.0 + 1e-15
"""The exit parameter of a box is scaled by this before the entry is compared with it: the slab
test's own rounding (about 7e-16 relative, Ize 2013) never culls a box the ray touches."""


# ------------------------------------------------------------------ exact 2-D orientation
@kernel(inner=True)
def _two_sum(a: float, b: float) -> tuple[float, float]:
    x = a + b
    b_virtual = x - a
    return x, (a - (x - b_virtual)) + (b - b_virtual)


@kernel(inner=True)
def _exact_sign(px: float, py: float, qx: float, qy: float) -> float:
    """Sign of px·qy − py·qx in exact arithmetic (Shewchuk's Two_Two_Diff of the two products)."""
    l1, l0 = two_product(px, qy)
    r1, r0 = two_product(py, qx)
    i, x0 = _two_sum(l0, -r0)
    j, s0 = _two_sum(l1, i)
    i, x1 = _two_sum(s0, -r1)
    x3, x2 = _two_sum(j, i)
    for x in (x3, x2, x1, x0):  # non-overlapping, largest first: the first non-zero gives the sign
        if x > 0.0:
            return 1.0
        if x < 0.0:
            return -1.0
    return 0.0


@kernel(inner=True)
def _edge_sign(px: float, py: float, qx: float, qy: float) -> float:
    """Sign of E(P, Q) = px·qy − py·qx at the origin moved to (ε, ε²): ±1, 0 only when P = Q.

    The float result decides unless it is within Shewchuk's error bound (3u + 16u²)(|l| + |r|);
    then the exact sign; an exact zero takes the sign of ∂E/∂x = py − qy, else of ∂E/∂y = qx − px.
    """
    left = px * qy
    right = py * qx
    d = left - right
    bound = 3.3306690738754716e-16 * (abs(left) + abs(right))
    if d > bound:
        return 1.0
    if d < -bound:
        return -1.0
    s: float = _exact_sign(px, py, qx, qy)
    if s != 0.0:
        return s
    if py != qy:
        return 1.0 if py > qy else -1.0
    if qx != px:
        return 1.0 if qx > px else -1.0
    return 0.0


# ------------------------------------------------------------------ the ray frame and the triangle test
@kernel(inner=True)
def _ray_frame(dx: float, dy: float, dz: float) -> tuple[int, int, int, float, float, float]:
    """(kx, ky, kz, sx, sy, sz): the axes of the ray frame (right-handed) and the shear."""
    kz = 0
    if abs(dy) > abs(dx):
        kz = 1
    if abs(dz) > max(abs(dx), abs(dy)):
        kz = 2
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    d_kz = dx if kz == 0 else (dy if kz == 1 else dz)
    if d_kz < 0.0:
        kx, ky = ky, kx
    d_kx = dx if kx == 0 else (dy if kx == 1 else dz)
    d_ky = dx if ky == 0 else (dy if ky == 1 else dz)
    return kx, ky, kz, d_kx / d_kz, d_ky / d_kz, 1.0 / d_kz


@kernel(inner=True)
def _in_frame(t: npt.NDArray[np.float64], slot: int, okx: float, oky: float, okz: float, kx: int, ky: int,
              kz: int, sx: float, sy: float, sz: float) -> tuple[float, float, float, float, float, float,
                                                                 float, float, float]:
    """The corners of triangle ``slot`` in the ray's sheared frame (x′, y′, z′ of a, b, c): the
    same expression for every vertex, so a shared vertex is one point in all its triangles."""
    az = t[slot, kz] - okz
    ax = t[slot, kx] - okx - sx * az
    ay = t[slot, ky] - oky - sy * az
    bz = t[slot, 3 + kz] - okz
    bx = t[slot, 3 + kx] - okx - sx * bz
    by = t[slot, 3 + ky] - oky - sy * bz
    cz = t[slot, 6 + kz] - okz
    cx = t[slot, 6 + kx] - okx - sx * cz
    cy = t[slot, 6 + ky] - oky - sy * cz
    return ax, ay, az, bx, by, bz, cx, cy, cz


@kernel(inner=True)
def _watertight(t: npt.NDArray[np.float64], slot: int, okx: float, oky: float, okz: float, kx: int, ky: int, kz: int,
                sx: float, sy: float, sz: float) -> tuple[float, float, float, float, float]:
    """Woop et al.'s test with exact, perturbed edge signs: (σ, t, u, v, w).

    σ = +1 when the ray leaves through the side the triangle's normal points to, −1 when it
    enters, 0 for a miss (then t = inf); (u, v, w) are the weights of the three corners.
    """
    ax, ay, az, bx, by, bz, cx, cy, cz = _in_frame(t, slot, okx, oky, okz, kx, ky, kz, sx, sy, sz)
    su = _edge_sign(bx, by, cx, cy)
    sv = _edge_sign(cx, cy, ax, ay)
    if su != sv or su == 0.0:
        return 0.0, np.inf, 0.0, 0.0, 0.0
    if _edge_sign(ax, ay, bx, by) != su:
        return 0.0, np.inf, 0.0, 0.0, 0.0
    u = bx * cy - by * cx
    v = cx * ay - cy * ax
    w = ax * by - ay * bx
    det = u + v + w
    if det == 0.0:
        return 0.0, np.inf, 0.0, 0.0, 0.0
    inv = 1.0 / det
    depth = (u * az + v * bz + w * cz) * (sz * inv)
    if not depth >= 0.0:
        return 0.0, np.inf, 0.0, 0.0, 0.0
    return su, depth, u * inv, v * inv, w * inv


@kernel(inner=True)
def _watertight_depth(t: npt.NDArray[np.float64], slot: int, okx: float, oky: float, okz: float, kx: int, ky: int, kz: int,
                      sx: float, sy: float, sz: float) -> tuple[float, float, float, float]:
    """The hit of :func:`_watertight` as (t, u, v, w), t = inf for a miss, with the same answers
    but fewer branches: the three float edge functions decide together unless one is within its
    error bound (rare), in which case the exact, perturbed signs of :func:`_watertight` decide."""
    ax, ay, az, bx, by, bz, cx, cy, cz = _in_frame(t, slot, okx, oky, okz, kx, ky, kz, sx, sy, sz)
    l0 = bx * cy
    r0 = by * cx
    l1 = cx * ay
    r1 = cy * ax
    l2 = ax * by
    r2 = ay * bx
    u = l0 - r0
    v = l1 - r1
    w = l2 - r2
    eps = 3.3306690738754716e-16  # Shewchuk's (3u + 16u²) bound, as in _edge_sign
    certain = ((abs(u) > eps * (abs(l0) + abs(r0))) & (abs(v) > eps * (abs(l1) + abs(r1)))
               & (abs(w) > eps * (abs(l2) + abs(r2))))
    if certain:
        inside = ((u > 0.0) & (v > 0.0) & (w > 0.0)) | ((u < 0.0) & (v < 0.0) & (w < 0.0))
    else:
        su = _edge_sign(bx, by, cx, cy)
        inside = su != 0.0 and _edge_sign(cx, cy, ax, ay) == su and _edge_sign(ax, ay, bx, by) == su
    det = u + v + w
    inv = 1.0 / det
    depth = (u * az + v * bz + w * cz) * (sz * inv)
    if inside & (det != 0.0) & (depth >= 0.0):
        return depth, u * inv, v * inv, w * inv
    return np.inf, 0.0, 0.0, 0.0


@kernel(inner=True)
def _leaf_crossings(corners: npt.NDArray[np.float64], first: int, n: int, okx: float, oky: float, okz: float, kx: int, ky: int,
                    kz: int, sx: float, sy: float, sz: float, signed: bool) -> float:
    """Σσ (``signed``) or the number of crossings of the ray with the triangles of one leaf."""
    total = 0.0
    for slot in range(first, first + n):
        s = _watertight(corners, slot, okx, oky, okz, kx, ky, kz, sx, sy, sz)[0]
        total += s if signed else abs(s)
    return total


@kernel(inner=True)
def _inverse(d: float) -> float:
    return 1.0 / d if d != 0.0 else math.copysign(1e300, d)


@kernel(inner=True)
def _ray_setup(directions: npt.NDArray[np.float64], r: int) -> tuple[float, float, float, int, int, int, float, float, float]:
    """(1/dx, 1/dy, 1/dz, kx, ky, kz, sx, sy, sz) of ray r: the slab test's inverses (a zero
    component becomes ±1e300, so no 0·inf arises) and the frame; kz = −1 for a zero direction."""
    dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
    if dx == 0.0 and dy == 0.0 and dz == 0.0:
        return 0.0, 0.0, 0.0, -1, -1, -1, 0.0, 0.0, 0.0
    kx, ky, kz, sx, sy, sz = _ray_frame(dx, dy, dz)
    return _inverse(dx), _inverse(dy), _inverse(dz), kx, ky, kz, sx, sy, sz


# ------------------------------------------------------------------ traversals
@kernel(inner=True)
def _near_far(ix: float, iy: float, iz: float) -> tuple[int, int, int, int, int, int]:
    """Columns of a row's near and far planes per axis for a ray with these direction signs
    (Williams et al. 2005): the entry and exit of the slab test without its min/max."""
    near_x = 0 if ix >= 0.0 else 3 * WIDTH
    near_y = WIDTH if iy >= 0.0 else 4 * WIDTH
    near_z = 2 * WIDTH if iz >= 0.0 else 5 * WIDTH
    return near_x, near_y, near_z, 3 * WIDTH - near_x, 5 * WIDTH - near_y, 7 * WIDTH - near_z


@kernel(inner=True)
def _entry(rows: npt.NDArray[np.float32], row: int, j: int, ox: float, oy: float, oz: float, ix: float, iy: float, iz: float,
           near_x: int, near_y: int, near_z: int, far_x: int, far_y: int, far_z: int, limit: float) -> float:
    """Entry parameter of the ray into the box of child j of a row, −1 when it misses before ``limit``.

    The exit is scaled by ``SLAB_SLACK`` so that the test's own rounding never culls a box the ray
    touches; the empty box [+inf, −inf] of an unused slot gives entry +inf and exit −inf: a miss.
    """
    t0 = max((np.float64(rows[row, near_x + j]) - ox) * ix, (np.float64(rows[row, near_y + j]) - oy) * iy,
             (np.float64(rows[row, near_z + j]) - oz) * iz, 0.0)
    t1 = min((np.float64(rows[row, far_x + j]) - ox) * ix, (np.float64(rows[row, far_y + j]) - oy) * iy,
             (np.float64(rows[row, far_z + j]) - oz) * iz) * SLAB_SLACK
    return t0 if t0 <= min(t1, limit) else -1.0


@kernel
def _first_hits(origins: npt.NDArray[np.float64], directions: npt.NDArray[np.float64], order: npt.NDArray[np.int32], corners: npt.NDArray[np.float64],
                rows: npt.NDArray[np.float32], refs: npt.NDArray[np.int32], t: npt.NDArray[np.float64], face: npt.NDArray[np.int32],
                bary: npt.NDArray[np.float64]) -> int:
    """Nearest hit per ray over the 4-wide layout (``_wide``): the four child boxes of a row are
    slab-tested, the children hit are pushed farthest first (so the nearest is popped next) with
    their entry parameters, and an entry beyond the best t found so far is dropped when popped."""
    stack_ref = np.empty(STACK, np.int32)
    stack_n = np.empty(STACK, np.int32)
    stack_t = np.empty(STACK)
    for i in range(order.shape[0]):
        r = order[i]
        ox, oy, oz = origins[r, 0], origins[r, 1], origins[r, 2]
        ix, iy, iz, kx, ky, kz, sx, sy, sz = _ray_setup(directions, r)
        if kz < 0:
            continue
        okx, oky, okz = origins[r, kx], origins[r, ky], origins[r, kz]
        near_x, near_y, near_z, far_x, far_y, far_z = _near_far(ix, iy, iz)
        best = np.inf
        best_slot = -1
        bu = bv = bw = 0.0
        stack_ref[0] = 0
        stack_n[0] = 0
        stack_t[0] = 0.0
        top = 1
        while top > 0:
            top -= 1
            if stack_t[top] > best:
                continue
            ref = stack_ref[top]
            if ref < 0:
                first = -1 - ref
                for slot in range(first, first + stack_n[top]):
                    hit, u, v, w = _watertight_depth(corners, slot, okx, oky, okz, kx, ky, kz, sx, sy, sz)
                    if hit < best:
                        best = hit
                        best_slot = slot
                        bu, bv, bw = u, v, w
                continue
            row = ref
            if top + WIDTH > STACK:
                return STACK_OVERFLOW
            limit = best * SLAB_SLACK
            base = top
            for j in range(WIDTH):
                t0 = _entry(rows, row, j, ox, oy, oz, ix, iy, iz, near_x, near_y, near_z, far_x, far_y, far_z, limit)
                if t0 < 0.0:
                    continue
                k = top
                while k > base and stack_t[k - 1] < t0:  # keep the new entries farthest first
                    stack_t[k] = stack_t[k - 1]
                    stack_ref[k] = stack_ref[k - 1]
                    stack_n[k] = stack_n[k - 1]
                    k -= 1
                stack_t[k] = t0
                stack_ref[k] = refs[row, REF + j]
                stack_n[k] = refs[row, COUNT + j]
                top += 1
        if best_slot >= 0:
            t[r] = best
            face[r] = best_slot
            bary[r, 0] = bu
            bary[r, 1] = bv
            bary[r, 2] = bw
    return OK


@kernel
def _crossings(origins: npt.NDArray[np.float64], directions: npt.NDArray[np.float64], order: npt.NDArray[np.int32], corners: npt.NDArray[np.float64],
               rows: npt.NDArray[np.float32], refs: npt.NDArray[np.int32], signed: bool, counts: npt.NDArray[np.int32]) -> int:
    """Per ray, the number of triangles crossed at t >= 0, or with ``signed`` their sum of σ,
    over the 4-wide layout (every child box the ray meets is entered; order does not matter)."""
    stack = np.empty(STACK, np.int32)
    for i in range(order.shape[0]):
        r = order[i]
        ox, oy, oz = origins[r, 0], origins[r, 1], origins[r, 2]
        ix, iy, iz, kx, ky, kz, sx, sy, sz = _ray_setup(directions, r)
        if kz < 0:
            continue
        okx, oky, okz = origins[r, kx], origins[r, ky], origins[r, kz]
        near_x, near_y, near_z, far_x, far_y, far_z = _near_far(ix, iy, iz)
        total = 0.0
        stack[0] = 0
        top = 1
        while top > 0:
            top -= 1
            row = stack[top]
            if top + WIDTH > STACK:
                return STACK_OVERFLOW
            for j in range(WIDTH):
                if _entry(rows, row, j, ox, oy, oz, ix, iy, iz, near_x, near_y, near_z, far_x, far_y, far_z,
                          np.inf) < 0.0:
                    continue
                ref = refs[row, REF + j]
                if ref >= 0:
                    stack[top] = ref
                    top += 1
                else:
                    total += _leaf_crossings(corners, -1 - ref, refs[row, COUNT + j], okx, oky, okz,
                                             kx, ky, kz, sx, sy, sz, signed)
        counts[r] = np.int32(total)
    return OK


@kernel(inner=True)
def _axis_frame(code: int) -> tuple[int, int, int, bool, float]:
    """(kx, ky, kz, forward, sz): the frame of the axis ray ``code`` (2k for +e_k, 2k + 1 for −e_k), right-handed."""
    kz = code // 2
    forward = code % 2 == 0
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    if not forward:
        kx, ky = ky, kx
    return kx, ky, kz, forward, 1.0 if forward else -1.0


@kernel
def _axis_crossings(origins: npt.NDArray[np.float64], axes: npt.NDArray[np.int32], order: npt.NDArray[np.int32], corners: npt.NDArray[np.float64],
                    child_ref: npt.NDArray[np.int32], child_box: npt.NDArray[np.float32], counts: npt.NDArray[np.int32]) -> int:
    """Per point, the signed crossings (Σσ) of the axis-parallel ray ``axes[q]`` from it: 2k for
    +e_k, 2k + 1 for −e_k, over the binary packed rows (``_build._pack_nodes``: both children's
    float32 boxes and references in one 64-byte row).  Its frame needs no shear and its box test
    no arithmetic: the ray's two fixed coordinates inside the box's range and the box reaching
    beyond the origin.  (On the 4-wide rows it was 10–20% slower: a wide node tests all four
    boxes where the binary descent stops after two.)"""
    stack = np.empty(STACK, np.int32)
    for i in range(order.shape[0]):
        r = order[i]
        kx, ky, kz, forward, sz = _axis_frame(axes[r])
        okx, oky, okz = origins[r, kx], origins[r, ky], origins[r, kz]
        total = 0.0
        stack[0] = 0
        top = 1
        while top > 0:
            top -= 1
            row = stack[top]
            for side in range(2):
                off = 6 * side
                if not (child_box[row, off + kx] <= okx <= child_box[row, off + 3 + kx]
                        and child_box[row, off + ky] <= oky <= child_box[row, off + 3 + ky]):
                    continue
                if (child_box[row, off + 3 + kz] < okz) if forward else (child_box[row, off + kz] > okz):
                    continue
                ref = child_ref[row, 2 * side]
                if ref >= 0:
                    if top + 1 > STACK:
                        return STACK_OVERFLOW
                    stack[top] = ref
                    top += 1
                    continue
                total += _leaf_crossings(corners, -1 - ref, child_ref[row, 2 * side + 1], okx, oky, okz,
                                         kx, ky, kz, 0.0, 0.0, sz, True)
        counts[r] = np.int32(total)
    return OK
