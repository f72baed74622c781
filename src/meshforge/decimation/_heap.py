"""An indexed 4-ary min-heap over flat arrays, for the greedy engines (edge collapse, vertex removal).

Every item (an edge, a vertex) has at most one entry.  An entry is one uint64: the float32 bits
of the item's key in the high half (for keys >= 0 the bit order is the numeric order) and the
item id in the low half, so comparing two entries is one integer comparison, and equal keys
are ordered by id (the heap's order is deterministic).  ``pos[item]`` is the entry's slot, or
−1 when the item is not in the heap.

Why indexed: when a collapse changes the cost of the edges around it, each entry is moved
from where it is.  Most entries live in the bottom levels, so an update usually moves an entry
by a level or two, where a heap with lazy deletion would have to sift every stale entry down
from the top when it surfaces.  Why 4-ary: a node's four children fill half a cache line, so a
sift-down from the top touches half as many lines as in a binary heap (J. W. J. Williams,
*Algorithm 232: Heapsort*, CACM 1964; D. B. Johnson, *Priority queues with update and finding
minimum spanning trees*, IPL 1975, for d-ary heaps).

The key of an item is given as a float64 and stored in float32: the order of two keys closer
than float32's precision falls back to the item ids.  The caller keeps the exact key.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel

_inner = kernel(inner=True, refcount=False)
_small = kernel(inner=True, refcount=False, inline=True)  # one-liners and single call sites: inlined

LOW = np.uint64(0xFFFFFFFF)
SHIFT = np.uint64(32)


@_small
def entry_of(key: float, item: int, f32: NDArray[np.float32], u32: NDArray[np.uint32]) -> np.uint64:
    """The entry of ``item`` with ``key`` (>= 0).  ``f32`` is a (1,) float32 scratch, ``u32`` its uint32 view."""
    f32[0] = key
    return (np.uint64(u32[0]) << SHIFT) | np.uint64(item)


@_small
def as_int64(x: Any) -> int:
    """``x`` as an int64 scalar.  The kernels' scalar parameters are annotated ``int``; where a kernel
    must pin an int64 (a heap slot, or a half-edge for the editing core's guards, compiled for int64
    only), it converts with this: numba sees ``np.int64``, the type checker the ``int`` the callee takes."""
    return np.int64(x)  # type: ignore[return-value]  # numpy's int64 is not an int to mypy; the kernels need it


@_small
def item_of(entry: np.uint64) -> int:
    return as_int64(entry & LOW)


@_inner
def _sift_up(heap: NDArray[np.uint64], pos: NDArray[np.int32], i: int) -> None:
    x = heap[i]
    while i > 0:
        parent = (i - 1) >> 2
        y = heap[parent]
        if y <= x:
            break
        heap[i] = y
        pos[y & LOW] = i
        i = parent
    heap[i] = x
    pos[x & LOW] = i


@_inner
def _sift_down(heap: NDArray[np.uint64], pos: NDArray[np.int32], i: int, size: int) -> None:
    x = heap[i]
    while True:
        first = 4 * i + 1
        if first >= size:
            break
        best = first
        y = heap[first]
        for j in range(first + 1, min(first + 4, size)):
            z = heap[j]
            if z < y:
                y = z
                best = j
        if y >= x:
            break
        heap[i] = y
        pos[y & LOW] = i
        i = best
    heap[i] = x
    pos[x & LOW] = i


@_inner
def heap_build(heap: NDArray[np.uint64], pos: NDArray[np.int32], size: int) -> None:
    """Heap order for ``heap[:size]`` (Floyd's bottom-up construction, O(size)); sets ``pos``."""
    for i in range(size):
        pos[heap[i] & LOW] = i
    for i in range((size - 2) // 4, -1, -1):
        _sift_down(heap, pos, i, size)


@_inner
def _replace(heap: NDArray[np.uint64], pos: NDArray[np.int32], i: int, entry: np.uint64, size: int) -> None:
    """Put ``entry`` in slot i (of a heap of ``size``) and restore the order around it."""
    old = heap[i]
    heap[i] = entry
    if entry < old:
        _sift_up(heap, pos, i)
    else:
        _sift_down(heap, pos, i, size)


@_inner
def heap_set(heap: NDArray[np.uint64], pos: NDArray[np.int32], size: int, entry: np.uint64) -> int:
    """Insert ``entry``, or move its item's entry to the new key; returns the new size."""
    i = as_int64(pos[entry & LOW])
    if i < 0:
        heap[size] = entry
        _sift_up(heap, pos, size)
        return size + 1
    _replace(heap, pos, i, entry, size)
    return size


@_inner
def heap_remove(heap: NDArray[np.uint64], pos: NDArray[np.int32], size: int, item: int) -> int:
    """Remove ``item``'s entry if it has one; returns the new size."""
    i = as_int64(pos[item])
    if i < 0:
        return size
    pos[item] = -1
    size -= 1
    if i < size:
        _replace(heap, pos, i, heap[size], size)
    return size


@_small
def heap_pop(heap: NDArray[np.uint64], pos: NDArray[np.int32], size: int) -> int:
    """Remove the top entry; returns the new size (read the top as ``heap[0]`` before)."""
    new_size: int = heap_remove(heap, pos, size, item_of(heap[0]))
    return new_size
