"""The topological operators: collapse, split_edge, split_face, flip, insert_vertex, insert_edge, remove_edge,
remove_vertex and insert_diagonal.

Every operator is a numba kernel compiled into its callers (``@kernel(inner=True)``), takes the
:class:`~meshforge.editing.EditState` first, changes it in place and returns an element id
(≥ 0) or a negative status code.  An operator that fails changes nothing.  ``collapse`` and
``flip`` assume their guard (:func:`~meshforge.editing.is_collapse_ok`,
:func:`~meshforge.editing.is_flip_ok`) said yes — they are the hot path of decimation and
remeshing, and the caller has just asked — but still refuse what would corrupt the arrays
(deleted elements, boundary or polygon faces where triangles are needed).  The rarely used
polygon operators check everything themselves.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ._guards import hole_start, is_remove_vertex_ok
from ._state import (
    BOUNDARY,
    DELETED,
    EDGE_SLOTS,
    FACE_SLOTS,
    NO_CAPACITY,
    NOT_TRIANGLE,
    REFUSED,
    VERTEX_SLOTS,
    adjust_outgoing_halfedge,
    core,
    delete_edge,
    delete_face,
    delete_vertex,
    face_degree,
    find_halfedge,
    has_room,
    interpolate_vertex_data,
    is_triangle,
    link,
    new_edge,
    new_face,
    new_vertex,
    next_stamp,
    small,
)

if TYPE_CHECKING:
    from ._state import EditState


@small
def _live_edge(state: EditState, e: int) -> bool:
    if e < 0 or e >= state.counts[EDGE_SLOTS]:
        return False
    return not state.edge_deleted[e]


# ---------------------------------------------------------------------- collapse
@core
def collapse(state: EditState, h: int) -> int:
    """Collapse half-edge ``h``: its from-vertex v0 is removed, its to-vertex v1 survives.

    PMP's halfedge collapse: every edge of v0 is re-attached to v1, then each incident
    triangle, now a two-edge loop, is removed with one of its edges (v0's side goes, v1's
    stays).  The position of v1 is not changed — the caller writes ``state.points[v1]``.
    Precondition: ``is_collapse_ok``.  Euler change (triangles): interior edge V−1, E−3, F−2;
    boundary edge V−1, E−2, F−1; a polygon beside the edge only loses a corner (E−1 for that
    side instead of E−2, F unchanged).  Returns v1, or ``DELETED``.
    """
    if h < 0 or h >= 2 * state.counts[EDGE_SLOTS]:
        return DELETED
    if state.edge_deleted[h >> 1]:
        return DELETED
    he_next = state.he_next
    v1: int = state.he_to[h]
    before = state.he_prev[h]
    after_twin = he_next[h ^ 1]
    _remove_edge(state, h)
    # The faces beside h lost a side: a triangle became a loop of two half-edges.
    if he_next[he_next[before]] == before:
        _remove_loop(state, before)
    if he_next[he_next[after_twin]] == after_twin:
        _remove_loop(state, after_twin)
    return v1


@core
def _remove_edge(state: EditState, h: int) -> None:
    """Merge from(h) into to(h) and unlink the edge of h (the first half of a collapse).

    The kept vertex's ``vertex_he`` is chosen in O(1) instead of PMP's ring walk: its own
    boundary half-edge if it has one (``next(twin(h))`` when that one was twin(h) itself), else
    the removed vertex's boundary half-edge (the kept vertex joins that boundary), else any
    surviving outgoing half-edge.
    """
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, face_he = state.vertex_he, state.face_he
    o = h ^ 1
    hn, hp = he_next[h], he_prev[h]
    on, op = he_next[o], he_prev[o]
    fh, fo = he_face[h], he_face[o]
    keep, gone = he_to[h], he_to[o]
    out_keep, out_gone = vertex_he[keep], vertex_he[gone]
    if he_face[out_keep] < 0:
        out = on if out_keep == o else out_keep
    elif he_face[out_gone] < 0:
        out = out_gone  # never h: h on the boundary would make keep a boundary vertex
    else:
        out = hn if out_keep == o else out_keep
    # Every half-edge into the removed vertex now ends at the surviving one.
    g = out_gone
    while True:
        he_to[g ^ 1] = keep
        g = he_next[g ^ 1]
        if g == out_gone:
            break
    he_next[hp] = hn
    he_prev[hn] = hp
    he_next[op] = on
    he_prev[on] = op
    if fh >= 0:
        face_he[fh] = hn
    if fo >= 0:
        face_he[fo] = on
    vertex_he[keep] = out
    delete_vertex(state, gone)
    delete_edge(state, h >> 1)


@core
def _remove_loop(state: EditState, h: int) -> None:
    """Remove the two-edge loop h → next(h) → h: its face and the edge of h go, next(h) takes h's twin's place.

    ``vertex_he`` is repaired in O(1): only a half-edge of the removed edge needs replacing,
    and its replacement has the same boundary status (next(h) takes over the face of twin(h)).
    """
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, face_he = state.vertex_he, state.face_he
    h1 = he_next[h]
    o0 = h ^ 1
    v0 = he_to[h]
    v1 = he_to[h1]
    fh = he_face[h]
    fo = he_face[o0]
    o0_next = he_next[o0]
    o0_prev = he_prev[o0]
    he_next[h1] = o0_next
    he_prev[o0_next] = h1
    he_next[o0_prev] = h1
    he_prev[h1] = o0_prev
    he_face[h1] = fo
    if vertex_he[v0] == o0:
        vertex_he[v0] = h1
    if vertex_he[v1] == h:
        vertex_he[v1] = h1 ^ 1
    if fo >= 0:
        if face_he[fo] == o0:
            face_he[fo] = h1
    if fh >= 0:
        delete_face(state, fh)
    delete_edge(state, h >> 1)


# ---------------------------------------------------------------------- splits
@core
def edge_parameter(points: NDArray[np.float64], a: int, b: int, p: NDArray[np.float64]) -> float:
    """t in [0, 1] of the projection of p on the segment a → b, clamped (0 for a zero-length edge).

    The weight of b when a vertex placed at p takes data from the edge's ends: the splits
    interpolate the new vertex's data with it, and a collapse the kept vertex's."""
    t = 0.0
    length2 = 0.0
    for k in range(3):
        d = points[b, k] - points[a, k]
        t += (p[k] - points[a, k]) * d
        length2 += d * d
    if length2 <= 0.0:
        return 0.0
    return min(1.0, max(0.0, t / length2))


@core
def split_edge(state: EditState, e: int, p: NDArray[np.float64]) -> int:
    """Split edge ``e`` at a new vertex placed at ``p``; each triangle beside it splits in two.

    Half-edge 2e keeps running into its to-vertex and 2e + 1 into the new vertex; the new
    edge from the new vertex to the old from-vertex of 2e inherits ``locked_edge[e]``.  Works
    on boundary edges (the boundary loop gains a vertex).  Euler change: interior V+1, E+3,
    F+2; boundary V+1, E+2, F+1.  Carried vertex data are interpolated at the projection of
    ``p`` on the edge; new faces copy the data of the face they were cut from.  Returns the
    new vertex, or ``DELETED``, ``NOT_TRIANGLE``, ``NO_CAPACITY``.
    """
    if not _live_edge(state, e):
        return DELETED
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, face_he = state.vertex_he, state.face_he
    h0 = 2 * e
    o0 = h0 + 1
    fa = he_face[h0]
    fb = he_face[o0]
    if fa >= 0:
        if not is_triangle(state, fa):
            return NOT_TRIANGLE
    if fb >= 0:
        if not is_triangle(state, fb):
            return NOT_TRIANGLE
    n_faces = (1 if fa >= 0 else 0) + (1 if fb >= 0 else 0)
    if not has_room(state, 1, 1 + n_faces, n_faces):
        return NO_CAPACITY
    va = he_to[h0]
    vb = he_to[o0]
    t = edge_parameter(state.points, vb, va, p)
    v: int = new_vertex(state, p)
    interpolate_vertex_data(state, v, vb, 1.0 - t, va, t, -1, 0.0)
    e1 = new_edge(state, v, vb)
    t1 = e1 ^ 1
    state.locked_edge[e1 >> 1] = state.locked_edge[e]
    vertex_he[v] = h0
    he_to[o0] = v
    if fa >= 0:
        # fa = (h0, h1, h2) becomes fa = (h0, h1, t0) and f1 = (t1, e0, h2).
        h1 = he_next[h0]
        h2 = he_next[h1]
        e0 = new_edge(state, v, he_to[h1])
        t0 = e0 ^ 1
        f1 = new_face(state, fa)
        face_he[fa] = h0
        face_he[f1] = h2
        he_face[t0] = fa
        he_face[h2] = f1
        he_face[t1] = f1
        he_face[e0] = f1
        link(state, h0, h1)
        link(state, h1, t0)
        link(state, t0, h0)
        link(state, e0, h2)
        link(state, h2, t1)
        link(state, t1, e0)
    else:
        link(state, he_prev[h0], t1)
        link(state, t1, h0)
    if fb >= 0:
        # fb = (o0, o1, o2) becomes f2 = (e1, o1, t2) and fb = (o0, e2, o2).
        o1 = he_next[o0]
        o2 = he_next[o1]
        e2 = new_edge(state, v, he_to[o1])
        t2 = e2 ^ 1
        f2 = new_face(state, fb)
        face_he[f2] = o1
        face_he[fb] = o0
        he_face[o1] = f2
        he_face[t2] = f2
        he_face[e1] = f2
        he_face[e2] = fb
        link(state, e1, o1)
        link(state, o1, t2)
        link(state, t2, e1)
        link(state, o0, e2)
        link(state, e2, o2)
        link(state, o2, o0)
    else:
        link(state, e1, he_next[o0])
        link(state, o0, e1)
        vertex_he[v] = e1
    if vertex_he[vb] == h0:
        vertex_he[vb] = t1
    return v


@core
def _barycentric(points: NDArray[np.float64], a: int, b: int, c: int,
                 p: NDArray[np.float64]) -> tuple[float, float, float]:
    """Barycentric coordinates of the projection of p on the plane of triangle (a, b, c)."""
    d00 = d01 = d11 = d20 = d21 = 0.0
    for k in range(3):
        u = points[b, k] - points[a, k]
        w = points[c, k] - points[a, k]
        q = p[k] - points[a, k]
        d00 += u * u
        d01 += u * w
        d11 += w * w
        d20 += q * u
        d21 += q * w
    det = d00 * d11 - d01 * d01
    if det <= 0.0:
        return 1.0, 0.0, 0.0
    wb = (d11 * d20 - d01 * d21) / det
    wc = (d00 * d21 - d01 * d20) / det
    return 1.0 - wb - wc, wb, wc


@core
def _fan_weights(state: EditState, f: int, p: NDArray[np.float64]) -> tuple[int, float, int, float, int, float]:
    """Interpolation parents and weights for a point p inside face f.

    (a, wa, b, wb, c, wc): barycentric coordinates of the projection of p in the triangle of
    f's fan (from its first corner) that holds p best (largest smallest coordinate) — the
    triangle itself for a triangle — clamped to it.
    """
    he_to, he_next = state.he_to, state.he_next
    h0 = state.face_he[f]
    a = he_to[h0 ^ 1]
    best_b = a
    best_c = a
    best = (1.0, 0.0, 0.0)
    best_score = -np.inf
    h = he_next[h0]
    while he_next[h] != h0:
        b = he_to[h ^ 1]
        c = he_to[h]
        wa, wb, wc = _barycentric(state.points, a, b, c, p)
        score = min(wa, min(wb, wc))
        if score > best_score:
            best_score = score
            best_b = b
            best_c = c
            best = (wa, wb, wc)
        h = he_next[h]
    wa, wb, wc = max(best[0], 0.0), max(best[1], 0.0), max(best[2], 0.0)
    total = wa + wb + wc
    if total <= 0.0:
        return a, 1.0, best_b, 0.0, best_c, 0.0
    return a, wa / total, best_b, wb / total, best_c, wc / total


@core
def split_face(state: EditState, f: int, p: NDArray[np.float64]) -> int:
    """Split face ``f`` into a fan of triangles around a new vertex at ``p`` (1-to-3 for a triangle).

    Face f keeps its first side and becomes one of the triangles.  Euler change for a face of
    degree k: V+1, E+k, F+(k−1) (triangle: V+1, E+3, F+2).  Returns the new vertex, or
    ``DELETED``, ``NO_CAPACITY``.
    """
    if f < 0 or f >= state.counts[FACE_SLOTS]:
        return DELETED
    if state.face_deleted[f]:
        return DELETED
    he_to, he_next, he_face, face_he = state.he_to, state.he_next, state.he_face, state.face_he
    degree = face_degree(state, f)
    if not has_room(state, 1, degree, degree - 1):
        return NO_CAPACITY
    a, wa, b, wb, c, wc = _fan_weights(state, f, p)
    v: int = new_vertex(state, p)
    interpolate_vertex_data(state, v, a, wa, b, wb, c, wc)
    h_end = face_he[f]
    h = he_next[h_end]
    first = new_edge(state, he_to[h_end], v)
    link(state, h_end, first)
    he_face[first] = f
    spoke = first ^ 1  # v → the corner reached so far
    while h != h_end:
        h_after = he_next[h]
        g = new_face(state, f)
        face_he[g] = h
        inward = new_edge(state, he_to[h], v)
        link(state, inward, spoke)
        link(state, spoke, h)
        link(state, h, inward)
        he_face[inward] = g
        he_face[spoke] = g
        he_face[h] = g
        spoke = inward ^ 1
        h = h_after
    link(state, spoke, h_end)
    link(state, first, spoke)
    he_face[spoke] = f
    state.vertex_he[v] = spoke
    return v


@core
def insert_vertex(state: EditState, e: int, p: NDArray[np.float64]) -> int:
    """Insert a new vertex at ``p`` on edge ``e`` without splitting faces (each side gains a corner).

    Half-edge 2e runs into the new vertex afterwards; the new edge inherits
    ``locked_edge[e]``.  For polygon editing: a triangle becomes a quad.  Euler change: V+1,
    E+1, F 0.  Returns the new vertex, or ``DELETED``, ``NO_CAPACITY``.
    """
    if not _live_edge(state, e):
        return DELETED
    if not has_room(state, 1, 1, 0):
        return NO_CAPACITY
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, face_he = state.vertex_he, state.face_he
    h0 = 2 * e
    o0 = h0 + 1
    h2 = he_next[h0]
    o2 = he_prev[o0]
    v0 = he_to[o0]
    v2 = he_to[h0]
    fh = he_face[h0]
    fo = he_face[o0]
    t = edge_parameter(state.points, v0, v2, p)
    v: int = new_vertex(state, p)
    interpolate_vertex_data(state, v, v0, 1.0 - t, v2, t, -1, 0.0)
    h1 = new_edge(state, v, v2)
    o1 = h1 ^ 1
    state.locked_edge[h1 >> 1] = state.locked_edge[e]
    link(state, h1, h2)
    link(state, h0, h1)
    he_to[h0] = v
    he_face[h1] = fh
    link(state, o1, o0)
    link(state, o2, o1)
    he_face[o1] = fo
    vertex_he[v2] = o1
    adjust_outgoing_halfedge(state, v2)
    vertex_he[v] = h1
    adjust_outgoing_halfedge(state, v)
    if fh >= 0:
        face_he[fh] = h0
    if fo >= 0:
        face_he[fo] = o1
    return v


# ---------------------------------------------------------------------- flip
@core
def flip(state: EditState, e: int) -> int:
    """Replace edge ``e`` of two triangles by the other diagonal of their quad.

    Precondition: ``is_flip_ok`` (the new diagonal must not exist yet).  Euler change: none.
    Returns e, or ``DELETED``, ``BOUNDARY``, ``NOT_TRIANGLE``.
    """
    if not _live_edge(state, e):
        return DELETED
    he_to, he_next, he_face = state.he_to, state.he_next, state.he_face
    vertex_he, face_he = state.vertex_he, state.face_he
    a0 = 2 * e
    b0 = a0 + 1
    fa = he_face[a0]
    fb = he_face[b0]
    if min(fa, fb) < 0:
        return BOUNDARY
    a1 = he_next[a0]
    a2 = he_next[a1]
    b1 = he_next[b0]
    b2 = he_next[b1]
    if he_next[a2] != a0:
        return NOT_TRIANGLE
    if he_next[b2] != b0:
        return NOT_TRIANGLE
    va0 = he_to[a0]
    va1 = he_to[a1]
    vb0 = he_to[b0]
    vb1 = he_to[b1]
    he_to[a0] = va1
    he_to[b0] = vb1
    link(state, a0, a2)
    link(state, a2, b1)
    link(state, b1, a0)
    link(state, b0, b2)
    link(state, b2, a1)
    link(state, a1, b0)
    he_face[a1] = fb
    he_face[b1] = fa
    face_he[fa] = a0
    face_he[fb] = b0
    if vertex_he[va0] == b0:
        vertex_he[va0] = a1
    if vertex_he[vb0] == a0:
        vertex_he[vb0] = b1
    return e


# ---------------------------------------------------------------------- polygon editing
@core
def insert_edge(state: EditState, h0: int, h1: int) -> int:
    """Cut the face of half-edges ``h0`` and ``h1`` with a new edge from to(h0) to to(h1).

    Both must belong to the same face, their to-vertices must not be neighbours along it and
    not be joined by an edge already (checked here).  The face keeps ``h0``'s side; the other
    side is a new face.  Euler change: E+1, F+1.  Returns the new half-edge to(h0) → to(h1),
    or ``DELETED``, ``BOUNDARY``, ``REFUSED``, ``NO_CAPACITY``.
    """
    n_he = 2 * state.counts[EDGE_SLOTS]
    edge_deleted = state.edge_deleted
    if h0 < 0 or h1 < 0 or h0 >= n_he or h1 >= n_he:
        return DELETED
    if edge_deleted[h0 >> 1] or edge_deleted[h1 >> 1]:
        return DELETED
    he_to, he_next, he_face, face_he = state.he_to, state.he_next, state.he_face, state.face_he
    f0 = he_face[h0]
    if f0 < 0:
        return BOUNDARY
    if he_face[h1] != f0 or h0 == h1 or he_next[h0] == h1 or he_next[h1] == h0:
        return REFUSED
    v0 = he_to[h0]
    v1 = he_to[h1]
    if find_halfedge(state, v0, v1) >= 0:
        return REFUSED
    if not has_room(state, 0, 1, 1):
        return NO_CAPACITY
    h2 = he_next[h0]
    h3 = he_next[h1]
    h4: int = new_edge(state, v0, v1)
    h5 = h4 ^ 1
    f1 = new_face(state, f0)
    face_he[f0] = h0
    face_he[f1] = h1
    link(state, h0, h4)
    link(state, h4, h3)
    he_face[h4] = f0
    link(state, h1, h5)
    link(state, h5, h2)
    h = h2
    while True:
        he_face[h] = f1
        h = he_next[h]
        if h == h2:
            break
    return h4


@core
def is_remove_edge_ok(state: EditState, e: int) -> bool:
    """``remove_edge(e)`` keeps a manifold: e is live, unlocked, interior, between two different
    faces that share no other vertex (PMP's ``is_removal_ok``)."""
    if not _live_edge(state, e):
        return False
    if state.locked_edge[e]:
        return False
    he_to, he_next, he_face, stamp = state.he_to, state.he_next, state.he_face, state.stamp
    h0 = 2 * e
    h1 = h0 + 1
    f0 = he_face[h0]
    f1: int = he_face[h1]
    if f0 < 0 or f1 < 0 or f0 == f1:
        return False
    v0 = he_to[h0]
    v1 = he_to[h1]
    mark = next_stamp(state)
    h = h1
    while True:
        stamp[he_to[h]] = mark
        h = he_next[h]
        if h == h1:
            break
    h = h0
    while True:
        v = he_to[h]
        if v != v0 and v != v1 and stamp[v] == mark:
            return False
        h = he_next[h]
        if h == h0:
            break
    return True


@core
def remove_edge(state: EditState, e: int) -> int:
    """Merge the two faces of edge ``e`` into one polygon (the face of 2e + 1 survives).

    Checks :func:`is_remove_edge_ok` itself.  Euler change: E−1, F−1.  Returns the surviving
    face, or ``DELETED``, ``REFUSED``.
    """
    if not _live_edge(state, e):
        return DELETED
    if not is_remove_edge_ok(state, e):
        return REFUSED
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, face_he = state.vertex_he, state.face_he
    h0 = 2 * e
    h1 = h0 + 1
    v0 = he_to[h0]
    v1 = he_to[h1]
    f0 = he_face[h0]
    f1: int = he_face[h1]
    h0_prev = he_prev[h0]
    h0_next = he_next[h0]
    h1_prev = he_prev[h1]
    h1_next = he_next[h1]
    if vertex_he[v0] == h1:
        vertex_he[v0] = h0_next
    if vertex_he[v1] == h0:
        vertex_he[v1] = h1_next
    h = h0_next
    while h != h0:
        he_face[h] = f1
        h = he_next[h]
    link(state, h1_prev, h0_next)
    link(state, h0_prev, h1_next)
    if face_he[f1] == h1:
        face_he[f1] = h1_next
    delete_face(state, f0)
    delete_edge(state, e)
    return f1


# ---------------------------------------------------------------------- vertex removal
@core
def remove_vertex(state: EditState, v: int) -> int:
    """Remove vertex ``v`` with its edges and faces, leaving one polygon face for the hole.

    The hole's corners are the vertices of v's faces other than v, in their order around v
    (Schroeder, Zarge & Lorensen 1992: the loop that vertex removal re-triangulates; fill it
    with :func:`insert_diagonal`).  For a boundary vertex the hole is closed by a new boundary
    edge from the neighbour before v along the boundary to the one after it; that edge takes
    the slot of v's incoming boundary edge.  Checks :func:`is_remove_vertex_ok` itself.

    Euler change for v of valence n: interior V−1, E−n, F−(n−1) (the n triangles become one
    n-gon); boundary V−1, E−(n−1), F−(n−2) (n−1 triangles become one n-gon).  Ids of the other
    elements do not change; the hole keeps the id of the face of ``hole_start(v)``.  Returns
    that face, or ``DELETED``, ``REFUSED``.
    """
    if v < 0 or v >= state.counts[VERTEX_SLOTS]:
        return DELETED
    if state.vertex_deleted[v]:
        return DELETED
    if not is_remove_vertex_ok(state, v):
        return REFUSED
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, face_he = state.vertex_he, state.face_he
    out = vertex_he[v]
    boundary = he_face[out] < 0
    start = hole_start(state, v)
    keep: int = he_face[start]
    first_side = he_next[start]
    last_side = -1
    g = start
    while True:
        f = he_face[g]
        into_v = he_prev[g]
        side = he_next[g]
        if last_side >= 0:
            link(state, last_side, side)
        while side != into_v:  # the face's sides away from v join the hole
            he_face[side] = keep
            last_side = side
            side = he_next[side]
        a = he_to[g]
        if not (boundary and g == start):
            if vertex_he[a] == g ^ 1:
                vertex_he[a] = he_next[g]  # a hole side leaving a (never a boundary half-edge)
            delete_edge(state, g >> 1)
        if f != keep:
            delete_face(state, f)
        g = into_v ^ 1
        if he_face[g] < 0 or g == start:
            break
    if boundary:
        # Reuse the edge of start (v → c, twin c → v on the boundary) as the closing edge b → c.
        incoming = start ^ 1
        he_to[incoming] = he_to[out]
        link(state, incoming, he_next[out])
        link(state, last_side, start)
        link(state, start, first_side)
        he_face[start] = keep
        delete_edge(state, out >> 1)
    else:
        link(state, last_side, first_side)
    face_he[keep] = first_side
    delete_vertex(state, v)
    return keep


@core
def insert_diagonal(state: EditState, f: int, a: int, b: int) -> int:
    """Cut face ``f`` with a new edge between its corners ``a`` and ``b`` (:func:`insert_edge` by vertices).

    With h the returned half-edge a → b, f keeps the corners from b on to a (``he_face[h]``)
    and the new face ``he_face[h ^ 1]`` holds those from a on to b.  Repeated on the faces it
    leaves, this triangulates the hole of :func:`remove_vertex`.  Euler change: E+1, F+1.
    Returns h, or ``DELETED``, ``REFUSED`` (a or b not a corner of f, neighbours along it, or
    joined by an edge already), ``NO_CAPACITY``.
    """
    if f < 0 or f >= state.counts[FACE_SLOTS]:
        return DELETED
    if state.face_deleted[f]:
        return DELETED
    he_to, he_next = state.he_to, state.he_next
    h0 = -1
    h1 = -1
    start = state.face_he[f]
    k = start
    while True:
        w = he_to[k]
        if w == a:
            h0 = k
        elif w == b:
            h1 = k
        k = he_next[k]
        if k == start:
            break
    if h0 < 0 or h1 < 0:
        return REFUSED
    h: int = insert_edge(state, h0, h1)
    return h
