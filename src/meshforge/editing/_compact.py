"""Garbage collection, export to a face list, and the full invariant check of an :class:`EditState`."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ._state import (
    EDGE_SLOTS,
    FACE_SLOTS,
    LIVE_EDGES,
    LIVE_FACES,
    LIVE_VERTICES,
    VERTEX_SLOTS,
    next_stamp,
)

if TYPE_CHECKING:
    from ._state import EditState


@kernel(inner=True)
def _live_maps(deleted: NDArray[np.bool_], n: int) -> tuple[NDArray[np.int32], int]:
    """old → new ids of the first n slots, in order; −1 for deleted slots.  Returns (map, live count)."""
    mapping = np.full(n, -1, np.int32)
    k = 0
    for i in range(n):
        if not deleted[i]:
            mapping[i] = k
            k += 1
    return mapping, k


@kernel(inner=True)
def collect_garbage(state: EditState) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """Drop deleted elements in place, keeping the order of the rest; returns (vertex_map, edge_map, face_map).

    Maps are old → new ids over the slots in use before (−1 for deleted elements).  Half-edge
    ids follow their edges: h → 2·edge_map[h >> 1] + (h & 1).  Ids held elsewhere (heaps,
    per-element arrays of the caller) must be remapped with the returned maps.
    """
    nv, ne, nf = state.counts[VERTEX_SLOTS], state.counts[EDGE_SLOTS], state.counts[FACE_SLOTS]
    vertex_map, live_v = _live_maps(state.vertex_deleted, nv)
    edge_map, live_e = _live_maps(state.edge_deleted, ne)
    face_map, live_f = _live_maps(state.face_deleted, nf)
    for v in range(nv):  # targets are never ahead of sources: in place is safe
        w = vertex_map[v]
        if w < 0 or w == v:
            continue
        state.vertex_he[w] = state.vertex_he[v]
        state.points[w] = state.points[v]
        state.vertex_deleted[w] = False
        state.locked_vertex[w] = state.locked_vertex[v]
        state.vertex_data[w] = state.vertex_data[v]
    for e in range(ne):
        d = edge_map[e]
        if d < 0 or d == e:
            continue
        for side in range(2):
            state.he_to[2 * d + side] = state.he_to[2 * e + side]
            state.he_next[2 * d + side] = state.he_next[2 * e + side]
            state.he_prev[2 * d + side] = state.he_prev[2 * e + side]
            state.he_face[2 * d + side] = state.he_face[2 * e + side]
        state.edge_deleted[d] = False
        state.locked_edge[d] = state.locked_edge[e]
    for f in range(nf):
        g = face_map[f]
        if g < 0 or g == f:
            continue
        state.face_he[g] = state.face_he[f]
        state.face_deleted[g] = False
        state.face_data[g] = state.face_data[f]
    for h in range(2 * live_e):
        state.he_to[h] = vertex_map[state.he_to[h]]
        n = state.he_next[h]
        state.he_next[h] = 2 * edge_map[n >> 1] + (n & 1)
        p = state.he_prev[h]
        state.he_prev[h] = 2 * edge_map[p >> 1] + (p & 1)
        if state.he_face[h] >= 0:
            state.he_face[h] = face_map[state.he_face[h]]
    for v in range(live_v):
        h = state.vertex_he[v]
        if h >= 0:
            state.vertex_he[v] = 2 * edge_map[h >> 1] + (h & 1)
        state.stamp[v] = 0
    for f in range(live_f):
        h = state.face_he[f]
        state.face_he[f] = 2 * edge_map[h >> 1] + (h & 1)
    state.counts[VERTEX_SLOTS] = live_v
    state.counts[EDGE_SLOTS] = live_e
    state.counts[FACE_SLOTS] = live_f
    state.counts[LIVE_VERTICES] = live_v
    state.counts[LIVE_EDGES] = live_e
    state.counts[LIVE_FACES] = live_f
    return vertex_map, edge_map, face_map


@kernel  # an entry: EditableMesh.compact calls it from Python (kernels may call it too)
def export_faces(state: EditState) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """The live mesh as CSR faces in new ids: (vertex_map, face_map, face_indices, face_offsets).

    Each face starts at the from-vertex of its ``face_he`` (an untouched face keeps its first
    corner).  The state is not changed.
    """
    nv, nf = state.counts[VERTEX_SLOTS], state.counts[FACE_SLOTS]
    vertex_map, _ = _live_maps(state.vertex_deleted, nv)
    face_map, live_f = _live_maps(state.face_deleted, nf)
    offsets = np.zeros(live_f + 1, np.int32)
    for f in range(nf):
        g = face_map[f]
        if g < 0:
            continue
        h0 = state.face_he[f]
        n = 0
        h = h0
        while True:
            n += 1
            h = state.he_next[h]
            if h == h0:
                break
        offsets[g + 1] = n
    for g in range(live_f):
        offsets[g + 1] += offsets[g]
    indices = np.empty(offsets[live_f], np.int32)
    for f in range(nf):
        g = face_map[f]
        if g < 0:
            continue
        c = offsets[g]
        h0 = state.face_he[f]
        h = h0
        while True:
            indices[c] = vertex_map[state.he_to[h ^ 1]]
            c += 1
            h = state.he_next[h]
            if h == h0:
                break
    return vertex_map, face_map, indices, offsets


# ---------------------------------------------------------------------- invariants
INVARIANT_MESSAGES = {
    1: "slots in use exceed the capacity (element: -1)",
    2: "counts[LIVE_VERTICES] differs from the number of non-deleted vertices (element: the true count)",
    3: "counts[LIVE_EDGES] differs from the number of non-deleted edges (element: the true count)",
    4: "counts[LIVE_FACES] differs from the number of non-deleted faces (element: the true count)",
    10: "half-edge points to a missing or deleted vertex",
    11: "edge joins a vertex to itself",
    12: "he_next leads to a missing or deleted half-edge",
    13: "he_prev[he_next[h]] != h",
    14: "he_prev leads to a missing or deleted half-edge",
    15: "he_to[h] is not the from-vertex of he_next[h]",
    16: "he_face names a missing or deleted face",
    17: "both half-edges of the edge have the same face",
    18: "both half-edges of the edge are boundary half-edges (an edge without a face)",
    19: "a boundary half-edge is followed by a face half-edge (boundary loop not closed)",
    20: "face_he is missing, deleted or belongs to another face",
    21: "face cycle runs into a half-edge of another face or does not close",
    22: "face has fewer than 3 corners",
    23: "face repeats a vertex",
    24: "half-edges name the face but are not in its cycle",
    30: "isolated vertex (vertex_he = -1) has outgoing half-edges",
    31: "vertex_he is missing, deleted or does not start at the vertex",
    32: "rotation around the vertex does not close",
    33: "rotation around the vertex misses outgoing half-edges (several fans: non-manifold vertex)",
    34: "vertex has more than one outgoing boundary half-edge (non-manifold vertex)",
    35: "boundary vertex whose vertex_he is not its outgoing boundary half-edge",
    36: "two edges join the same pair of vertices (element: a vertex of the pair)",
    37: "the two triangles of the edge have the same third vertex (two faces on the same three vertices)",
}


@kernel(inner=True, inline=True)
def _live_he(state: EditState, h: int, nh: int) -> bool:
    return 0 <= h < nh and not state.edge_deleted[h >> 1]


@kernel  # an entry: check_invariants calls it from Python (kernels may call it too)
def check_state(state: EditState) -> tuple[int, int]:
    """The first broken invariant as (code, element), or (0, -1); codes in ``INVARIANT_MESSAGES``."""
    nv, ne, nf = state.counts[VERTEX_SLOTS], state.counts[EDGE_SLOTS], state.counts[FACE_SLOTS]
    nh = 2 * ne
    if nv > state.vertex_he.shape[0] or ne > state.edge_deleted.shape[0] or nf > state.face_he.shape[0]:
        return 1, -1
    live = 0
    for v in range(nv):
        live += 0 if state.vertex_deleted[v] else 1
    if live != state.counts[LIVE_VERTICES]:
        return 2, live
    live = 0
    for e in range(ne):
        live += 0 if state.edge_deleted[e] else 1
    if live != state.counts[LIVE_EDGES]:
        return 3, live
    live = 0
    for f in range(nf):
        live += 0 if state.face_deleted[f] else 1
    if live != state.counts[LIVE_FACES]:
        return 4, live
    out_degree = np.zeros(nv, np.int64)
    face_uses = np.zeros(nf, np.int64)
    for h in range(nh):
        if state.edge_deleted[h >> 1]:
            continue
        to = state.he_to[h]
        if to < 0 or to >= nv or state.vertex_deleted[to]:
            return 10, h
        if to == state.he_to[h ^ 1]:
            return 11, h >> 1
        n = state.he_next[h]
        if not _live_he(state, n, nh):
            return 12, h
        if state.he_prev[n] != h:
            return 13, h
        if not _live_he(state, state.he_prev[h], nh):
            return 14, h
        if state.he_to[n ^ 1] != to:
            return 15, h
        f = state.he_face[h]
        if f >= nf or (f >= 0 and state.face_deleted[f]) or f < -1:
            return 16, h
        if f >= 0 and f == state.he_face[h ^ 1]:
            return 17, h >> 1
        if f < 0 and state.he_face[h ^ 1] < 0:
            return 18, h >> 1
        if f < 0 and state.he_face[n] >= 0:
            return 19, h
        if f >= 0:
            face_uses[f] += 1
        out_degree[state.he_to[h ^ 1]] += 1
    for f in range(nf):
        if state.face_deleted[f]:
            continue
        h0 = state.face_he[f]
        if not _live_he(state, h0, nh) or state.he_face[h0] != f:
            return 20, f
        mark = next_stamp(state)
        n = 0
        h = h0
        while True:
            if state.he_face[h] != f or n > nh:
                return 21, f
            v = state.he_to[h]
            if state.stamp[v] == mark:
                return 23, f
            state.stamp[v] = mark
            n += 1
            h = state.he_next[h]
            if h == h0:
                break
        if n < 3:
            return 22, f
        if n != face_uses[f]:
            return 24, f
    for v in range(nv):
        if state.vertex_deleted[v]:
            continue
        h0 = state.vertex_he[v]
        if h0 < 0:
            if out_degree[v] != 0:
                return 30, v
            continue
        if not _live_he(state, h0, nh) or state.he_to[h0 ^ 1] != v:
            return 31, v
        mark = next_stamp(state)
        n = 0
        n_boundary = 0
        h = h0
        while True:
            if n > out_degree[v]:
                return 32, v
            if state.he_face[h] < 0:
                n_boundary += 1
            w = state.he_to[h]
            if state.stamp[w] == mark:
                return 36, v
            state.stamp[w] = mark
            n += 1
            h = state.he_next[h ^ 1]
            if h == h0:
                break
        if n != out_degree[v]:
            return 33, v
        if n_boundary > 1:
            return 34, v
        if n_boundary == 1 and state.he_face[h0] >= 0:
            return 35, v
    for e in range(ne):
        if state.edge_deleted[e]:
            continue
        a, b = 2 * e, 2 * e + 1
        if state.he_face[a] < 0 or state.he_face[b] < 0:
            continue
        na, nb = state.he_next[a], state.he_next[b]
        if state.he_next[state.he_next[na]] == a and state.he_next[state.he_next[nb]] == b:
            if state.he_to[na] == state.he_to[nb]:
                return 37, e
    return 0, -1
