"""The greedy collapse engine: one numba loop over the editable state with an indexed heap.

Every live edge has one candidate collapse (its cost ``cur[e]``, direction ``best_h[e]`` and
placement ``place[e]``) and at most one entry in an indexed 4-ary min-heap (``_heap``).

The loop: look at the cheapest entry; stop if the face or vertex target is reached, the heap is
empty, or the cost exceeds the error bound; pop it and check the collapse with the editing
core's guards (``is_collapse_ok``: link condition, boundary rules and locks; ``valence``: the
maximum valence; ``collapse_flips_triangle_normals``: no face turning by more than the maximum
angle nor becoming degenerate; ``collapse_quality``: the optional minimum angle / maximum
aspect ratio);
collapse, write the placement, carry the vertex data (``edge_parameter`` and
``interpolate_vertex_data``), merge the cost's data (quadrics or 1-ring sums), drop the edges
the collapse deleted from the heap, and re-cost the edges around the kept vertex (and, for
Melax's cost, which depends on face normals, the edges around its neighbours), moving each
entry from where it is.  A refused candidate leaves the heap until a collapse next to it
re-costs it.

**Specialisation.**  The kernels take the cost's data as separate arguments, all None but the
one the cost uses (``quadrics``, ``attribute_quadrics``, ``ring``, or ``melax=True``; all None:
the edge length, see :func:`._costs.edge_cost`), and ``seams`` and ``corner_nearest`` are None
for a run without attribute seams, corner records and quality checks (the plain engine).
numba drops the branches of a None argument before typing them, so each (cost, plain or not)
is its own compiled engine, and a first run compiles only what it uses (``docs/decimation.md``,
*Start-up*).  The set-up (the cost's vertex data, every edge's first cost, the heap) is the same
entry kernel called with ``chunk = −1`` (:func:`_set_up`), so each engine is one compilation.

Attributes (``docs/decimation.md``, *Attributes* and *Seams*): with the attribute quadric
the scaled vertex attributes are part of the point (they follow the quadric in each row of
``attribute_quadrics``), and the kept vertex takes the minimiser's; with seams (``seams``) a
seam vertex moves only along its seam, and with corner records (``corner_nearest`` non-empty)
each face keeps its three (vertex, corner values) records in the first columns of
``state.face_data``, which every collapse updates (:func:`_carry_corners`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ..editing import (
    EDGE_SLOTS,
    FACE_SLOTS,
    LIVE_FACES,
    LIVE_VERTICES,
    STAMP,
    VERTEX_SLOTS,
    collapse,
    collapse_flips_triangle_normals,
    collapse_quality,
    edge_parameter,
    interpolate_vertex_data,
    is_collapse_ok,
    valence,
    vertex_quality,
)
from ._costs import (
    COST_MELAX,
    COST_QEM,
    COST_QEM_ATTRIBUTES,
    COST_RING,
    NOT_SEAM,
    SEAM,
    SEAM_SEGMENT,
    attribute_columns,
    edge_cost,
    generalized_quadrics,
    generalized_scratch,
    generalized_size,
    merges_seam,
    vertex_quadrics,
)
from ._heap import LOW, as_int64, entry_of, heap_pop, heap_remove, heap_set, item_of

if TYPE_CHECKING:
    from ..editing import EditableMesh, EditState

_inner = kernel(inner=True, refcount=False)
# Kernels with one call site are inlined into it at numba's level: a kernel of its own costs a
# compilation, a wrapper and a cache entry of its own (about 0.1-0.2 s of a first run each).
_single = kernel(inner=True, refcount=False, inline=True)
# Entry kernels (``meshforge precompile``'s tour reaches each of them).
_entry = kernel

# Stop reasons.
STOP_TARGET = 0
STOP_MAX_ERROR = 1
STOP_EXHAUSTED = 2
STOP_CHUNK = 3
STOP_RECORD_FULL = 4
_CHUNK = 1 << 62
STOP_NAMES = {STOP_TARGET: "target reached", STOP_MAX_ERROR: "max_error reached",
              STOP_EXHAUSTED: "no valid collapse left", STOP_CHUNK: "paused", STOP_RECORD_FULL: "record buffer full"}

# Collapse records (progressive meshes), recorded when ``rec_int`` has rows:
# rec_int[k] = (v0 removed, v1 kept, face beside h or −1, face beside twin(h) or −1);
# rec_float[k] = (v0's position, v1's position before, v1's position after);
# rec_faces[rec_off[k]:rec_off[k + 1]] = the faces around v0 that survive (their corner v0 becomes v1);
# rec_count = (records, face entries).

# Float parameters.
P_MIN_COS = 0
P_MAX_COST = 1
P_MIN_ANGLE = 2
P_MAX_ASPECT = 3
P_BOUNDARY_WEIGHT = 4
N_FLOAT_PARAMS = 5
# Integer parameters.
I_COST = 0
I_TARGET_FACES = 1
I_MAX_VALENCE = 2
I_AREA_WEIGHTED = 3
I_BOUNDARY_QUADRICS = 4
I_TARGET_VERTICES = 5
I_QUADRICS_GIVEN = 6
N_INT_PARAMS = 7
# Statistics (int64 out array).
S_STATUS = 0
S_COLLAPSES = 1
S_POPPED = 2
S_REFUSED_TOPOLOGY = 3
S_REFUSED_NORMAL = 4
S_REFUSED_QUALITY = 5
S_REFUSED_VALENCE = 6
S_HEAP_SIZE = 7
N_STATS = 8


@_inner
def _recost(e: int, he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
            vertex_he: NDArray[np.int32], points: NDArray[np.float64], locked_vertex: NDArray[np.bool_],
            locked_edge: NDArray[np.bool_], quadrics: NDArray[np.float64] | None,
            attribute_quadrics: NDArray[np.float64] | None, ring: NDArray[np.float64] | None, melax: bool | None,
            merged: NDArray[np.float64], place: NDArray[np.float64], best_h: NDArray[np.int32],
            cur: NDArray[np.float64], heap: NDArray[np.uint64], pos: NDArray[np.int32], size: int,
            f32: NDArray[np.float32], u32: NDArray[np.uint32], seams: NDArray[np.uint8] | None) -> int:
    """Re-cost edge e and move (or insert, or remove) its heap entry; returns the new heap size."""
    c = edge_cost(e, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge, quadrics,
                  attribute_quadrics, ring, melax, merged, place, best_h, seams)
    if not c < np.inf:
        cur[e] = np.inf
        removed: int = heap_remove(heap, pos, size, e)
        return removed
    cur[e] = c
    new_size: int = heap_set(heap, pos, size, entry_of(c, e, f32, u32))
    return new_size


# ---------------------------------------------------------------------- set-up
@_single
def _set_up(state: EditState, fparams: NDArray[np.float64], iparams: NDArray[np.int64],
            quadrics: NDArray[np.float64] | None, attribute_quadrics: NDArray[np.float64] | None,
            ring: NDArray[np.float64] | None, melax: bool | None, merged: NDArray[np.float64],
            place: NDArray[np.float64], best_h: NDArray[np.int32], cur: NDArray[np.float64], heap: NDArray[np.uint64],
            pos: NDArray[np.int32], f32: NDArray[np.float32], u32: NDArray[np.uint32], stats: NDArray[np.int64],
            seams: NDArray[np.uint8] | None, recost: NDArray[np.bool_]) -> None:
    """The cost's vertex data (quadrics or 1-ring sums), every edge's first cost, and the heap.

    ``recost`` non-empty (one flag per edge slot): the costs are given (``cur``, ``place``,
    ``best_h`` carried over, e.g. from glued parts) and only the flagged edges are costed."""
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    n_v = state.counts[VERTEX_SLOTS]
    n_e = state.counts[EDGE_SLOTS]
    n_f = state.counts[FACE_SLOTS]
    if quadrics is not None and iparams[I_QUADRICS_GIVEN] == 0:
        vertex_quadrics(he_to, he_next, he_face, state.face_he, state.face_deleted, state.edge_deleted, points, n_f,
                        n_e, iparams[I_AREA_WEIGHTED] != 0, iparams[I_BOUNDARY_QUADRICS] != 0,
                        fparams[P_BOUNDARY_WEIGHT], quadrics)
    if attribute_quadrics is not None and iparams[I_QUADRICS_GIVEN] == 0:
        generalized_quadrics(he_to, he_next, he_face, state.face_he, state.face_deleted, state.edge_deleted, points,
                             n_f, n_e, iparams[I_AREA_WEIGHTED] != 0, iparams[I_BOUNDARY_QUADRICS] != 0,
                             fparams[P_BOUNDARY_WEIGHT], attribute_quadrics)
    if ring is not None:
        _ring_sums(he_to, he_next, vertex_he, state.vertex_deleted, points, n_v, ring)
    # Every edge is costed by the loop's own _recost (inserted one by one: a sift-up of random keys
    # moves about one level, as fast as Floyd's build here), so the cost functions are inlined
    # into one kernel only and compile once for both entries.
    size = 0
    carried = len(recost) > 0
    for e in range(n_e):
        if state.edge_deleted[e]:
            continue
        if carried and not recost[e]:
            c = cur[e]
            if c < np.inf:
                size = heap_set(heap, pos, size, entry_of(c, e, f32, u32))
        else:
            size = _recost(e, he_to, he_next, he_face, vertex_he, points, state.locked_vertex, state.locked_edge,
                           quadrics, attribute_quadrics, ring, melax, merged, place, best_h, cur, heap, pos, size,
                           f32, u32, seams)
    stats[S_HEAP_SIZE] = size


@_inner
def _ring_sums(he_to: NDArray[np.int32], he_next: NDArray[np.int32], vertex_he: NDArray[np.int32],
               vertex_deleted: NDArray[np.bool_], points: NDArray[np.float64], n_v: int,
               ring: NDArray[np.float64]) -> None:
    """(n, Σx, Σy, Σz, Σ|v|²) over each vertex's 1-ring."""
    for v in range(n_v):
        g0 = vertex_he[v]
        if vertex_deleted[v] or g0 < 0:
            continue
        g = g0
        while True:
            w = he_to[g]
            ring[v, 0] += 1.0
            ring[v, 1] += points[w, 0]
            ring[v, 2] += points[w, 1]
            ring[v, 3] += points[w, 2]
            ring[v, 4] += points[w, 0] ** 2 + points[w, 1] ** 2 + points[w, 2] ** 2
            g = he_next[g ^ 1]
            if g == g0:
                break


def scratch_size(code: int, quadric_width: int) -> int:
    """Floats of the engine's scratch for the merged data of an edge (``quadric_width``: the
    floats of a row of the attribute quadric)."""
    if code == COST_QEM_ATTRIBUTES:
        floats: int = generalized_scratch(3 + attribute_columns(quadric_width))
        return floats
    return 10


# ---------------------------------------------------------------------- the loop
@_single
def joins_seam_vertices(he_to: NDArray[np.int32], he_next: NDArray[np.int32], vertex_he: NDArray[np.int32],
                         seam: NDArray[np.bool_], stamp: NDArray[np.int64], mark: int, v0: int, v1: int) -> bool:
    """Collapsing v0 into the seam vertex v1 makes a new edge from v1 to another seam vertex
    (``stamp[w] == mark`` on the neighbours w of v1, as ``is_collapse_ok`` leaves them)."""
    g0 = vertex_he[v0]
    g = g0
    while True:
        w = he_to[g]
        if w != v1 and seam[w] and stamp[w] != mark:
            return True
        g = he_next[g ^ 1]
        if g == g0:
            break
    return False


@_entry
def run_engine(state: EditState, fparams: NDArray[np.float64], iparams: NDArray[np.int64],
               quadrics: NDArray[np.float64] | None, attribute_quadrics: NDArray[np.float64] | None,
               ring: NDArray[np.float64] | None, melax: bool | None, merged: NDArray[np.float64],
               place: NDArray[np.float64], best_h: NDArray[np.int32], cur: NDArray[np.float64],
               heap: NDArray[np.uint64], pos: NDArray[np.int32], f32: NDArray[np.float32], u32: NDArray[np.uint32],
               stats: NDArray[np.int64], seams: NDArray[np.uint8] | None, max_cost_done: NDArray[np.float64],
               chunk: int, rec_int: NDArray[np.int32], rec_float: NDArray[np.float64], rec_off: NDArray[np.int64],
               rec_faces: NDArray[np.int32], rec_count: NDArray[np.int64], seam: NDArray[np.bool_],
               corner_nearest: NDArray[np.bool_] | None, dirty: NDArray[np.bool_]) -> None:
    """Collapse until the target, the error bound, an empty heap, or ``chunk`` collapses (then STOP_CHUNK).

    ``chunk = −1``: the set-up instead (:func:`_set_up`, with ``dirty`` as its ``recost`` flags).

    ``dirty`` (empty, or a flag per edge slot) switches on lazy re-costing: the edges around a
    collapse that have a heap entry are only flagged, and re-costed when they reach the top.

    ``seam`` (empty, or a flag per vertex slot): the locked seam vertices of a part
    (:mod:`._parts`); a collapse may not join two of them by a new edge, which the part on the
    other side of the seam could create too.  ``seams`` (None for the plain engine; else the
    attribute seams: a code per edge slot, then a flag per vertex slot, see
    :func:`._costs.edge_cost`, empty when there are none) and ``corner_nearest`` (None for the
    plain engine; else, for corner records, per value column whether it is copied from the
    nearer end instead of interpolated, empty without them).  The quality checks
    (``P_MIN_ANGLE``, ``P_MAX_ASPECT``) are part of the engine with ``seams``.
    """
    if chunk < 0:  # the set-up: ``dirty`` holds the edges to re-cost
        _set_up(state, fparams, iparams, quadrics, attribute_quadrics, ring, melax, merged, place, best_h, cur, heap,
                pos, f32, u32, stats, seams, dirty)
        return
    he_to, he_next, he_prev, he_face, vertex_he, points = state.he_to, state.he_next, state.he_prev, state.he_face, \
        state.vertex_he, state.points
    edge_deleted, counts = state.edge_deleted, state.counts
    locked_vertex, locked_edge = state.locked_vertex, state.locked_edge
    target = iparams[I_TARGET_FACES]
    target_vertices = iparams[I_TARGET_VERTICES]
    max_valence = iparams[I_MAX_VALENCE]
    min_cos = fparams[P_MIN_COS]
    max_cost = fparams[P_MAX_COST]
    min_angle = fparams[P_MIN_ANGLE]
    max_aspect = fparams[P_MAX_ASPECT]
    # The engine with seams (``seams`` not None): attribute seams, corner records, quality checks.
    check_quality = False
    has_seams = False
    corners = False
    wedge_values = np.zeros((2, 0))
    if seams is not None:
        check_quality = min_angle > 0.0 or max_aspect < np.inf
        has_seams = len(seams) > 0
        # corner_nearest is an array whenever seams is one (Engine passes both or neither)
        corners = len(corner_nearest) > 0  # type: ignore[arg-type]
        wedge_values = np.zeros((2, len(corner_nearest)))  # type: ignore[arg-type]
    n_edge_slots = len(best_h)  # where the vertex flags of ``seams`` start
    carry_data = state.vertex_data.shape[1] > 0 or corners
    p = np.zeros(3)
    size = stats[S_HEAP_SIZE]
    done = 0
    status = STOP_EXHAUSTED
    recording = len(rec_int) > 0
    lazy = len(dirty) > 0
    while True:
        if recording and rec_count[0] >= len(rec_int):
            status = STOP_RECORD_FULL
            break
        if counts[LIVE_FACES] <= target or counts[LIVE_VERTICES] <= target_vertices:
            status = STOP_TARGET
            break
        if done >= chunk:
            status = STOP_CHUNK
            break
        if size == 0:
            status = STOP_EXHAUSTED
            break
        e = item_of(heap[0])
        if lazy and dirty[e]:  # its key is a lower bound of its cost: re-cost, then look again
            dirty[e] = False
            size = _recost(e, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge, quadrics,
                           attribute_quadrics, ring, melax, merged, place, best_h, cur, heap, pos, size, f32, u32,
                           seams)
            continue
        c = cur[e]
        stats[S_POPPED] += 1
        if c > max_cost:
            status = STOP_MAX_ERROR  # left in the heap: a later call with a larger bound resumes
            break
        size = heap_pop(heap, pos, size)
        cur[e] = np.inf  # no entry until a collapse next to it re-costs it
        h = as_int64(best_h[e])  # (the guards and operators compile for int64 half-edges only)
        if not is_collapse_ok(state, h):
            stats[S_REFUSED_TOPOLOGY] += 1
            continue
        v0 = he_to[h ^ 1]
        v1 = he_to[h]
        fh = he_face[h]
        fo = he_face[h ^ 1]
        if len(seam) > 0 and seam[v1] and joins_seam_vertices(he_to, he_next, vertex_he, seam, state.stamp,
                                                               counts[STAMP], v0, v1):
            stats[S_REFUSED_TOPOLOGY] += 1
            continue
        if seams is not None and has_seams and seams[e] != NOT_SEAM and merges_seam(he_next, he_face, seams, h):
            stats[S_REFUSED_TOPOLOGY] += 1  # the ring changed since it was costed
            continue
        if max_valence > 0:
            sides = (1 if fh >= 0 else 0) + (1 if fo >= 0 else 0)
            if valence(state, v0) + valence(state, v1) - 2 - sides > max_valence:
                stats[S_REFUSED_VALENCE] += 1
                continue
        p[0], p[1], p[2] = place[e, 0], place[e, 1], place[e, 2]
        if collapse_flips_triangle_normals(state, h, p, min_cos):
            stats[S_REFUSED_NORMAL] += 1
            continue
        if seams is not None and check_quality:
            angle, aspect = collapse_quality(state, h, p)
            if angle < min_angle or aspect > max_aspect:
                a0, s0 = vertex_quality(state, v0)
                a1, s1 = vertex_quality(state, v1)
                if (angle < min_angle and angle < min(a0, a1)) or (aspect > max_aspect and aspect > max(s0, s1)):
                    stats[S_REFUSED_QUALITY] += 1
                    continue
        if recording and not _record(he_next, he_face, vertex_he, points, h, v0, v1, p, rec_int, rec_float, rec_off,
                                     rec_faces, rec_count):
            cur[e] = c  # put the candidate back and let Python grow the buffers
            size = heap_set(heap, pos, size, entry_of(c, e, f32, u32))
            status = STOP_RECORD_FULL
            break
        t = edge_parameter(points, v0, v1, p) if carry_data else 1.0
        # The edges the collapse deletes besides e: the v0 side of each triangle beside h.
        side_h = he_prev[h] >> 1 if fh >= 0 else -1
        side_o = he_next[h ^ 1] >> 1 if fo >= 0 else -1
        v0_seam = -1
        if seams is not None and has_seams:
            if corners:  # on the rings before the collapse (it cannot fail after is_collapse_ok)
                # corner_nearest is an array whenever seams is (unused-ignore: while _numba.kernel is untyped)
                _carry_corners(he_next, he_face, state.face_data, seams,
                               corner_nearest, wedge_values, h, v0, v1, t)  # type: ignore[arg-type, unused-ignore]
            if seams[e] != NOT_SEAM:
                v0_seam = _other_seam_edge(he_next, vertex_he, seams, v0, e)
        if collapse(state, h) < 0:  # cannot happen after is_collapse_ok; be safe
            stats[S_REFUSED_TOPOLOGY] += 1
            continue
        for side in (side_h, side_o):
            if side >= 0 and edge_deleted[side]:
                cur[side] = np.inf
                if lazy:
                    dirty[side] = False
                size = heap_remove(heap, pos, size, side)
        if carry_data:  # v1 takes the data at p: weight t of its own, 1 − t of v0's (labels: the nearer end's)
            interpolate_vertex_data(state, v1, v1, t, v0, 1.0 - t, -1, 0.0)
        if seams is not None and has_seams and seams[n_edge_slots + v1] != 0:
            if p[0] != points[v1, 0] or p[1] != points[v1, 1] or p[2] != points[v1, 2]:
                _seam_chords(he_next, vertex_he, seams, v1)  # v1 moved: its seam edges are chords now
            elif v0_seam >= 0:
                seams[v0_seam] = SEAM  # v0's other seam edge now joins v1: a chord
        points[v1, 0], points[v1, 1], points[v1, 2] = p[0], p[1], p[2]
        if quadrics is not None:
            for k in range(10):
                quadrics[v1, k] += quadrics[v0, k]
        if ring is not None:
            for k in range(5):
                ring[v1, k] += ring[v0, k]
        if attribute_quadrics is not None:
            width = attribute_quadrics.shape[1]
            m = attribute_columns(width)
            for k in range(width - m):
                attribute_quadrics[v1, k] += attribute_quadrics[v0, k]
            for k in range(m):
                attribute_quadrics[v1, width - m + k] = place[e, 3 + k]  # the minimiser's attributes
        done += 1
        stats[S_COLLAPSES] += 1
        max_cost_done[0] = max(max_cost_done[0], c)
        # Re-cost the edges around the kept vertex (and around its neighbours for Melax).
        g0 = vertex_he[v1]
        g = g0
        while True:
            if lazy and pos[g >> 1] >= 0:
                dirty[g >> 1] = True
            else:
                size = _recost(g >> 1, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge,
                               quadrics, attribute_quadrics, ring, melax, merged, place, best_h, cur, heap, pos, size,
                               f32, u32, seams)
            if melax is not None:
                k0 = vertex_he[he_to[g]]
                k = k0
                while True:
                    if he_to[k] != v1:
                        size = _recost(k >> 1, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge,
                                       quadrics, attribute_quadrics, ring, melax, merged, place, best_h, cur, heap,
                                       pos, size, f32, u32, seams)
                    k = he_next[k ^ 1]
                    if k == k0:
                        break
            g = he_next[g ^ 1]
            if g == g0:
                break
    stats[S_HEAP_SIZE] = size
    stats[S_STATUS] = status



init_engine = run_engine
"""The set-up is ``run_engine`` called with ``chunk = −1`` (one compiled entry instead of two: the
re-costing, the heap and the cost functions are then linked, typed and written to the cache
once, about 2 s of a first run's compilation)."""


@_inner
def _carry_corners(he_next: NDArray[np.int32], he_face: NDArray[np.int32], face_data: NDArray[np.float64],
                   seams: NDArray[np.uint8], nearest: NDArray[np.bool_], sides: NDArray[np.float64], h: int, v0: int,
                   v1: int, t: float) -> None:
    """Update the corner records for the collapse of h (v0 → v1 at parameter t along v0 → v1).

    Each side of the edge (the face beside h, the face beside its twin) gives its wedge's new
    value at v1: (1 − t)·(its corner value at v0) + t·(its corner value at v1) (from the nearer
    end for label columns).  Every surviving face around v0 gets, in its record of v0, the
    vertex v1 and the value of its side; when v1 moves (t < 1), every face around v1 gets its
    side's value too.  Sides change where the walk around the vertex crosses a seam edge:
    a removable vertex has no seam edge or two, the edge itself and one more, so the faces
    around it form one wedge or the two wedges beside the edge.  (A kept vertex that moves is
    such a vertex too; one that does not, t = 1, keeps its values.)
    """
    n_values = len(nearest)
    stride = 1 + n_values
    fh = he_face[h]
    fo = he_face[h ^ 1]
    for side in range(2):
        f = fh if side == 0 else fo
        if f < 0 or (side == 1 and seams[h >> 1] == NOT_SEAM):  # one side only, or one wedge across a non-seam
            f = fh if fh >= 0 else fo                        # edge (its values agree up to the seam tolerance)
        r0 = _record_of(face_data, f, v0, stride)
        r1 = _record_of(face_data, f, v1, stride)
        for k in range(n_values):
            x0 = face_data[f, r0 + 1 + k]
            x1 = face_data[f, r1 + 1 + k]
            if nearest[k]:
                sides[side, k] = x0 if t < 0.5 else x1
            else:
                sides[side, k] = (1.0 - t) * x0 + t * x1
    _write_wedges(he_next, he_face, face_data, seams, sides, stride, h, 0, v0, v1, fh, fo)
    if t < 1.0:
        _write_wedges(he_next, he_face, face_data, seams, sides, stride, h ^ 1, 1, v1, v1, fh, fo)


@_inner
def _other_seam_edge(he_next: NDArray[np.int32], vertex_he: NDArray[np.int32], seams: NDArray[np.uint8], v: int,
                     e: int) -> int:
    """The seam edge at v other than e (−1 if none)."""
    g0 = vertex_he[v]
    g = g0
    while True:
        if seams[g >> 1] != NOT_SEAM and g >> 1 != e:
            other: int = g >> 1
            return other
        g = he_next[g ^ 1]
        if g == g0:
            return -1


@_inner
def _seam_chords(he_next: NDArray[np.int32], vertex_he: NDArray[np.int32], seams: NDArray[np.uint8], v: int) -> None:
    """The seam segments at v become chords (SEAM_SEGMENT → SEAM)."""
    g0 = vertex_he[v]
    g = g0
    while True:
        if seams[g >> 1] == SEAM_SEGMENT:
            seams[g >> 1] = SEAM
        g = he_next[g ^ 1]
        if g == g0:
            break


@_inner
def _write_wedges(he_next: NDArray[np.int32], he_face: NDArray[np.int32], face_data: NDArray[np.float64],
                  seams: NDArray[np.uint8], sides: NDArray[np.float64], stride: int, g0: int, side: int, v: int,
                  new_v: int, fh: int, fo: int) -> None:
    """Walk the faces around from(g0) starting with the face of g0 (on ``side``), flipping sides at
    seam edges; set each face's record of v (other than fh and fo) to (new_v, its side's values)."""
    g = g0
    while True:
        f = he_face[g]
        if f >= 0 and f != fh and f != fo:
            r = _record_of(face_data, f, v, stride)
            face_data[f, r] = new_v
            for k in range(stride - 1):
                face_data[f, r + 1 + k] = sides[side, k]
        if seams[g >> 1] != NOT_SEAM:
            side ^= 1
        g = he_next[g ^ 1]
        if g == g0:
            break


@_inner
def _record_of(face_data: NDArray[np.float64], f: int, v: int, stride: int) -> int:
    """Column of face f's corner record of vertex v (the faces' records always hold their vertices)."""
    if face_data[f, stride] == v:
        return stride
    if face_data[f, 2 * stride] == v:
        return 2 * stride
    return 0


@_single
def _record(he_next: NDArray[np.int32], he_face: NDArray[np.int32], vertex_he: NDArray[np.int32],
            points: NDArray[np.float64], h: int, v0: int, v1: int, p: NDArray[np.float64], rec_int: NDArray[np.int32],
            rec_float: NDArray[np.float64], rec_off: NDArray[np.int64], rec_faces: NDArray[np.int32],
            rec_count: NDArray[np.int64]) -> bool:
    """Append the collapse of h (v0 → v1 at p) to the records; False when the face buffer is full."""
    k = rec_count[0]
    n_fe = rec_count[1]
    fh = he_face[h]
    fo = he_face[h ^ 1]
    g0 = vertex_he[v0]
    g = g0
    while True:
        f = he_face[g]
        if f >= 0 and f != fh and f != fo:
            if n_fe >= len(rec_faces):
                return False
            rec_faces[n_fe] = f
            n_fe += 1
        g = he_next[g ^ 1]
        if g == g0:
            break
    rec_int[k, 0], rec_int[k, 1], rec_int[k, 2], rec_int[k, 3] = v0, v1, fh, fo
    for j in range(3):
        rec_float[k, j] = points[v0, j]
        rec_float[k, 3 + j] = points[v1, j]
        rec_float[k, 6 + j] = p[j]
    rec_off[k + 1] = n_fe
    rec_count[0] = k + 1
    rec_count[1] = n_fe
    return True


# ---------------------------------------------------------------------- the driver
CarriedCosts = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int32], NDArray[np.bool_], NDArray[np.bool_]]
"""``Engine``'s ``costs``: (cost, place, best_h, dirty, recost) per edge slot in use."""


class Engine:
    """The engine's buffers for one editable mesh (changed in place), resumable with new bounds.

    ``quadrics`` (QEM): the vertices' starting quadrics, (vertex slots, 10); computed from the
    faces when not given.  ``seam``: flags of a part's seam vertices (see ``run_engine``).
    ``coords`` (the attribute quadric, ``I_COST = COST_QEM_ATTRIBUTES``): the scaled attributes
    per vertex, (vertex slots, m).  ``seam_edge`` (per edge) and ``on_seam`` (per vertex): the
    attribute seams.  ``corner_nearest``: per corner value column, copied from the nearer end
    (labels) — given, the first columns of ``face_data`` are the faces' corner records.  After a
    run, ``stats``, ``max_cost`` (the largest cost applied), ``quadrics`` and ``coords`` (per
    vertex slot) and ``records`` hold what was done.  Without attribute seams, corner records
    and quality bounds the plain engine runs (see the module docstring).
    """

    def __init__(self, em: EditableMesh, fparams: NDArray[np.float64], iparams: NDArray[np.int64], *,
                 quadrics: NDArray[np.float64] | None = None, seam: NDArray[np.bool_] | None = None,
                 record: bool = False, coords: NDArray[np.float64] | None = None,
                 seam_edge: NDArray[np.bool_] | None = None, on_seam: NDArray[np.bool_] | None = None,
                 corner_nearest: NDArray[np.bool_] | None = None,
                 costs: CarriedCosts | None = None) -> None:
        """``costs``: None, or (cost, place, best_h, dirty, recost) per edge slot in use — the
        candidates carried over (QEM with given ``quadrics``), of which only the ``recost``
        edges are costed anew (``dirty``: the lazy re-costing flags, as in :func:`run_engine`)."""
        state = em.state
        self.em = em
        code = int(iparams[I_COST])
        cap_v, cap_e = len(state.vertex_he), len(state.edge_deleted)
        self.fparams = fparams.copy()
        self.iparams = iparams.copy()
        self.iparams[I_QUADRICS_GIVEN] = int(quadrics is not None)
        m = 0 if coords is None else coords.shape[1]
        width = generalized_size(3 + m) if code == COST_QEM_ATTRIBUTES else 10
        # The attribute quadric's rows: the quadric, then the vertex's attribute coordinates.
        self.quadrics = np.zeros((cap_v if code in (COST_QEM, COST_QEM_ATTRIBUTES) else 0, width + m))
        if quadrics is not None:
            self.quadrics[:len(quadrics), :width] = quadrics
        self.coords = self.quadrics[:, width:]
        if coords is not None:
            self.coords[:len(coords)] = coords
        # The cost's data: one given, the others None (each cost compiles its own engine).
        data = (self.quadrics if code == COST_QEM else None, self.quadrics if code == COST_QEM_ATTRIBUTES else None,
                np.zeros((cap_v, 5)) if code == COST_RING else None, True if code == COST_MELAX else None)
        self.cost = np.full(cap_e, np.inf)  # the current cost of each edge (inf: no heap entry)
        f32 = np.zeros(1, np.float32)
        self.stats = np.zeros(N_STATS, np.int64)
        self._max_cost = np.zeros(1)
        quality = self.fparams[P_MIN_ANGLE] > 0.0 or self.fparams[P_MAX_ASPECT] < np.inf
        seams = None  # the plain engine
        if seam_edge is not None or corner_nearest is not None or quality:
            seams = np.zeros(0, np.uint8)
            if seam_edge is not None:  # every seam edge starts as a segment of the input seam
                seams = np.zeros(cap_e + cap_v, np.uint8)
                seams[:len(seam_edge)] = np.where(seam_edge, SEAM_SEGMENT, NOT_SEAM)
                # on_seam is given with seam_edge
                seams[cap_e:cap_e + len(on_seam)] = on_seam  # type: ignore[arg-type, assignment]
            corner_nearest = np.zeros(0, np.bool_) if corner_nearest is None else \
                np.ascontiguousarray(corner_nearest, np.bool_)
        self._corner_nearest = corner_nearest
        self._heap = np.zeros(max(em.edge_slots, 1), np.uint64)
        self._place, self._best_h = np.zeros((cap_e, 3 + m)), np.zeros(cap_e, np.int32)
        self._args = (state, self.fparams, self.iparams, *data, np.zeros(scratch_size(code, self.quadrics.shape[1])),
                      self._place, self._best_h, self.cost, self._heap, np.full(cap_e, -1, np.int32), f32,
                      f32.view(np.uint32), self.stats, seams)
        # Lazy re-costing where an edge's cost can only grow: QEM and the 1-ring sums (sums of
        # squares), without attribute seams (whose rules change with the ring).
        self._dirty = np.zeros(cap_e if code in (COST_QEM, COST_RING) and seam_edge is None else 0, np.bool_)
        recost = np.zeros(0, np.bool_)
        if costs is not None:
            cost, carried_place, carried_best, dirty, recost = costs
            n = len(cost)
            self.cost[:n], self._place[:n, :3], self._best_h[:n] = cost, carried_place, carried_best
            self._dirty[:n] = dirty
        self._seam = _padded(seam, cap_v)
        self.records = _Records(em.n_faces if record else 0)
        run_engine(*self._args, self._max_cost, -1, *self.records.arrays(), self._seam, self._corner_nearest, recost)

    @property
    def max_cost(self) -> float:
        return float(self._max_cost[0])

    @property
    def next_cost(self) -> float:
        """The cost of the heap's top candidate (a lower bound if it awaits re-costing); inf when empty."""
        if self.stats[S_HEAP_SIZE] == 0:
            return np.inf
        return float(self.cost[int(self._heap[0] & LOW)])

    @property
    def candidates(self) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.bool_]]:
        """(place, best_h, dirty) of every edge slot: with ``cost``, what ``costs`` carries over."""
        return self._place, self._best_h, self._dirty

    def run(self, *, target_faces: int | None = None, max_cost: float | None = None,
            progress: Callable[[int], object] | None = None) -> int:
        """Collapse until a stop (the given bounds replace the parameters'); returns the stop code."""
        if target_faces is not None:
            self.iparams[I_TARGET_FACES] = target_faces
        if max_cost is not None:
            self.fparams[P_MAX_COST] = max_cost
        n_faces = self.em.n_faces
        chunk = _CHUNK if progress is None else max(1, (n_faces - int(self.iparams[I_TARGET_FACES])) // 200)
        while True:
            run_engine(*self._args, self._max_cost, chunk, *self.records.arrays(), self._seam, self._corner_nearest,
                       self._dirty)
            if self.stats[S_STATUS] == STOP_RECORD_FULL:
                self.records.grow()
                continue
            if progress is not None:
                progress(self.em.n_faces)
            if self.stats[S_STATUS] != STOP_CHUNK:
                return int(self.stats[S_STATUS])


def _padded(flags: NDArray[np.bool_] | None, n: int) -> NDArray[np.bool_]:
    """``flags`` (one per slot in use) as a bool array of the capacity ``n``; empty when None."""
    if flags is None:
        return np.zeros(0, np.bool_)
    out = np.zeros(n, np.bool_)
    out[:len(flags)] = flags
    return out


class _Records:
    """Growable buffers for the engine's collapse records (empty when not recording)."""

    def __init__(self, n_faces: int) -> None:
        n = max(n_faces // 2, 16) if n_faces else 0
        self.rec_int = np.zeros((n, 4), np.int32)
        self.rec_float = np.zeros((n, 9))
        self.rec_off = np.zeros(n + 1, np.int64)
        self.rec_faces = np.zeros(6 * n, np.int32)
        self.rec_count = np.zeros(2, np.int64)

    def arrays(self) -> tuple[NDArray[np.int32], NDArray[np.float64], NDArray[np.int64], NDArray[np.int32],
                              NDArray[np.int64]]:
        return self.rec_int, self.rec_float, self.rec_off, self.rec_faces, self.rec_count

    def grow(self) -> None:
        k, n_fe = int(self.rec_count[0]), int(self.rec_count[1])
        if k >= len(self.rec_int):
            n = 2 * len(self.rec_int)
            self.rec_int = np.concatenate([self.rec_int, np.zeros_like(self.rec_int)])[:n]
            self.rec_float = np.concatenate([self.rec_float, np.zeros_like(self.rec_float)])[:n]
            self.rec_off = np.concatenate([self.rec_off, np.zeros(n + 1 - len(self.rec_off), np.int64)])
        else:
            self.rec_faces = np.concatenate([self.rec_faces, np.zeros(max(len(self.rec_faces), 1024), np.int32)])
        assert n_fe <= len(self.rec_faces)

    def result(self) -> dict[str, NDArray[Any]]:
        k, n_fe = int(self.rec_count[0]), int(self.rec_count[1])
        return {"collapses": self.rec_int[:k].copy(), "positions": self.rec_float[:k].copy(),
                "offsets": self.rec_off[:k + 1].copy(), "faces": self.rec_faces[:n_fe].copy()}
