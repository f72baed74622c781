"""An occupancy grid that answers :meth:`BVH.contains` without a ray wherever the surface is far.

The bounding box of a closed mesh is cut into a grid of about two cells per triangle.  Cell
indices come from one monotone function per axis, i(x) = min(⌊(x − low)·scale⌋, n − 1) (a
rounded subtraction and product of non-negative numbers never decrease with x), and every
triangle marks the cells from i(box min) to i(box max) of its bounding box.  A point whose cell
is unmarked therefore lies in no triangle's box, so not on the surface: for every triangle
some coordinate of the point falls outside the triangle's range (i is monotone).  The unmarked
cells are then split into face-connected components (a flood fill).  The union of a
component's cells is a connected region that no triangle meets, and the winding number of a
closed surface is constant on such a region (it changes only across the surface), so one
exact axis ray from one point of each component gives the answer for every point in it.

Only points in marked cells, near the surface, still cast a ray, and only up to the nearest
unmarked cell of known winding number along one of the six axis directions (the one with the
fewest marked cells in between): its winding number plus the signed crossings before that cell
is the point's.  No triangle's box reaches that cell, so each triangle the ray crosses lies
wholly before it or wholly after it along the axis, which the cell indices of its ends decide
exactly.  The answers are those of
the ray path (exact winding numbers of a closed surface), not an approximation: the grid only
decides where the same value is already known.  Meshes whose triangles' boxes would mark more
than ``MARK_BUDGET`` cells per grid cell (long slivers across the box) get no grid.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..._numba import kernel
from ._rays import _axis_frame, _watertight

CELLS_PER_TRIANGLE = 2.0
"""The grid has about this many cells per triangle (at least ``MIN_CELLS``, at most ``MAX_CELLS``)."""

MIN_CELLS, MAX_CELLS = 4096, 1 << 22
MARK_BUDGET = 8
"""A triangle marks the cells its box spans; more than this many marks per cell in all: no grid."""

NEAR, INSIDE, OUTSIDE = 0, 1, 2
"""Cell states: marked (a point there casts its ray), and unmarked with the component's answer."""


def grid_shape(low: NDArray[np.float64], high: NDArray[np.float64], n_faces: int) -> tuple[NDArray[np.int32], NDArray[np.float64]] | None:
    """Cells per axis and the scale n / extent of each, about ``CELLS_PER_TRIANGLE`` cells per
    triangle in near-cubic cells; None for a box that is flat along an axis or so thin that
    near-cubic cells would number more than ``MAX_CELLS``."""
    extent = high - low
    if not np.all(extent > 0) or not np.all(np.isfinite(extent)):
        return None
    target = min(max(CELLS_PER_TRIANGLE * n_faces, MIN_CELLS), MAX_CELLS)
    h = float(np.prod(extent) / target) ** (1.0 / 3.0)
    dims = np.clip(np.round(extent / h), 1, 4096).astype(np.int32)
    if np.prod(dims.astype(np.int64)) > MAX_CELLS:  # a box thin along an axis: cells there would be flat
        return None
    return dims, dims / extent


@kernel(inner=True)
def _cell(x: float, low: float, scale: float, n: int) -> int:
    """The grid index of coordinate x >= low along one axis (monotone in x)."""
    return min(int((x - low) * scale), n - 1)


@kernel
def _face_cells(corners: NDArray[np.float64], low: NDArray[np.float64], scale: NDArray[np.float64], dims: NDArray[np.int32],
                ranges: NDArray[np.int32]) -> None:
    """``ranges[f]`` = (first x, y, z cell, last x, y, z cell) of the bounding box of triangle (sorted slot) f."""
    for f in range(corners.shape[0]):
        for k in range(3):
            lo = min(corners[f, k], corners[f, 3 + k], corners[f, 6 + k])
            hi = max(corners[f, k], corners[f, 3 + k], corners[f, 6 + k])
            ranges[f, k] = _cell(lo, low[k], scale[k], dims[k])
            ranges[f, 3 + k] = _cell(hi, low[k], scale[k], dims[k])


@kernel
def _mark_cells(ranges: NDArray[np.int32], dims: NDArray[np.int32], cell_faces: NDArray[np.int32], cell_start: NDArray[np.int32]) -> None:
    """The triangles (sorted slots) whose box spans each cell of the flat C-order grid: those of
    cell c become ``cell_faces[cell_start[c]:cell_start[c + 1]]``."""
    n1, n2 = dims[1], dims[2]
    cell_start[:] = 0
    for fill in range(2):  # count per cell, then place
        for f in range(ranges.shape[0]):
            for a in range(ranges[f, 0], ranges[f, 3] + 1):
                for b in range(ranges[f, 1], ranges[f, 4] + 1):
                    row = (a * n1 + b) * n2
                    for c in range(ranges[f, 2], ranges[f, 5] + 1):
                        if fill:
                            cell_faces[cell_start[row + c]] = f
                        cell_start[row + c + 1 - fill] += 1
        if not fill:  # cell_start[c + 1] held the count of cell c: now the end of cell c
            for c in range(1, cell_start.shape[0]):
                cell_start[c] += cell_start[c - 1]
    for c in range(cell_start.shape[0] - 1, 0, -1):  # placing moved each start to its cell's end
        cell_start[c] = cell_start[c - 1]
    cell_start[0] = 0


@kernel
def _components(cell_start: NDArray[np.int32], dims: NDArray[np.int32], low: NDArray[np.float64], scale: NDArray[np.float64],
                labels: NDArray[np.int32], points: NDArray[np.float64], found: NDArray[np.bool_]) -> int:
    """Label the face-connected components of unmarked cells 1, 2, … in ``labels`` (0 for marked
    cells) by flood fill, and put in ``points[l − 1]`` a point of the component's first cell (its
    centre, moved by ulps until the cell function puts it in that cell; ``found[l − 1]`` says it
    did).  Returns the number of components."""
    n0, n1, n2 = dims[0], dims[1], dims[2]
    queue = np.empty(labels.shape[0], np.int64)
    n_labels = 0
    for seed in range(labels.shape[0]):
        labels[seed] = 0 if cell_start[seed + 1] > cell_start[seed] else -1
    for seed in range(labels.shape[0]):
        if labels[seed] >= 0:
            continue
        n_labels += 1
        index = (seed // (n1 * n2), (seed // n2) % n1, seed % n2)
        ok = True
        for k in range(3):
            x = low[k] + (index[k] + 0.5) / scale[k]
            for _ in range(64):  # rounding moves the centre by an ulp or so, if at all
                i = _cell(x, low[k], scale[k], dims[k])
                if i == index[k]:
                    break
                x = np.nextafter(x, -np.inf) if i > index[k] else np.nextafter(x, np.inf)
            ok = ok and _cell(x, low[k], scale[k], dims[k]) == index[k]
            points[n_labels - 1, k] = x
        found[n_labels - 1] = ok
        labels[seed] = n_labels
        queue[0] = seed
        head, tail = 0, 1
        while head < tail:
            cell = queue[head]
            head += 1
            a, b, c = cell // (n1 * n2), (cell // n2) % n1, cell % n2
            for step in range(6):
                if step == 0 and a > 0:
                    other = cell - n1 * n2
                elif step == 1 and a < n0 - 1:
                    other = cell + n1 * n2
                elif step == 2 and b > 0:
                    other = cell - n2
                elif step == 3 and b < n1 - 1:
                    other = cell + n2
                elif step == 4 and c > 0:
                    other = cell - 1
                elif step == 5 and c < n2 - 1:
                    other = cell + 1
                else:
                    continue
                if labels[other] < 0:
                    labels[other] = n_labels
                    queue[tail] = other
                    tail += 1
    return n_labels


@kernel
def _stops(state: NDArray[np.uint8], winding: NDArray[np.int32], dims: NDArray[np.int32], axis: NDArray[np.int32],
           stop: NDArray[np.int32], base: NDArray[np.int32]) -> None:
    """For every marked cell, the axis ray (2k for +e_k, 2k + 1 for −e_k) that reaches an unmarked
    cell of known winding number in the fewest cells: ``axis``, that cell's index along the axis
    (``stop``) and its winding number (``base``); with none on any of the six, the ray through
    the fewest cells to the grid's side (``stop`` −1, ``base`` 0)."""
    n_cells = state.shape[0]
    stride = np.array([dims[1] * dims[2], dims[2], 1], np.int64)
    best = np.full(n_cells, np.iinfo(np.int32).max, np.int32)
    for code in range(6):
        k = code // 2
        forward = code % 2 == 0
        k1 = (k + 1) % 3
        k2 = (k + 2) % 3
        n = dims[k]
        for i1 in range(dims[k1]):
            for i2 in range(dims[k2]):
                line = i1 * stride[k1] + i2 * stride[k2]
                ahead = -1
                ahead_winding = 0
                for step in range(n):
                    index = n - 1 - step if forward else step  # walk against the ray's direction
                    cell = line + index * stride[k]
                    if state[cell] != NEAR:
                        ahead = index
                        ahead_winding = winding[cell]
                        continue
                    if ahead >= 0:
                        cost = abs(ahead - index)
                    else:
                        cost = n - index if forward else index + 1
                    if cost < best[cell]:
                        best[cell] = cost
                        axis[cell] = code
                        stop[cell] = ahead
                        base[cell] = ahead_winding


@kernel
def _grid_contains(points: NDArray[np.float64], order: NDArray[np.int32], corners: NDArray[np.float64], ranges: NDArray[np.int32],
                   cell_start: NDArray[np.int32], cell_faces: NDArray[np.int32], low: NDArray[np.float64],
                   high: NDArray[np.float64], scale: NDArray[np.float64], dims: NDArray[np.int32], state: NDArray[np.uint8],
                   axis: NDArray[np.int32], stop: NDArray[np.int32], base: NDArray[np.int32], inside: NDArray[np.bool_]) -> int:
    """``inside[q]`` for the points ``order``: False outside the box; in an unmarked cell, its
    component's answer; in a marked cell, whether the cell's ``base`` winding number plus the
    signed crossings (watertight test, exact signs) of its axis ray ``axis`` with the triangles
    listed in the cells it passes before cell ``stop`` is positive.  A triangle is counted in the
    first of those cells its box spans, and only if its box ends before the stop cell (none
    straddles it: the stop cell is unmarked)."""
    n1, n2 = dims[1], dims[2]
    stride = np.array([n1 * n2, n2, 1], np.int64)
    for i in range(order.shape[0]):
        p = order[i]
        x, y, z = points[p, 0], points[p, 1], points[p, 2]
        if not (low[0] <= x <= high[0] and low[1] <= y <= high[1] and low[2] <= z <= high[2]):
            inside[p] = False
            continue
        cell = (_cell(x, low[0], scale[0], dims[0]) * n1 + _cell(y, low[1], scale[1], n1)) * n2 + _cell(z, low[2], scale[2], n2)
        if state[cell] != NEAR:
            inside[p] = state[cell] == INSIDE
            continue
        kx, ky, kz, forward, sz = _axis_frame(axis[cell])
        okx, oky, okz = points[p, kx], points[p, ky], points[p, kz]
        here = (cell // stride[kz]) % dims[kz]
        end = stop[cell]
        if end < 0 and forward:
            end = dims[kz]  # no unmarked cell ahead: up to the grid's side
        step = 1 if forward else -1
        total = 0.0
        j = here
        while j != end:
            c = cell + (j - here) * stride[kz]
            for e in range(cell_start[c], cell_start[c + 1]):
                f = cell_faces[e]
                lo, hi = ranges[f, kz], ranges[f, 3 + kz]
                if forward:
                    if hi >= end or max(lo, here) != j:
                        continue
                elif lo <= end or min(hi, here) != j:
                    continue
                if not (min(corners[f, kx], corners[f, 3 + kx], corners[f, 6 + kx]) <= okx
                        <= max(corners[f, kx], corners[f, 3 + kx], corners[f, 6 + kx])
                        and min(corners[f, ky], corners[f, 3 + ky], corners[f, 6 + ky]) <= oky
                        <= max(corners[f, ky], corners[f, 3 + ky], corners[f, 6 + ky])):
                    continue
                total += _watertight(corners, f, okx, oky, okz, kx, ky, kz, 0.0, 0.0, sz)[0]
            j += step
        inside[p] = base[cell] + total > 0.0
    return 0
