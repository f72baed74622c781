"""The 4-wide ray layout: the binary tree collapsed into nodes of up to four children.

Each wide node is one 128-byte row (two cache lines, aligned): the float32 boxes of its four
children in structure-of-arrays order (min x of the four, min y, min z, max x, max y, max z),
then their four references and four triangle counts (int32).  A ray then tests four boxes per
row fetched, and a traversal touches about half as many rows as the binary tree's.  The
collapse follows Wald, Benthin & Boulos (2008): starting from a binary node's two children, the
internal child of largest surface area is replaced by its two children until there are four
(or only leaves).  Rows are numbered in pre-order.

Boxes are widened by ``pad`` and rounded outwards to float32 (a box only grows, so no hit is
culled); an unused slot holds the empty box [+inf, −inf], which every ray misses.

I. Wald, C. Benthin, S. Boulos, "Getting rid of packets: efficient SIMD single-ray traversal
using multi-branching BVHs", IEEE Symposium on Interactive Ray Tracing 2008.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

from ..._numba import kernel
from ._build import STACK, _outward

WIDTH = 4
ROW = 32  # float32 entries per row: 24 box coordinates, 4 references, 4 counts
REF = 24  # first reference column (int32 view)
COUNT = 28  # first count column (int32 view)


@kernel(inner=True)
def _half_area(box: npt.NDArray[np.float64], node: int) -> float:
    dx = box[node, 3] - box[node, 0]
    dy = box[node, 4] - box[node, 1]
    dz = box[node, 5] - box[node, 2]
    area: float = dx * dy + dy * dz + dz * dx
    return area


@kernel
def _collapse_wide(left: npt.NDArray[np.int32], right: npt.NDArray[np.int32], start: npt.NDArray[np.int32],
                   count: npt.NDArray[np.int32], box: npt.NDArray[np.float64], pad: float,
                   rows: npt.NDArray[np.float32], refs: npt.NDArray[np.int32]) -> int:
    """Fill ``rows`` (float32, (R, 32)) and its int32 view ``refs`` with the wide layout of the
    binary tree; returns the number of rows (−1 on stack overflow).

    A child reference is its row (>= 0) for an internal child and −1 − first slot for a leaf
    (with its triangle count); an unused slot is a leaf of 0 triangles with the empty box.
    """
    n = left.shape[0]
    row_of = np.full(n, -1, np.int32)
    members = np.full((max(n // 2, 1), WIDTH), -1, np.int32)
    stack = np.empty(STACK, np.int32)
    kids = np.empty(WIDTH, np.int32)
    n_rows = 0
    if n == 0:
        return 0
    stack[0] = 0
    top = 1
    while top > 0:
        top -= 1
        node = stack[top]
        row = n_rows
        n_rows += 1
        row_of[node] = row
        if left[node] < 0:  # the whole tree is one leaf
            kids[0] = node
            k = 1
        else:
            kids[0] = left[node]
            kids[1] = right[node]
            k = 2
            while k < WIDTH:
                pick = -1
                best = -1.0
                for j in range(k):
                    if left[kids[j]] >= 0:
                        area = _half_area(box, kids[j])
                        if area > best:
                            best = area
                            pick = j
                if pick < 0:
                    break
                expanded = kids[pick]
                kids[pick] = left[expanded]
                kids[k] = right[expanded]
                k += 1
        for j in range(WIDTH):
            members[row, j] = kids[j] if j < k else -1
        if top + WIDTH > STACK:
            return -1
        for j in range(k - 1, -1, -1):  # pre-order: the first internal child gets the next row
            if left[kids[j]] >= 0 and kids[j] != node:
                stack[top] = kids[j]
                top += 1
    for row in range(n_rows):
        for j in range(WIDTH):
            child = members[row, j]
            if child < 0:
                for k in range(3):
                    rows[row, k * WIDTH + j] = np.inf
                    rows[row, (3 + k) * WIDTH + j] = -np.inf
                refs[row, REF + j] = -1
                refs[row, COUNT + j] = 0
                continue
            for k in range(6):
                rows[row, k * WIDTH + j] = _outward(box[child, k], pad, k < 3)
            if left[child] >= 0:
                refs[row, REF + j] = row_of[child]
                refs[row, COUNT + j] = 0
            else:
                refs[row, REF + j] = -1 - start[child]
                refs[row, COUNT + j] = count[child]
    return n_rows
