"""The shared array kernels: union-find, counting sort, Morton codes and row hashing.

Each lives here once, under a public name, for every package that needs it (connectivity,
analysis, repair, orientation, normals, the spatial index, decimation; later remeshing, hole
filling and voxelization).  They work on flat arrays: callers cast indices to int32 and pass
the same dtypes every time, so each kernel compiles one signature.

- :func:`union_find` — connected components of ``n`` nodes joined by pairs, labels numbered
  in the order of each component's smallest node (path halving, union by smaller root);
- :func:`counting_sort` — the indices of integer keys grouped by key, stable, in O(n + k);
- :func:`morton_codes` (and :func:`spread_bits`) — Z-order codes of points quantised in a box
  (Morton 1966): the bits of the three coordinates interleaved, ``x`` at bit 3i, ``y`` at
  3i + 1, ``z`` at 3i + 2;
- :func:`group_equal_rows`, :func:`repeated_rows` — exact equality of rows of 64-bit values
  through an open-addressing hash table, O(n k): welding equal positions, duplicate faces;
- :func:`two_product` — a·b as an exact sum of two floats (Dekker 1971), for exact predicates
  and correctly rounded number parsing.
"""

from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._numba import kernel
from .errors import ParameterError

__all__ = ["union_find", "counting_sort", "sort_range", "spread_bits", "morton_codes", "group_equal_rows", "repeated_rows",
           "two_product"]


# ---------------------------------------------------------------------- union-find
@kernel
def union_find(n: int, a: NDArray[np.int32], b: NDArray[np.int32]) -> tuple[int, NDArray[np.int32]]:
    """Connected components of ``n`` nodes joined by the pairs ``(a[i], b[i])`` (int32 arrays).

    Returns ``(count, labels)``: ``labels`` (n,) int32 in ``0..count-1``, numbered in the order
    of each component's smallest node.  Path halving keeps the trees flat; the smaller root
    becomes the parent, so every root is its component's smallest node.
    """
    parent = np.empty(n, np.int32)  # np.empty and loops: np.arange().astype() doubles the compile time
    for x in range(n):
        parent[x] = x
    for i in range(a.shape[0]):
        x, y = a[i], b[i]
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        while parent[y] != y:
            parent[y] = parent[parent[y]]
            y = parent[y]
        if x != y:
            if x < y:
                parent[y] = x
            else:
                parent[x] = y
    labels = np.empty(n, np.int32)
    count = 0
    for x in range(n):
        r = x
        while parent[r] != r:
            r = parent[r]
        parent[x] = r
        if r == x:
            labels[x] = count
            count += 1
        else:
            labels[x] = labels[r]
    return count, labels


# ---------------------------------------------------------------------- counting sort
@kernel
def counting_sort(keys: NDArray[np.int32], offsets: NDArray[np.int64]) -> NDArray[np.int32]:
    """Indices of ``keys`` (int32 in ``0..k-1``) grouped by key, stable within a key, as int32.

    ``offsets`` (k+1,) int64 are the CSR starts of the key counts (``offsets[key]`` is where the
    key's run begins); the caller has them anyway (``np.cumsum`` of ``np.bincount(keys)``).
    """
    fill = offsets[:-1].copy()
    order = np.empty(len(keys), dtype=np.int32)
    for i in range(len(keys)):
        k = keys[i]
        order[fill[k]] = i
        fill[k] += 1
    return order


# ---------------------------------------------------------------------- Morton codes
MORTON_BITS = 21
"""Bits per axis of a 63-bit Morton code."""


def spread_bits(x: ArrayLike) -> NDArray[np.uint64]:
    """The low 21 bits of each uint64 in ``x`` moved to bits 0, 3, 6, …, 60 (two zero bits after each)."""
    y = np.asarray(x, dtype=np.uint64) & np.uint64(0x1FFFFF)
    y = (y | (y << np.uint64(32))) & np.uint64(0x1F00000000FFFF)
    y = (y | (y << np.uint64(16))) & np.uint64(0x1F0000FF0000FF)
    y = (y | (y << np.uint64(8))) & np.uint64(0x100F00F00F00F00F)
    y = (y | (y << np.uint64(4))) & np.uint64(0x10C30C30C30C30C3)
    return cast("NDArray[np.uint64]", (y | (y << np.uint64(2))) & np.uint64(0x1249249249249249))  # numpy: Any


def morton_codes(points: ArrayLike, box: ArrayLike | None = None, *, bits: int = MORTON_BITS,
                 cube: bool = False) -> NDArray[np.uint64]:
    """(n,) uint64 Morton codes of ``points`` (n, 3) quantised to ``bits`` bits per axis in ``box``.

    Each coordinate becomes ``q = ⌊clip((p − low) · s, 0, 2^bits − 1)⌋`` with the scale
    ``s = (2^bits − 1) / extent``, and the code interleaves the bits of ``q_x, q_y, q_z``.

    Parameters
    ----------
    points : (n, 3) array_like of float
    box : (2, 3) array_like, optional
        ``[low, high]`` of the quantisation grid; default the points' bounding box.  Points
        outside it are clamped to its faces.
    bits : int, default 21
        Bits per axis, 1 to 21 (63-bit codes at 21).
    cube : bool, default False
        Scale every axis by the longest extent (cubic cells, as a space-filling curve for
        partitioning wants) instead of each axis by its own (the finest grid per axis).
        An axis of zero (or subnormal) extent gets code bits 0.
    """
    points = np.asarray(points, dtype=np.float64)
    if box is None:
        box = np.stack([points.min(axis=0), points.max(axis=0)]) if len(points) else np.zeros((2, 3))
    box = np.asarray(box, dtype=np.float64)
    bits = int(bits)
    if not 1 <= bits <= MORTON_BITS:
        raise ParameterError(f"bits must lie in 1..{MORTON_BITS}, got {bits}")
    top = float((1 << bits) - 1)
    extent = box[1] - box[0]
    if cube:
        extent = np.full(3, extent.max())
    with np.errstate(divide="ignore", over="ignore"):
        scale = top / extent
    # An axis of zero extent, or one so thin (subnormal) that top / extent overflows, gets bits 0.
    scale[~(extent > 0) | ~np.isfinite(scale)] = 0.0
    q = np.clip((points - box[0]) * scale, 0.0, top).astype(np.uint64)
    return cast("NDArray[np.uint64]",  # numpy types the shifts of uint64 arrays as Any
                spread_bits(q[:, 0]) | (spread_bits(q[:, 1]) << np.uint64(1)) | (spread_bits(q[:, 2]) << np.uint64(2)))


# ---------------------------------------------------------------------- row hashing
def group_equal_rows(rows: ArrayLike) -> tuple[NDArray[np.int32], NDArray[np.int64]]:
    """Groups of equal rows of a (n, k) array of 64-bit values, by an exact hash table.

    Returns ``inverse`` (n,) int32, the group of each row numbered by first appearance, and
    ``first`` (G,) int64, the first row of each group (so ``rows[first]`` are the distinct
    rows in order of appearance and ``rows[first][inverse] == rows``).  Float rows are
    compared by value with −0.0 equal to 0.0 (their bits otherwise); integer rows exactly.
    """
    rows = _row_bits(rows)
    n = rows.shape[0]
    inverse = np.empty(n, dtype=np.int32)
    first = np.empty(n, dtype=np.int64)
    groups = _group_rows(rows, inverse, first)
    return inverse, first[:groups].copy()


def repeated_rows(rows: ArrayLike) -> NDArray[np.bool_]:
    """(n,) bool: the row equals an earlier row (see :func:`group_equal_rows`)."""
    inverse, first = group_equal_rows(rows)
    return cast("NDArray[np.bool_]", first[inverse] != np.arange(len(inverse)))  # __ne__ is typed Any


def _row_bits(values: ArrayLike) -> NDArray[np.int64]:
    """``rows`` as a C-contiguous (n, k) int64 array of their bits (one kernel signature)."""
    rows: NDArray[np.generic] = np.asarray(values)
    if rows.ndim == 1:
        rows = rows[:, None]
    if rows.ndim != 2 or rows.dtype.kind not in "fiub":
        raise ParameterError(f"rows must be a 2-D array of numbers, got dtype {rows.dtype} and shape {rows.shape}")
    if rows.dtype.kind == "f":
        rows = np.add(rows, 0.0, dtype=np.float64)  # -0.0 + 0.0 is 0.0: one position (and one copy)
    elif rows.dtype not in (np.int64, np.uint64):
        rows = rows.astype(np.int64)
    return np.ascontiguousarray(rows).view(np.int64)


@kernel
def _group_rows(rows: NDArray[np.int64], inverse: NDArray[np.int32], first: NDArray[np.int64]) -> int:
    """Fill ``inverse`` and ``first`` (see :func:`group_equal_rows`); returns the number of groups.

    Each row hashes through a multiplicative fold of its words and murmur3's 64-bit finaliser,
    so the slot bits depend on every input bit (float32 values widened to float64 have zero low
    words); collisions probe linearly in a table of at least 2n slots.
    """
    n, k = rows.shape
    size = 1
    while size < 2 * n:
        size *= 2
    table = np.empty(size, np.int64)
    for empty in range(size):
        table[empty] = -1
    mask = np.uint64(size - 1)
    shift = np.uint64(33)
    groups = 0
    for i in range(n):
        h = np.uint64(0x2545F4914F6CDD1D)
        for j in range(k):
            h = (h ^ np.uint64(rows[i, j])) * np.uint64(0x100000001B3)
        h ^= h >> shift
        h *= np.uint64(0xFF51AFD7ED558CCD)
        h ^= h >> shift
        h *= np.uint64(0xC4CEB9FE1A85EC53)
        h ^= h >> shift
        slot = np.int64(h & mask)
        while True:
            other = table[slot]
            if other < 0:
                table[slot] = i
                first[groups] = i
                inverse[i] = groups
                groups += 1
                break
            same = True
            for j in range(k):
                if rows[other, j] != rows[i, j]:
                    same = False
                    break
            if same:
                inverse[i] = inverse[other]
                break
            slot = (slot + 1) & (size - 1)
    return groups


@kernel(inner=True)
def sort_range(keys: NDArray[np.int64] | NDArray[np.float64], start: int, end: int) -> None:
    """Sort ``keys[start:end]`` in place: insertion sort for the usual few keys (a bucket of a vertex's
    sides, a ray's crossings), heapsort (O(k log k)) for a big range (``np.sort`` of a slice inside a
    kernel would add seconds to its compile)."""
    if end - start > 24:
        _heapsort(keys, start, end)
        return
    for i in range(start + 1, end):
        key = keys[i]
        j = i - 1
        while j >= start and keys[j] > key:
            keys[j + 1] = keys[j]
            j -= 1
        keys[j + 1] = key


@kernel(inner=True)
def _heapsort(keys: NDArray[np.int64] | NDArray[np.float64], start: int, end: int) -> None:
    """Sort ``keys[start:end]`` in place (a max-heap, then repeated extraction)."""
    n = end - start
    for root in range(n // 2 - 1, -1, -1):
        _sift_down(keys, start, root, n)
    for last in range(n - 1, 0, -1):
        top = keys[start]
        keys[start] = keys[start + last]
        keys[start + last] = top
        _sift_down(keys, start, 0, last)


@kernel(inner=True)
def _sift_down(keys: NDArray[np.int64] | NDArray[np.float64], start: int, root: int, n: int) -> None:
    """Move ``keys[start + root]`` down the heap of the first ``n`` keys from ``start``."""
    value = keys[start + root]
    while True:
        child = 2 * root + 1
        if child >= n:
            break
        if child + 1 < n and keys[start + child + 1] > keys[start + child]:
            child += 1
        if keys[start + child] <= value:
            break
        keys[start + root] = keys[start + child]
        root = child
    keys[start + root] = value


# ---------------------------------------------------------------------- exact products
@kernel(inner=True)
def two_product(a: float, b: float) -> tuple[float, float]:
    """(p, e) with p = fl(a·b) and p + e = a·b exactly: Veltkamp's split into 26-bit halves and
    Dekker's product, so no fused multiply-add is needed (T. J. Dekker, "A floating-point
    technique for extending the available precision", Numerische Mathematik 18, 1971)."""
    p = a * b
    c = 134217729.0 * a
    ah = c - (c - a)
    al = a - ah
    c = 134217729.0 * b
    bh = c - (c - b)
    bl = b - bh
    err = ((ah * bh - p) + ah * bl + al * bh) + al * bl
    return p, err
