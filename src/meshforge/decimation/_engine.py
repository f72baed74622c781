"""The greedy collapse engine: one numba loop over the editable state with an indexed heap.

Every live edge has one candidate collapse (its cost ``cur[e]``, direction ``best_h[e]`` and
placement ``place[e]``) and at most one entry in an indexed 4-ary min-heap (``_heap``).

The loop: look at the cheapest entry; stop if the face or vertex target is reached, the heap is
empty, or the cost exceeds the error bound; pop it and check the collapse (``is_collapse_ok``:
link condition, boundary rules and locks; the maximum valence; no face turning by more than
the maximum angle nor becoming degenerate — ``collapse_flips_normals``' test, specialised to
triangles; the optional minimum angle / maximum aspect ratio); collapse, write the placement,
merge the vertex data (quadrics or 1-ring sums), drop the edges the collapse deleted from the
heap, and re-cost the edges around the kept vertex (and, for Melax's cost, which depends on
face normals, the edges around its neighbours), moving each entry from where it is.  A refused
candidate leaves the heap until a collapse next to it re-costs it.
"""

from __future__ import annotations

import numpy as np

from .._numba import kernel
from ..editing import (
    DEGENERATE_AREA,
    EDGE_SLOTS,
    FACE_SLOTS,
    LIVE_FACES,
    LIVE_VERTICES,
    VERTEX_SLOTS,
    collapse,
    collapse_quality,
    is_collapse_ok,
    vertex_quality,
)
from ._costs import COST_MELAX, COST_QEM, COST_RING, add_plane, edge_cost, face_cross
from ._heap import entry_of, heap_build, heap_pop, heap_remove, heap_set, item_of

_inner = kernel(inner=True, refcount=False)
# Entry kernels (``meshforge precompile``'s tour reaches each of them).
_entry = kernel

# Stop reasons.
STOP_TARGET = 0
STOP_MAX_ERROR = 1
STOP_EXHAUSTED = 2
STOP_CHUNK = 3
STOP_RECORD_FULL = 4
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
N_INT_PARAMS = 6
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
def _recost(cost_code, e, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge, quadrics, ring,
            merged, place, best_h, cur, heap, pos, size, f32, u32):
    """Re-cost edge e and move (or insert, or remove) its heap entry; returns the new heap size."""
    c = edge_cost(cost_code, e, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge, quadrics, ring,
                  merged, place, best_h)
    if not c < np.inf:
        cur[e] = np.inf
        return heap_remove(heap, pos, size, e)
    cur[e] = c
    return heap_set(heap, pos, size, entry_of(c, e, f32, u32))


# ---------------------------------------------------------------------- set-up
@_entry
def init_engine(state, fparams, iparams, quadrics, ring, place, best_h, cur, heap, pos, f32, u32, stats):
    """Vertex data (quadrics or 1-ring sums), every edge's first cost, and the heap."""
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    cost_code = iparams[I_COST]
    n_v = state.counts[VERTEX_SLOTS]
    n_e = state.counts[EDGE_SLOTS]
    n_f = state.counts[FACE_SLOTS]
    if cost_code == COST_QEM:
        area_weighted = iparams[I_AREA_WEIGHTED] != 0
        for f in range(n_f):
            if state.face_deleted[f]:
                continue
            g = state.face_he[f]
            a, b, c = he_to[g ^ 1], he_to[g], he_to[he_next[g]]
            nx, ny, nz = face_cross(he_to, he_next, points, g)
            length = np.sqrt(nx * nx + ny * ny + nz * nz)
            if not length > 0.0:
                continue
            w = 0.5 * length if area_weighted else 1.0
            nx, ny, nz = nx / length, ny / length, nz / length
            d = -(nx * points[a, 0] + ny * points[a, 1] + nz * points[a, 2])
            add_plane(quadrics, a, nx, ny, nz, d, w)
            add_plane(quadrics, b, nx, ny, nz, d, w)
            add_plane(quadrics, c, nx, ny, nz, d, w)
        if iparams[I_BOUNDARY_QUADRICS] != 0:
            weight = fparams[P_BOUNDARY_WEIGHT]
            for h in range(2 * n_e):
                if state.edge_deleted[h >> 1] or he_face[h] >= 0:
                    continue
                g = h ^ 1  # the interior side, from b to a
                a = he_to[h ^ 1]
                b = he_to[h]
                c = he_to[he_next[g]]
                ex, ey, ez = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
                vx, vy, vz = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
                fx, fy, fz = ey * vz - ez * vy, ez * vx - ex * vz, ex * vy - ey * vx  # face normal (any sign)
                nx, ny, nz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx  # ⟂ edge and face normal
                length = np.sqrt(nx * nx + ny * ny + nz * nz)
                if not length > 0.0:
                    continue
                nx, ny, nz = nx / length, ny / length, nz / length
                d = -(nx * points[a, 0] + ny * points[a, 1] + nz * points[a, 2])
                w = weight
                if area_weighted:
                    w *= ex * ex + ey * ey + ez * ez
                add_plane(quadrics, a, nx, ny, nz, d, w)
                add_plane(quadrics, b, nx, ny, nz, d, w)
    elif cost_code == COST_RING:
        for v in range(n_v):
            g0 = vertex_he[v]
            if state.vertex_deleted[v] or g0 < 0:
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
    merged = np.zeros(10)
    size = 0
    for e in range(n_e):
        if state.edge_deleted[e]:
            continue
        c = edge_cost(cost_code, e, he_to, he_next, he_face, vertex_he, points, state.locked_vertex, state.locked_edge,
                      quadrics, ring, merged, place, best_h)
        if c < np.inf:
            cur[e] = c
            heap[size] = entry_of(c, e, f32, u32)
            size += 1
        else:
            cur[e] = np.inf
    heap_build(heap, pos, size)
    stats[S_HEAP_SIZE] = size


# ---------------------------------------------------------------------- the loop
@_inner
def _ring_folds(he_to, he_next, he_face, vertex_he, points, centre, skip_a, skip_b, px, py, pz, min_cos):
    """A triangle around ``centre`` (other than faces skip_a, skip_b) turns by more than acos(min_cos)
    or becomes degenerate when ``centre`` moves to p — the test of ``collapse_flips_normals`` for
    triangle meshes, reading only (to, next) of each spoke (the engine's hot path)."""
    cx, cy, cz = points[centre, 0], points[centre, 1], points[centre, 2]
    g0 = vertex_he[centre]
    g = g0
    while True:
        f = he_face[g]
        if f >= 0 and f != skip_a and f != skip_b:
            b = he_to[g]
            c = he_to[he_next[g]]
            bx, by, bz = points[b, 0], points[b, 1], points[b, 2]
            qx, qy, qz = points[c, 0], points[c, 1], points[c, 2]
            ex, ey, ez = qx - bx, qy - by, qz - bz  # the side opposite the centre
            ux, uy, uz = bx - cx, by - cy, bz - cz
            nx, ny, nz = uy * ez - uz * ey, uz * ex - ux * ez, ux * ey - uy * ex
            ux, uy, uz = bx - px, by - py, bz - pz
            mx, my, mz = uy * ez - uz * ey, uz * ex - ux * ez, ux * ey - uy * ex
            before = np.sqrt(nx * nx + ny * ny + nz * nz)
            if before > 0.0:
                after = np.sqrt(mx * mx + my * my + mz * mz)
                vx, vy, vz = qx - px, qy - py, qz - pz
                longest = max(ex * ex + ey * ey + ez * ez, max(ux * ux + uy * uy + uz * uz, vx * vx + vy * vy + vz * vz))
                if after <= DEGENERATE_AREA * longest:
                    return True
                if nx * mx + ny * my + nz * mz < min_cos * before * after:
                    return True
        g = he_next[g ^ 1]
        if g == g0:
            break
    return False


@_inner
def _valence(he_next, vertex_he, v):
    n = 0
    g0 = vertex_he[v]
    g = g0
    while True:
        n += 1
        g = he_next[g ^ 1]
        if g == g0:
            break
    return n


@_entry
def run_engine(state, fparams, iparams, quadrics, ring, place, best_h, cur, heap, pos, f32, u32, stats, max_cost_done,
               chunk, rec_int, rec_float, rec_off, rec_faces, rec_count):
    """Collapse until the target, the error bound, an empty heap, or ``chunk`` collapses (then STOP_CHUNK)."""
    he_to, he_next, he_prev, he_face, vertex_he, points = state.he_to, state.he_next, state.he_prev, state.he_face, \
        state.vertex_he, state.points
    edge_deleted, counts = state.edge_deleted, state.counts
    locked_vertex, locked_edge = state.locked_vertex, state.locked_edge
    vertex_data, data_nearest = state.vertex_data, state.vertex_data_nearest
    cost_code = iparams[I_COST]
    target = iparams[I_TARGET_FACES]
    target_vertices = iparams[I_TARGET_VERTICES]
    max_valence = iparams[I_MAX_VALENCE]
    min_cos = fparams[P_MIN_COS]
    max_cost = fparams[P_MAX_COST]
    min_angle = fparams[P_MIN_ANGLE]
    max_aspect = fparams[P_MAX_ASPECT]
    check_quality = min_angle > 0.0 or max_aspect < np.inf
    merged = np.zeros(10)
    p = np.zeros(3)
    size = stats[S_HEAP_SIZE]
    done = 0
    status = STOP_EXHAUSTED
    recording = len(rec_int) > 0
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
        c = cur[e]
        stats[S_POPPED] += 1
        if c > max_cost:
            status = STOP_MAX_ERROR  # left in the heap: a later call with a larger bound resumes
            break
        size = heap_pop(heap, pos, size)
        cur[e] = np.inf  # no entry until a collapse next to it re-costs it
        h = best_h[e]
        if not is_collapse_ok(state, h):
            stats[S_REFUSED_TOPOLOGY] += 1
            continue
        v0 = he_to[h ^ 1]
        v1 = he_to[h]
        fh = he_face[h]
        fo = he_face[h ^ 1]
        if max_valence > 0:
            sides = (1 if fh >= 0 else 0) + (1 if fo >= 0 else 0)
            if _valence(he_next, vertex_he, v0) + _valence(he_next, vertex_he, v1) - 2 - sides > max_valence:
                stats[S_REFUSED_VALENCE] += 1
                continue
        p[0], p[1], p[2] = place[e, 0], place[e, 1], place[e, 2]
        if (_ring_folds(he_to, he_next, he_face, vertex_he, points, v0, fh, fo, p[0], p[1], p[2], min_cos)
                or _ring_folds(he_to, he_next, he_face, vertex_he, points, v1, fh, fo, p[0], p[1], p[2], min_cos)):
            stats[S_REFUSED_NORMAL] += 1
            continue
        if check_quality:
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
        t = _edge_parameter(points, v0, v1, p) if vertex_data.shape[1] > 0 else 1.0
        # The edges the collapse deletes besides e: the v0 side of each triangle beside h.
        side_h = he_prev[h] >> 1 if fh >= 0 else -1
        side_o = he_next[h ^ 1] >> 1 if fo >= 0 else -1
        if collapse(state, h) < 0:  # cannot happen after is_collapse_ok; be safe
            stats[S_REFUSED_TOPOLOGY] += 1
            continue
        for side in (side_h, side_o):
            if side >= 0 and edge_deleted[side]:
                cur[side] = np.inf
                size = heap_remove(heap, pos, size, side)
        _carry_vertex_data(vertex_data, data_nearest, v0, v1, t)
        points[v1, 0], points[v1, 1], points[v1, 2] = p[0], p[1], p[2]
        if cost_code == COST_QEM:
            for k in range(10):
                quadrics[v1, k] += quadrics[v0, k]
        elif cost_code == COST_RING:
            for k in range(5):
                ring[v1, k] += ring[v0, k]
        done += 1
        stats[S_COLLAPSES] += 1
        max_cost_done[0] = max(max_cost_done[0], c)
        # Re-cost the edges around the kept vertex (and around its neighbours for Melax).
        g0 = vertex_he[v1]
        g = g0
        while True:
            size = _recost(cost_code, g >> 1, he_to, he_next, he_face, vertex_he, points, locked_vertex, locked_edge,
                           quadrics, ring, merged, place, best_h, cur, heap, pos, size, f32, u32)
            if cost_code == COST_MELAX:
                k0 = vertex_he[he_to[g]]
                k = k0
                while True:
                    if he_to[k] != v1:
                        size = _recost(cost_code, k >> 1, he_to, he_next, he_face, vertex_he, points, locked_vertex,
                                       locked_edge, quadrics, ring, merged, place, best_h, cur, heap, pos, size, f32,
                                       u32)
                    k = he_next[k ^ 1]
                    if k == k0:
                        break
            g = he_next[g ^ 1]
            if g == g0:
                break
    stats[S_HEAP_SIZE] = size
    stats[S_STATUS] = status


@_inner
def _edge_parameter(points, v0, v1, p):
    """t in [0, 1] of the projection of p onto the segment v0 → v1 (1 for a zero-length edge)."""
    dx, dy, dz = points[v1, 0] - points[v0, 0], points[v1, 1] - points[v0, 1], points[v1, 2] - points[v0, 2]
    length2 = dx * dx + dy * dy + dz * dz
    if not length2 > 0.0:
        return 1.0
    t = ((p[0] - points[v0, 0]) * dx + (p[1] - points[v0, 1]) * dy + (p[2] - points[v0, 2]) * dz) / length2
    return min(1.0, max(0.0, t))


@_inner
def _carry_vertex_data(vertex_data, data_nearest, v0, v1, t):
    """v1's attributes after v0 → v1 at parameter t: interpolated, or (labels) from the nearer end."""
    for k in range(vertex_data.shape[1]):
        if data_nearest[k]:
            if t < 0.5:
                vertex_data[v1, k] = vertex_data[v0, k]
        else:
            vertex_data[v1, k] = (1.0 - t) * vertex_data[v0, k] + t * vertex_data[v1, k]


@_inner
def _record(he_next, he_face, vertex_he, points, h, v0, v1, p, rec_int, rec_float, rec_off, rec_faces, rec_count):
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
