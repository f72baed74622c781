"""The editable connectivity state: flat arrays with spare capacity, and the kernel-level queries.

:class:`EditState` is a ``NamedTuple`` of numpy arrays: numba passes it to kernels as one
argument (cached kernels work with it), and any kernel can read or change it in place.  The
layout is :class:`~meshforge.halfedge.HalfEdges`' (PMP's ``SurfaceMesh``): twin = ``h ^ 1``,
edge = ``h >> 1``, boundary half-edges with face −1 linked in loops, ``vertex_he[v]`` an
outgoing half-edge and the boundary one for a boundary vertex.  Arrays are sized to a
*capacity*; ``counts`` holds how many slots are used and how many elements are alive.
Deleted elements keep their slot (flagged) until :func:`collect_garbage` or ``compact()``.

Writing kernels that take the state: read the arrays into locals once at the top
(``he_next = state.he_next``) rather than ``state.he_next[...]`` in every branch — in a
reference-counted kernel each ``state.x`` read in a new basic block may cost an incref/decref
pair that numba cannot prune (measured: ``return state.he_face[a] < 0 or state.he_face[b] < 0``
260 ns per call, with locals 30 ns, branch-free 0.5 ns).  The editing kernels themselves are
compiled without reference counting (:func:`core`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel

if TYPE_CHECKING:
    HalfEdgeArrays = tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32],
                           NDArray[np.int32], NDArray[np.int32]]
    """``(he_to, he_next, he_prev, he_face, vertex_he, face_he)`` int32, the layout of
    :class:`~meshforge.halfedge.HalfEdges` (``EditableMesh.from_halfedges`` takes them)."""

# ---------------------------------------------------------------------- counts slots
VERTEX_SLOTS = 0
"""``counts[VERTEX_SLOTS]``: vertex slots in use (live and deleted); new vertices go here."""
EDGE_SLOTS = 1
"""``counts[EDGE_SLOTS]``: edge slots in use; half-edges ``0 .. 2 * counts[EDGE_SLOTS] - 1``."""
FACE_SLOTS = 2
"""``counts[FACE_SLOTS]``: face slots in use."""
LIVE_VERTICES = 3
LIVE_EDGES = 4
LIVE_FACES = 5
STAMP = 6
"""``counts[STAMP]``: the last stamp written into ``state.stamp`` (neighbourhood marks)."""
N_COUNTS = 7

# ---------------------------------------------------------------------- status codes
OK = 0
"""Success for operators that return no element (operators returning an element return it, ≥ 0)."""
DELETED = -1
"""The element is deleted or out of range."""
NO_CAPACITY = -2
"""Not enough spare slots: nothing was changed; grow with ``EditableMesh.reserve`` and retry."""
NOT_TRIANGLE = -3
"""The operator needs triangles (or a boundary) where it found a polygon."""
BOUNDARY = -4
"""The operator cannot act on a boundary edge (flip, remove_edge)."""
REFUSED = -5
"""A precondition failed (a guard said no, or an operator's own check did)."""

STATUS_NAMES = {OK: "ok", DELETED: "deleted or out of range", NO_CAPACITY: "no spare capacity",
                NOT_TRIANGLE: "a face is not a triangle", BOUNDARY: "boundary edge",
                REFUSED: "refused by the guard"}


class EditState(NamedTuple):
    """The arrays of an editable half-edge mesh (capacities cap_v, cap_e, cap_f; cap_h = 2 cap_e).

    Connectivity (int32): ``he_to``, ``he_next``, ``he_prev``, ``he_face`` (cap_h,) — strided
    views, the columns of one (cap_h, 4) block (see :func:`allocate_state`);
    ``vertex_he`` (cap_v,); ``face_he`` (cap_f,).  Geometry: ``points`` (cap_v, 3) float64.
    Flags (bool): ``vertex_deleted`` (cap_v,), ``edge_deleted`` (cap_e,), ``face_deleted``
    (cap_f,), ``locked_vertex`` (cap_v,), ``locked_edge`` (cap_e,).  Carried data (float64):
    ``vertex_data`` (cap_v, kv) interpolated at new vertices (``vertex_data_nearest`` (kv,)
    marks columns copied from the nearest parent instead: labels), ``face_data`` (cap_f, kf)
    copied to the faces a face is split into.  Scratch: ``stamp`` (cap_v,) int64.  ``counts``
    (7,) int64: slots used and live elements (see the ``*_SLOTS`` / ``LIVE_*`` constants).
    """

    he_to: NDArray[np.int32]
    he_next: NDArray[np.int32]
    he_prev: NDArray[np.int32]
    he_face: NDArray[np.int32]
    vertex_he: NDArray[np.int32]
    face_he: NDArray[np.int32]
    points: NDArray[np.float64]
    vertex_deleted: NDArray[np.bool_]
    edge_deleted: NDArray[np.bool_]
    face_deleted: NDArray[np.bool_]
    locked_vertex: NDArray[np.bool_]
    locked_edge: NDArray[np.bool_]
    vertex_data: NDArray[np.float64]
    vertex_data_nearest: NDArray[np.bool_]
    face_data: NDArray[np.float64]
    stamp: NDArray[np.int64]
    counts: NDArray[np.int64]


def allocate_state(cap_v: int, cap_e: int, cap_f: int, kv: int = 0, kf: int = 0) -> EditState:
    """An empty state of the given capacities (every slot free).

    The four half-edge arrays are the columns of one (cap_h, 4) int32 block and the two flags
    of an edge (of a vertex) the columns of one (cap, 2) bool block: a half-edge's fields share
    a cache line.  On a 1M-face mesh edited in random order (memory-bound) this made the
    collapse guard 1.6x faster than separate arrays.
    """
    cap_h = 2 * cap_e
    halfedges = np.full((cap_h, 4), -1, np.int32)
    edge_flags = np.zeros((cap_e, 2), np.bool_)
    vertex_flags = np.zeros((cap_v, 2), np.bool_)
    return EditState(
        he_to=halfedges[:, 0], he_next=halfedges[:, 1], he_prev=halfedges[:, 2], he_face=halfedges[:, 3],
        vertex_he=np.full(cap_v, -1, np.int32), face_he=np.full(cap_f, -1, np.int32),
        points=np.zeros((cap_v, 3), np.float64),
        vertex_deleted=vertex_flags[:, 0], edge_deleted=edge_flags[:, 0],
        face_deleted=np.zeros(cap_f, np.bool_),
        locked_vertex=vertex_flags[:, 1], locked_edge=edge_flags[:, 1],
        vertex_data=np.zeros((cap_v, kv), np.float64), vertex_data_nearest=np.zeros(kv, np.bool_),
        face_data=np.zeros((cap_f, kf), np.float64),
        stamp=np.zeros(cap_v, np.int64), counts=np.zeros(N_COUNTS, np.int64))


def resized_state(state: EditState, cap_v: int, cap_e: int, cap_f: int) -> EditState:
    """A copy of ``state`` with new capacities (at least the slots in use)."""
    counts = state.counts
    nv, ne, nf = int(counts[VERTEX_SLOTS]), int(counts[EDGE_SLOTS]), int(counts[FACE_SLOTS])
    new = allocate_state(cap_v, cap_e, cap_f, state.vertex_data.shape[1], state.face_data.shape[1])
    for name in ("he_to", "he_next", "he_prev", "he_face"):
        getattr(new, name)[:2 * ne] = getattr(state, name)[:2 * ne]
    for name in ("vertex_he", "points", "vertex_deleted", "locked_vertex", "vertex_data", "stamp"):
        getattr(new, name)[:nv] = getattr(state, name)[:nv]
    for name in ("edge_deleted", "locked_edge"):
        getattr(new, name)[:ne] = getattr(state, name)[:ne]
    for name in ("face_he", "face_deleted", "face_data"):
        getattr(new, name)[:nf] = getattr(state, name)[:nf]
    new.vertex_data_nearest[:] = state.vertex_data_nearest
    new.counts[:] = counts
    return new


core = kernel(inner=True, refcount=False)
"""The editing operators, guards and queries: inner kernels without reference counting.

A kernel taking the state increfs and decrefs all of its arrays on entry and exit when numba
cannot prune the pairs (it cannot once the body branches): 34 atomic operations, 0.2–0.3 µs per
call — more than a collapse itself.  The operators, guards and queries never allocate, so they
need no reference counting: compiled without it they cost a plain call (LLVM inlines the small
ones into their callers).  Kernels that allocate (garbage collection, export, checks) use
:func:`~meshforge._numba.kernel`.
"""


small = kernel(inner=True, refcount=False, inline=True)
"""The one-line queries and bookkeeping steps: :func:`core` kernels inlined into their callers
at numba's level.  A function numba compiles on its own costs about 0.15 s of a first run (its
own pipeline, machine code and cache entry) — more than typing its few lines again at each call
site (measured: 20 such helpers 4 s compiled apart, 1 s inlined)."""


# ---------------------------------------------------------------------- queries (kernel level)
@small
def he_twin(h: int) -> int:
    """The opposite half-edge, ``h ^ 1``."""
    return h ^ 1


@small
def he_edge(h: int) -> int:
    """The edge of half-edge ``h``, ``h >> 1``."""
    return h >> 1


@small
def he_from(state: EditState, h: int) -> int:
    """The vertex half-edge ``h`` starts at."""
    v: int = state.he_to[h ^ 1]
    return v


@small
def rotate_ccw(state: EditState, h: int) -> int:
    """The next outgoing half-edge of ``from(h)`` counter-clockwise: ``twin(prev(h))``."""
    ccw: int = state.he_prev[h] ^ 1
    return ccw


@small
def rotate_cw(state: EditState, h: int) -> int:
    """The next outgoing half-edge of ``from(h)`` clockwise: ``next(twin(h))``."""
    cw: int = state.he_next[h ^ 1]
    return cw


@small
def is_boundary_halfedge(state: EditState, h: int) -> bool:
    boundary: bool = state.he_face[h] < 0
    return boundary


@small
def is_boundary_edge(state: EditState, e: int) -> bool:
    he_face = state.he_face
    boundary: bool = min(he_face[2 * e], he_face[2 * e + 1]) < 0
    return boundary


@small
def is_boundary_vertex(state: EditState, v: int) -> bool:
    """True on the boundary (and for an isolated vertex, as in PMP): ``vertex_he`` is boundary-first."""
    h = state.vertex_he[v]
    if h < 0:
        return True
    boundary: bool = state.he_face[h] < 0
    return boundary


@small
def is_live_halfedge(state: EditState, h: int) -> bool:
    """``h`` is in range and its edge is not deleted."""
    if h < 0 or h >= 2 * state.counts[EDGE_SLOTS]:
        return False
    return not state.edge_deleted[h >> 1]


@core
def valence(state: EditState, v: int) -> int:
    """Number of edges at ``v`` (0 for an isolated vertex)."""
    he_next = state.he_next
    h0 = state.vertex_he[v]
    if h0 < 0:
        return 0
    n = 0
    h = h0
    while True:
        n += 1
        h = he_next[h ^ 1]
        if h == h0:
            return n


@core
def face_degree(state: EditState, f: int) -> int:
    """Number of corners of face ``f``."""
    he_next = state.he_next
    h0 = state.face_he[f]
    n = 0
    h = h0
    while True:
        n += 1
        h = he_next[h]
        if h == h0:
            return n


@core
def is_triangle(state: EditState, f: int) -> bool:
    he_next = state.he_next
    h = state.face_he[f]
    triangle: bool = he_next[he_next[he_next[h]]] == h
    return triangle


@core
def find_halfedge(state: EditState, a: int, b: int) -> int:
    """The half-edge from vertex ``a`` to vertex ``b``, or −1 when they are not joined by an edge."""
    he_to = state.he_to
    he_next = state.he_next
    h0: int = state.vertex_he[a]
    if h0 < 0:
        return -1
    h = h0
    while True:
        if he_to[h] == b:
            return h
        h = he_next[h ^ 1]
        if h == h0:
            return -1


@core
def adjust_outgoing_halfedge(state: EditState, v: int) -> None:
    """Make ``vertex_he[v]`` the outgoing boundary half-edge if ``v`` has one (PMP's invariant)."""
    he_next = state.he_next
    he_face = state.he_face
    vertex_he = state.vertex_he
    h0 = vertex_he[v]
    if h0 < 0:
        return
    h = h0
    while True:
        if he_face[h] < 0:
            vertex_he[v] = h
            return
        h = he_next[h ^ 1]
        if h == h0:
            return


@small
def next_stamp(state: EditState) -> int:
    """A fresh mark value for ``state.stamp`` (int64: never wraps in practice)."""
    counts = state.counts
    counts[STAMP] += 1
    stamp: int = counts[STAMP]
    return stamp


# ---------------------------------------------------------------------- allocation and deletion
@small
def has_room(state: EditState, n_vertices: int, n_edges: int, n_faces: int) -> bool:
    """True when ``n_vertices`` vertices, ``n_edges`` edges and ``n_faces`` faces can be added."""
    c = state.counts
    room_v = state.vertex_he.shape[0] - c[VERTEX_SLOTS] - n_vertices
    room_e = state.edge_deleted.shape[0] - c[EDGE_SLOTS] - n_edges
    room_f = state.face_he.shape[0] - c[FACE_SLOTS] - n_faces
    room: bool = min(room_v, min(room_e, room_f)) >= 0
    return room


@core
def new_vertex(state: EditState, p: NDArray[np.float64]) -> int:
    """Append a vertex at ``p`` (no connectivity yet); the caller checked :func:`has_room`."""
    counts = state.counts
    points = state.points
    v: int = counts[VERTEX_SLOTS]
    counts[VERTEX_SLOTS] += 1
    counts[LIVE_VERTICES] += 1
    state.vertex_he[v] = -1
    points[v, 0] = p[0]
    points[v, 1] = p[1]
    points[v, 2] = p[2]
    state.vertex_deleted[v] = False
    state.locked_vertex[v] = False
    state.stamp[v] = 0
    return v


@core
def new_edge(state: EditState, a: int, b: int) -> int:
    """Append an edge a–b with no faces and no links; returns its half-edge a → b."""
    counts = state.counts
    he_to = state.he_to
    he_face = state.he_face
    e: int = counts[EDGE_SLOTS]
    counts[EDGE_SLOTS] += 1
    counts[LIVE_EDGES] += 1
    h = 2 * e
    he_to[h] = b
    he_to[h + 1] = a
    he_face[h] = -1
    he_face[h + 1] = -1
    state.edge_deleted[e] = False
    state.locked_edge[e] = False
    return h


@core
def new_face(state: EditState, parent: int) -> int:
    """Append a face whose carried data are copied from face ``parent``."""
    counts = state.counts
    face_data = state.face_data
    f: int = counts[FACE_SLOTS]
    counts[FACE_SLOTS] += 1
    counts[LIVE_FACES] += 1
    state.face_deleted[f] = False
    for k in range(face_data.shape[1]):
        face_data[f, k] = face_data[parent, k]
    return f


@small
def link(state: EditState, a: int, b: int) -> None:
    """``next(a) = b`` and ``prev(b) = a``."""
    state.he_next[a] = b
    state.he_prev[b] = a


@small
def delete_vertex(state: EditState, v: int) -> None:
    state.vertex_deleted[v] = True
    state.vertex_he[v] = -1
    state.counts[LIVE_VERTICES] -= 1


@small
def delete_edge(state: EditState, e: int) -> None:
    state.edge_deleted[e] = True
    state.counts[LIVE_EDGES] -= 1


@small
def delete_face(state: EditState, f: int) -> None:
    state.face_deleted[f] = True
    state.counts[LIVE_FACES] -= 1


@core
def interpolate_vertex_data(state: EditState, v: int, a: int, wa: float, b: int, wb: float, c: int, wc: float) -> None:
    """Carried data of new vertex ``v`` = wa·row(a) + wb·row(b) + wc·row(c) (c = −1: unused).

    Columns flagged in ``vertex_data_nearest`` take the row of the largest weight instead.
    """
    data = state.vertex_data
    nearest_columns = state.vertex_data_nearest
    if data.shape[1] == 0:
        return
    nearest = a
    if wb > wa and wb >= wc:
        nearest = b
    elif c >= 0 and wc > wa and wc > wb:
        nearest = c
    for k in range(data.shape[1]):
        if nearest_columns[k]:
            data[v, k] = data[nearest, k]
        else:
            value = wa * data[a, k] + wb * data[b, k]
            if c >= 0:
                value += wc * data[c, k]
            data[v, k] = value
