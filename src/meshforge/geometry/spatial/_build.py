"""Building the BVH: top-down binned-SAH splits, node boxes, and the traversal stack the queries share.

The triangles are split top-down with the binned surface-area heuristic (16 bins of the
triangles' box centres per axis, Wald 2007) into leaves of at most ``leaf_size`` triangles,
partitioning the triangle rows in place; each node's box is the union of its bins: O(F log F).
Every node covers a contiguous range of the reordered triangles.  Queries walk the tree with an
explicit stack of ``STACK`` entries (``PAIR_STACK`` for pairs of nodes) and report
``STACK_OVERFLOW`` instead of overrunning it.

I. Wald, "On fast construction of SAH-based bounding volume hierarchies", IEEE Symposium on
Interactive Ray Tracing 2007.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..._numba import kernel

STACK = 1024  # traversal stack depth: a deeper tree would need an adversarial, astronomically spread mesh
PAIR_STACK = 4096
OK, STACK_OVERFLOW = 0, 1
BINS = 16  # SAH bins per axis


@kernel
def _build_tree(prims: NDArray[np.float64], leaf_size: int, n_bins: int, order: NDArray[np.int32], left: NDArray[np.int32], right: NDArray[np.int32],
                start: NDArray[np.int32], count: NDArray[np.int32], box: NDArray[np.float64], root: int, first_free: int,
                max_splits: int) -> int:
    """Top-down binned-SAH build of the subtree at ``root`` over ``prims`` (F, 6) rows [box min,
    box max] of the triangles, its range ``start[root]``, ``count[root]`` set by the caller.
    Bins are taken over min + max of each axis (twice the box centre: the same bins, one
    column fewer to store and swap).

    New nodes are numbered from ``first_free`` in depth-first order (children after their
    parent) and each covers a contiguous range of ``order``; ``prims`` rows are swapped along
    with ``order`` so that every pass reads memory in sequence.  Each split minimises
    area(left)·n_left + area(right)·n_right over ``n_bins`` bins per axis of the box centres
    (Wald 2007); ranges whose centres coincide are halved.  At most ``max_splits`` nodes are
    split (−1: no limit).  A subtree over c triangles takes at most 2c − 2 new nodes and touches
    only its own rows, so two subtrees can be built at once.  Returns the next free node
    number, −1 on overflow.

    ``box[node]`` (min xyz, max xyz) of every new node is the union of its triangles' boxes,
    taken from the bins of the split that made it (the caller sets the root's): the same
    float64 values a fit over the corners gives.  Binning reads the triangles in runs: while
    consecutive rows fall into the same three bins (usual for meshes stored in a coherent order) their box is
    gathered in registers and merged into the bins once per run, not once per triangle.
    """
    stack = np.empty(STACK, np.int32)
    bin_count = np.zeros((3, n_bins), np.int64)
    bin_box = np.empty((3, n_bins, 6))
    right_area = np.empty(n_bins)
    low = np.empty(3)
    high = np.empty(3)
    scale = np.empty(3)
    child_box = np.empty((2, 6))
    bounds = np.empty((STACK, 6))  # the centre bounds (min, max of min + max per axis) of each stacked node
    stack[0] = root
    _centre_bounds(prims, start[root], start[root] + count[root], bounds, 0)
    top = 1
    n_nodes = first_free
    splits = 0
    while top > 0 and splits != max_splits:
        splits += 1
        top -= 1
        node = stack[top]
        s = start[node]
        c = count[node]
        if c <= leaf_size:
            continue
        nb = min(n_bins, c)  # small ranges: as many bins as triangles (clearing 16 bins cost more)
        for k in range(3):
            low[k] = bounds[top, k]
            high[k] = bounds[top, 3 + k]
        for k in range(3):
            scale[k] = nb / (high[k] - low[k]) if high[k] > low[k] else 0.0
            for b in range(nb):
                bin_count[k, b] = 0
                for j in range(3):
                    bin_box[k, b, j] = np.inf
                    bin_box[k, b, 3 + j] = -np.inf
        l0, l1, l2, s0, s1, s2 = low[0], low[1], low[2], scale[0], scale[1], scale[2]
        c0 = c1 = c2 = -1
        run = 0
        rx = ry = rz = np.inf
        hx = hy = hz = -np.inf
        for i in range(s, s + c + 1):  # one pass bins all three axes, a run of rows at a time
            if i < s + c:
                b0 = min(int((prims[i, 0] + prims[i, 3] - l0) * s0), nb - 1)
                b1 = min(int((prims[i, 1] + prims[i, 4] - l1) * s1), nb - 1)
                b2 = min(int((prims[i, 2] + prims[i, 5] - l2) * s2), nb - 1)
                if b0 == c0 and b1 == c1 and b2 == c2:
                    run += 1
                    rx, ry, rz = min(rx, prims[i, 0]), min(ry, prims[i, 1]), min(rz, prims[i, 2])
                    hx, hy, hz = max(hx, prims[i, 3]), max(hy, prims[i, 4]), max(hz, prims[i, 5])
                    continue
            if run:
                for k in range(3):
                    b = c0 if k == 0 else (c1 if k == 1 else c2)
                    bin_count[k, b] += run
                    bin_box[k, b, 0] = min(bin_box[k, b, 0], rx)
                    bin_box[k, b, 1] = min(bin_box[k, b, 1], ry)
                    bin_box[k, b, 2] = min(bin_box[k, b, 2], rz)
                    bin_box[k, b, 3] = max(bin_box[k, b, 3], hx)
                    bin_box[k, b, 4] = max(bin_box[k, b, 4], hy)
                    bin_box[k, b, 5] = max(bin_box[k, b, 5], hz)
            if i < s + c:
                c0, c1, c2 = b0, b1, b2
                run = 1
                rx, ry, rz = prims[i, 0], prims[i, 1], prims[i, 2]
                hx, hy, hz = prims[i, 3], prims[i, 4], prims[i, 5]
        best_cost = np.inf
        best_axis = -1
        best_bin = -1
        for k in range(3):
            if scale[k] == 0.0:
                continue
            _suffix_areas(bin_count[k], bin_box[k], nb, right_area)
            n_left = 0
            lx, ly, lz, hx, hy, hz = np.inf, np.inf, np.inf, -np.inf, -np.inf, -np.inf
            for b in range(nb - 1):
                if bin_count[k, b] == 0:
                    continue
                n_left += bin_count[k, b]
                if n_left == c:
                    break
                lx, ly, lz = min(lx, bin_box[k, b, 0]), min(ly, bin_box[k, b, 1]), min(lz, bin_box[k, b, 2])
                hx, hy, hz = max(hx, bin_box[k, b, 3]), max(hy, bin_box[k, b, 4]), max(hz, bin_box[k, b, 5])
                dx, dy, dz = hx - lx, hy - ly, hz - lz
                cost = (dx * dy + dy * dz + dz * dx) * n_left + right_area[b + 1] * (c - n_left)
                if cost < best_cost:
                    best_cost = cost
                    best_axis = k
                    best_bin = b
        if top + 2 > STACK:
            return -1
        if best_axis < 0:
            split = s + c // 2
            _range_box(prims, s, split, child_box, 0)
            _range_box(prims, split, s + c, child_box, 1)
            _centre_bounds(prims, s, split, bounds, top + 1)
            _centre_bounds(prims, split, s + c, bounds, top)
        else:
            _bins_box(bin_count[best_axis], bin_box[best_axis], 0, best_bin + 1, child_box, 0)
            _bins_box(bin_count[best_axis], bin_box[best_axis], best_bin + 1, nb, child_box, 1)
            k = best_axis
            lk, sk = low[k], scale[k]
            # the partition also gathers both sides' centre bounds: each row is classified once
            la0 = la1 = la2 = lb0 = lb1 = lb2 = np.inf
            ha0 = ha1 = ha2 = hb0 = hb1 = hb2 = -np.inf
            i = s
            j = s + c - 1
            while i <= j:
                x0 = prims[i, 0] + prims[i, 3]
                x1 = prims[i, 1] + prims[i, 4]
                x2 = prims[i, 2] + prims[i, 5]
                xk = x0 if k == 0 else (x1 if k == 1 else x2)
                if min(int((xk - lk) * sk), nb - 1) <= best_bin:
                    la0, la1, la2 = min(la0, x0), min(la1, x1), min(la2, x2)
                    ha0, ha1, ha2 = max(ha0, x0), max(ha1, x1), max(ha2, x2)
                    i += 1
                else:
                    lb0, lb1, lb2 = min(lb0, x0), min(lb1, x1), min(lb2, x2)
                    hb0, hb1, hb2 = max(hb0, x0), max(hb1, x1), max(hb2, x2)
                    f = order[i]
                    order[i] = order[j]
                    order[j] = f
                    for m in range(6):
                        x = prims[i, m]
                        prims[i, m] = prims[j, m]
                        prims[j, m] = x
                    j -= 1
            split = i
            bounds[top + 1, 0], bounds[top + 1, 1], bounds[top + 1, 2] = la0, la1, la2
            bounds[top + 1, 3], bounds[top + 1, 4], bounds[top + 1, 5] = ha0, ha1, ha2
            bounds[top, 0], bounds[top, 1], bounds[top, 2] = lb0, lb1, lb2
            bounds[top, 3], bounds[top, 4], bounds[top, 5] = hb0, hb1, hb2
        a = n_nodes
        b = n_nodes + 1
        n_nodes += 2
        left[node] = a
        right[node] = b
        left[a] = right[a] = left[b] = right[b] = -1
        start[a] = s
        count[a] = split - s
        start[b] = split
        count[b] = s + c - split
        for m in range(6):
            box[a, m] = child_box[0, m]
            box[b, m] = child_box[1, m]
        stack[top] = b
        stack[top + 1] = a
        top += 2
    return n_nodes


@kernel(inner=True)
def _centre_bounds(prims: NDArray[np.float64], first: int, end: int, out: NDArray[np.float64], row: int) -> None:
    """out[row] = (min, max) over prims rows first, …, end − 1 of min + max per axis (twice the box centre)."""
    for m in range(3):
        out[row, m] = np.inf
        out[row, 3 + m] = -np.inf
    for i in range(first, end):
        for m in range(3):
            x = prims[i, m] + prims[i, 3 + m]
            out[row, m] = min(out[row, m], x)
            out[row, 3 + m] = max(out[row, 3 + m], x)


@kernel(inner=True)
def _bins_box(bin_count: NDArray[np.int64], bin_box: NDArray[np.float64], first: int, end: int, out: NDArray[np.float64], row: int) -> None:
    """out[row] = the union of the boxes of the non-empty bins first, …, end − 1."""
    for m in range(3):
        out[row, m] = np.inf
        out[row, 3 + m] = -np.inf
    for b in range(first, end):
        if bin_count[b]:
            for m in range(3):
                out[row, m] = min(out[row, m], bin_box[b, m])
                out[row, 3 + m] = max(out[row, 3 + m], bin_box[b, 3 + m])


@kernel(inner=True)
def _range_box(prims: NDArray[np.float64], first: int, end: int, out: NDArray[np.float64], row: int) -> None:
    """out[row] = the union of the boxes of prims rows first, …, end − 1."""
    for m in range(3):
        out[row, m] = np.inf
        out[row, 3 + m] = -np.inf
    for i in range(first, end):
        for m in range(3):
            out[row, m] = min(out[row, m], prims[i, m])
            out[row, 3 + m] = max(out[row, 3 + m], prims[i, 3 + m])


@kernel(inner=True)
def _suffix_areas(bin_count: NDArray[np.int64], bin_box: NDArray[np.float64], n_bins: int, area: NDArray[np.float64]) -> None:
    """area[b] = half the surface area of the union of the boxes of bins b, b+1, … < n_bins"""
    lx, ly, lz, hx, hy, hz = np.inf, np.inf, np.inf, -np.inf, -np.inf, -np.inf
    for b in range(n_bins - 1, -1, -1):
        if bin_count[b]:
            lx, ly, lz = min(lx, bin_box[b, 0]), min(ly, bin_box[b, 1]), min(lz, bin_box[b, 2])
            hx, hy, hz = max(hx, bin_box[b, 3]), max(hy, bin_box[b, 4]), max(hz, bin_box[b, 5])
        dx, dy, dz = hx - lx, hy - ly, hz - lz
        area[b] = dx * dy + dy * dz + dz * dx if dx >= 0.0 else 0.0


@kernel(inner=True)
def _push_nearer_last(stack: NDArray[np.int32], key: NDArray[np.float64], top: int, a: int, key_a: float, b: int, key_b: float,
                      bound: float) -> int:
    """Push the children whose key is below ``bound``, the farther first so that the nearer one is
    popped (visited) first; returns the new stack top."""
    if key_a > key_b:
        a, key_a, b, key_b = b, key_b, a, key_a
    if key_b < bound:
        stack[top] = b
        key[top] = key_b
        top += 1
    if key_a < bound:
        stack[top] = a
        key[top] = key_a
        top += 1
    return top


@kernel
def _pack_nodes(left: NDArray[np.int32], right: NDArray[np.int32], start: NDArray[np.int32], count: NDArray[np.int32], box: NDArray[np.float64], pad: float,
                child_ref: NDArray[np.int32], child_box: NDArray[np.float32]) -> int:
    """The ray layout: one row per internal node holding both children's boxes and references.

    Rows are numbered in pre-order (a node's left child, when internal, is the next row), so a
    nearer-first descent reads memory mostly forwards.  ``child_ref[row]`` is (ref a, count a,
    ref b, count b): an internal child is its row (ref >= 0), a leaf child is ref = −1 − first
    slot with its triangle count.  ``child_box[row]`` is [box a min, box a max, box b min, box b
    max], widened by ``pad`` and rounded outwards to float32 (a box only ever grows, so no hit
    is culled).  A mesh that is one leaf gets one row: that leaf beside an empty leaf.  Returns
    the number of rows.
    """
    n = left.shape[0]
    row_of = np.full(n, -1, np.int32)
    stack = np.empty(STACK, np.int32)
    rows = 0
    if left[0] < 0:
        child_ref[0, 0] = -1 - start[0]
        child_ref[0, 1] = count[0]
        child_ref[0, 2] = -1
        child_ref[0, 3] = 0
        for k in range(6):
            child_box[0, k] = _outward(box[0, k], pad, k < 3)
            child_box[0, 6 + k] = child_box[0, k]
        return 1
    stack[0] = 0
    top = 1
    while top > 0:  # pre-order numbering of the internal nodes
        top -= 1
        node = stack[top]
        row_of[node] = rows
        rows += 1
        if top + 2 > STACK:
            return -1
        if left[right[node]] >= 0:
            stack[top] = right[node]
            top += 1
        if left[left[node]] >= 0:
            stack[top] = left[node]
            top += 1
    for node in range(n):
        row = row_of[node]
        if row < 0:
            continue
        for side in range(2):
            child = left[node] if side == 0 else right[node]
            if left[child] >= 0:
                child_ref[row, 2 * side] = row_of[child]
                child_ref[row, 2 * side + 1] = 0
            else:
                child_ref[row, 2 * side] = -1 - start[child]
                child_ref[row, 2 * side + 1] = count[child]
            for k in range(6):
                child_box[row, 6 * side + k] = _outward(box[child, k], pad, k < 3)
    return rows


@kernel(inner=True)
def _outward(x: float, pad: float, lower: bool) -> np.float32:
    """x − pad (``lower``) or x + pad as a float32 on the outer side of the exact value."""
    if lower:
        x -= pad
        y = np.float32(x)
        return np.nextafter(y, np.float32(-np.inf)) if y > x else y
    x += pad
    y = np.float32(x)
    return np.nextafter(y, np.float32(np.inf)) if y < x else y


@kernel
def _gather_prims(vertices: NDArray[np.float64], triangles: NDArray[np.int32], order: NDArray[np.int32], prims: NDArray[np.float64]) -> None:
    """Row i of ``prims`` = [box min, box max] of triangle ``order[i]``."""
    for i in range(order.shape[0]):
        a, b, c = triangles[order[i], 0], triangles[order[i], 1], triangles[order[i], 2]
        for k in range(3):
            x, y, z = vertices[a, k], vertices[b, k], vertices[c, k]
            low = min(x, y, z)
            high = max(x, y, z)
            prims[i, k] = low
            prims[i, 3 + k] = high


@kernel
def _gather_corners(vertices: NDArray[np.float64], triangles: NDArray[np.int32], order: NDArray[np.int32], corners: NDArray[np.float64],
                    indices: NDArray[np.int32]) -> None:
    """Row i of ``corners`` = the three corners (9 coordinates) and of ``indices`` the vertex ids
    of triangle ``order[i]``."""
    for i in range(order.shape[0]):
        for j in range(3):
            v = triangles[order[i], j]
            indices[i, j] = v
            for k in range(3):
                corners[i, 3 * j + k] = vertices[v, k]
