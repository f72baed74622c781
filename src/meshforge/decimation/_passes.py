"""Decimation in passes of endpoint-disjoint collapses (QEM): ``engine="passes"`` of :func:`decimate`.

Each pass collapses a set of edges that share no end, all of them under one cost bound, and
applies them in memory order instead of one heap pop at a time:

1. **Re-cost** the edges around the vertices the previous pass kept (their quadric or an end
   moved); every other edge keeps its cost (refused edges stay out until re-costed, as in the
   greedy engine).
2. **Bound.** A histogram of the top 16 bits of the edges' float32 costs (sign 0, the exponent
   and 7 mantissa bits: buckets 1/128 of a cost wide); the bound is the top of the first bucket
   at which at least ``want`` edges are at or under it, ``want`` the collapses still needed
   ((faces − target) / 2).  The candidates are the edges of buckets 0..top (and under
   ``max_error``), put in bucket order by a counting sort over the same histogram (memory
   order within a bucket).
3. **Matching.** In that order, a candidate is taken when neither of its ends was taken in
   the pass.  A QEM cost depends only on the quadrics and positions of the edge's two ends,
   and no other collapse of the pass touches those, so every collapse applied in the pass costs
   exactly what it was sorted by; what another collapse can change — the link condition, the
   fold test of the faces around it — is checked when it is applied.
4. **Apply** in edge order (memory order: the half-edges, positions and quadrics a collapse
   touches are mostly in cache), each after the greedy engine's guards (the editing core's
   ``is_collapse_ok``: link condition, boundary rules, locks; the part-seam rule for the cut
   copies of non-manifold input; the fold test ``collapse_flips_triangle_normals``), carrying
   the vertex data as the greedy engine does.  The pass whose matching reaches the target
   applies its collapses cheapest first and stops at the target.

This is the structure of A. Kapoulkine's meshoptimizer simplifier (passes over flat arrays,
costs sorted by their top bits, an error limit per pass, each vertex in one collapse per pass)
with Garland & Heckbert's quadrics and optimal placement, the link condition and the fold test
of the greedy engine, so the output stays manifold.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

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
    edge_parameter,
    interpolate_vertex_data,
    is_collapse_ok,
)
from ._costs import edge_cost, vertex_quadrics
from ._engine import (
    I_AREA_WEIGHTED,
    I_BOUNDARY_QUADRICS,
    I_QUADRICS_GIVEN,
    I_TARGET_FACES,
    I_TARGET_VERTICES,
    P_BOUNDARY_WEIGHT,
    P_MAX_COST,
    P_MIN_COS,
    S_COLLAPSES,
    S_POPPED,
    S_REFUSED_NORMAL,
    S_REFUSED_TOPOLOGY,
    S_STATUS,
    STOP_EXHAUSTED,
    STOP_MAX_ERROR,
    STOP_TARGET,
    joins_seam_vertices,
)
from ._heap import as_int64

if TYPE_CHECKING:
    from ..editing import EditableMesh, EditState

_entry = kernel
_single = kernel(inner=True, refcount=False, inline=True)

_BUCKETS = 1 << 16
# Statistics of the passes (after the engine's N_STATS entries).
S_PASSES = 8
N_PASS_STATS = 9


@_entry
def run_passes(state: EditState, fparams: NDArray[np.float64], iparams: NDArray[np.int64],
               quadrics: NDArray[np.float64], merged: NDArray[np.float64], place: NDArray[np.float64],
               best_h: NDArray[np.int32], cur: NDArray[np.float64], stats: NDArray[np.int64],
               seam: NDArray[np.bool_], max_cost_done: NDArray[np.float64]) -> None:
    """Collapse in passes until the target, the error bound, or no valid collapse is left
    (``stats[S_STATUS]``).  ``quadrics`` (10 per vertex slot) are computed here unless
    ``iparams[I_QUADRICS_GIVEN]``; ``seam`` (empty, or a flag per vertex slot): locked vertices
    that no collapse may join by a new edge (the cut copies of non-manifold input)."""
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    edge_deleted, counts = state.edge_deleted, state.counts
    locked_vertex, locked_edge = state.locked_vertex, state.locked_edge
    n_v = counts[VERTEX_SLOTS]
    n_e = counts[EDGE_SLOTS]
    n_f = counts[FACE_SLOTS]
    target = iparams[I_TARGET_FACES]
    target_vertices = iparams[I_TARGET_VERTICES]
    min_cos = fparams[P_MIN_COS]
    max_cost = fparams[P_MAX_COST]
    if iparams[I_QUADRICS_GIVEN] == 0:
        vertex_quadrics(he_to, he_next, he_face, state.face_he, state.face_deleted, edge_deleted, points, n_f, n_e,
                        iparams[I_AREA_WEIGHTED] != 0, iparams[I_BOUNDARY_QUADRICS] != 0,
                        fparams[P_BOUNDARY_WEIGHT], quadrics)
    f32 = np.zeros(1, np.float32)
    u32 = f32.view(np.uint32)
    # The live edges (compacted every pass), each edge's dirty flag, the candidates' keys, the chosen.
    live = np.empty(n_e, np.int32)
    n_live = 0
    for e in range(n_e):
        if edge_deleted[e]:
            continue
        cur[e] = edge_cost(e, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge, quadrics, None,
                           None, None, merged, place, best_h, None)
        live[n_live] = e
        n_live += 1
    dirty = np.zeros(n_e, np.bool_)
    dirty_list = np.empty(n_e, np.int32)
    n_dirty = 0
    mark = np.zeros(n_v, np.int32)
    ordered = np.empty(n_e, np.int32)
    taken = np.zeros(n_e, np.bool_)
    chosen = np.empty(n_e, np.int32)
    hist = np.zeros(_BUCKETS, np.int64)
    p = np.zeros(3)
    status = STOP_EXHAUSTED
    has_seam = len(seam) > 0
    carry_data = state.vertex_data.shape[1] > 0
    pass_mark = 0
    while True:
        if counts[LIVE_FACES] <= target or counts[LIVE_VERTICES] <= target_vertices:
            status = STOP_TARGET
            break
        # 1. re-cost the edges around the last pass's kept vertices, then the bound: a histogram
        #    of the top 16 bits of the live edges' float32 costs
        for i in range(n_dirty):
            e = dirty_list[i]
            dirty[e] = False
            if not edge_deleted[e]:
                cur[e] = edge_cost(e, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge, quadrics,
                                   None, None, None, merged, place, best_h, None)
        n_dirty = 0
        hist[:] = 0
        kept = 0
        n_finite = 0
        for i in range(n_live):
            e = live[i]
            if edge_deleted[e]:
                continue
            live[kept] = e
            kept += 1
            c = cur[e]
            if c < np.inf and c <= max_cost:
                f32[0] = c
                hist[u32[0] >> 16] += 1
                n_finite += 1
        n_live = kept
        if n_finite == 0:
            status = STOP_MAX_ERROR if max_cost < np.inf and _any_finite(cur, live, n_live) else STOP_EXHAUSTED
            break
        want = max((counts[LIVE_FACES] - target) // 2, 1)
        total = 0
        top = 0
        for b in range(_BUCKETS):
            total += hist[b]
            top = b
            if total >= want:
                break
        # 2. the candidates (the edges of buckets 0..top), ordered by bucket with a counting
        #    sort: by cost to 1/128 (the top 16 bits), in memory order within a bucket
        start = 0
        for k in range(top + 1):
            count = hist[k]
            hist[k] = start
            start += count
        n_cand = start
        for i in range(n_live):
            e = live[i]
            c = cur[e]
            if c < np.inf and c <= max_cost:
                f32[0] = c
                k = u32[0] >> 16
                if k <= top:
                    ordered[hist[k]] = e
                    hist[k] += 1
        # 3. cheapest first, each candidate without an end taken by one before it
        pass_mark += 1
        n_chosen = 0
        for i in range(n_cand):
            e = ordered[i]
            a = he_to[2 * e + 1]
            b = he_to[2 * e]
            if mark[a] == pass_mark or mark[b] == pass_mark:
                continue
            mark[a] = pass_mark
            mark[b] = pass_mark
            taken[e] = True
            chosen[n_chosen] = e
            n_chosen += 1
        stats[S_PASSES] += 1
        stats[S_POPPED] += n_chosen
        if 2 * n_chosen < counts[LIVE_FACES] - target:  # not the last pass: in memory order (live is)
            n_chosen = 0
            for i in range(n_live):
                e = live[i]
                if taken[e]:
                    taken[e] = False
                    chosen[n_chosen] = e
                    n_chosen += 1
        else:
            for i in range(n_chosen):
                taken[chosen[i]] = False
        # 4. apply, with the greedy engine's guards on the mesh as it is now
        for i in range(n_chosen):
            if counts[LIVE_FACES] <= target or counts[LIVE_VERTICES] <= target_vertices:
                break
            e = chosen[i]
            if edge_deleted[e]:  # cannot happen (no chosen edge has an end another one removes); be safe
                continue
            c = cur[e]
            h = as_int64(best_h[e])
            cur[e] = np.inf  # out of the candidates until a collapse next to it re-costs it
            if not is_collapse_ok(state, h):
                stats[S_REFUSED_TOPOLOGY] += 1
                continue
            v0 = he_to[h ^ 1]
            v1 = he_to[h]
            if has_seam and seam[v1] and joins_seam_vertices(he_to, he_next, vertex_he, seam, state.stamp,
                                                             counts[STAMP], v0, v1):
                stats[S_REFUSED_TOPOLOGY] += 1
                continue
            p[0], p[1], p[2] = place[e, 0], place[e, 1], place[e, 2]
            if collapse_flips_triangle_normals(state, h, p, min_cos):
                stats[S_REFUSED_NORMAL] += 1
                continue
            t = edge_parameter(points, v0, v1, p) if carry_data else 1.0
            if collapse(state, h) < 0:  # cannot happen after is_collapse_ok; be safe
                stats[S_REFUSED_TOPOLOGY] += 1
                continue
            if carry_data:  # v1 takes the data at p: weight t of its own, 1 − t of v0's (labels: the nearer end's)
                interpolate_vertex_data(state, v1, v1, t, v0, 1.0 - t, -1, 0.0)
            points[v1, 0], points[v1, 1], points[v1, 2] = p[0], p[1], p[2]
            for j in range(10):
                quadrics[v1, j] += quadrics[v0, j]
            stats[S_COLLAPSES] += 1
            if c > max_cost_done[0]:
                max_cost_done[0] = c
            # The edges around the kept vertex are re-costed at the start of the next pass.
            g0 = vertex_he[v1]
            g = g0
            while True:
                d = g >> 1
                if not dirty[d]:
                    dirty[d] = True
                    dirty_list[n_dirty] = d
                    n_dirty += 1
                g = he_next[g ^ 1]
                if g == g0:
                    break
    stats[S_STATUS] = status


@_single
def _any_finite(cur: NDArray[np.float64], live: NDArray[np.int32], n_live: int) -> bool:
    for i in range(n_live):
        if cur[live[i]] < np.inf:
            return True
    return False


def decimate_in_passes(em: EditableMesh, fparams: NDArray[np.float64], iparams: NDArray[np.int64], *,
                       seam: NDArray[np.bool_] | None) -> tuple[NDArray[np.int64], float]:
    """Run :func:`run_passes` on ``em`` (changed in place); returns (stats, the largest cost applied)."""
    state = em.state
    cap_v, cap_e = len(state.vertex_he), len(state.edge_deleted)
    iparams = iparams.copy()
    iparams[I_QUADRICS_GIVEN] = 0
    stats = np.zeros(N_PASS_STATS, np.int64)
    worst = np.zeros(1)
    flags = np.zeros(0, np.bool_)
    if seam is not None:
        flags = np.zeros(cap_v, np.bool_)
        flags[:len(seam)] = seam
    run_passes(state, fparams, iparams, np.zeros((cap_v, 10)), np.zeros(10), np.zeros((cap_e, 3)),
               np.zeros(cap_e, np.int32), np.full(cap_e, np.inf), stats, flags, worst)
    return stats, float(worst[0])
