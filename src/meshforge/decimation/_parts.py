"""Decimation of large meshes in parts: cache-sized pieces in parallel threads, then one global pass.

The greedy engine is bound by memory latency on large meshes: consecutive collapses are far
apart on the surface, so almost every half-edge, position and quadric it touches is a cache
miss (measured: 7.3 µs per collapse on a 1M-face mesh, 2 µs on a 60k-face one).  So a large
mesh is cut into parts of about ``PART_FACES`` faces along a Morton (Z-order) curve of the face
centroids; each part is decimated on its own, by the same engine, with the vertices on its
seams locked, to ``PART_SLACK`` times its share of the target; the parts run in threads (the
kernels release the GIL).  The parts are then glued back together at their seams (locked,
hence unmoved) and the engine runs once more on the whole, now a few times smaller, mesh to the
exact target, so the seams and the distribution of faces between parts are decided by the
global greedy order.

The quadrics are exact throughout: every vertex's quadric (face planes and boundary planes of
the whole input) is given to one of its copies only, so the sum over the copies after the
parts is the quadric the one-piece engine would have (the parts' collapses add to it as usual).
A vertex whose faces in a part form several fans (the Z-order cut can pinch a part at a vertex)
gets one copy per fan, so every part is a manifold.

The approach is that of MeshLib's ``decimateMesh`` with ``subdivideParts`` (parts decimated in
parallel with locked borders, then the borders); the exact quadric split is ours.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np

from .._numba import kernel
from ..editing import EditableMesh
from ..mesh import Mesh, _counting_sort
from ._costs import vertex_quadrics
from ._engine import (
    I_AREA_WEIGHTED,
    I_BOUNDARY_QUADRICS,
    I_TARGET_FACES,
    N_STATS,
    P_BOUNDARY_WEIGHT,
    P_MAX_COST,
    S_COLLAPSES,
    S_POPPED,
    S_REFUSED_NORMAL,
    S_REFUSED_QUALITY,
    S_REFUSED_TOPOLOGY,
    S_REFUSED_VALENCE,
    S_STATUS,
    STOP_MAX_ERROR,
    Engine,
)

PARTS_MIN_FACES = 200_000
"""Meshes with fewer faces are decimated in one piece (unless ``parts`` is given)."""
PART_FACES = 50_000
"""Faces per part: the engine's working set of a part then stays in the caches."""
PART_SLACK = 1.5
"""The parts stop once all of them together have at most this many times the target's faces;
the global pass does the rest."""
LEVEL_STEP = 2.0
"""The parts advance in lock-step through cost bounds growing by this factor."""

_COUNTED = (S_COLLAPSES, S_POPPED, S_REFUSED_TOPOLOGY, S_REFUSED_NORMAL, S_REFUSED_QUALITY, S_REFUSED_VALENCE)


def parts_for(mesh: Mesh, *, cost: str, parts, record: bool, feature_angle, target_vertices, attributes=False) -> int:
    """How many parts ``decimate`` uses: ``parts`` if given, else 1 below ``PARTS_MIN_FACES`` faces."""
    eligible = cost == "qem" and not record and feature_angle is None and target_vertices is None and not attributes
    if parts is not None:
        parts = int(parts)
        if parts < 1:
            raise ValueError(f"parts must be >= 1, got {parts}")
        if parts > 1 and not eligible:
            raise ValueError("parts > 1 needs cost='qem' and no record, feature_angle, target_vertices or attributes")
        return min(parts, max(mesh.n_faces, 1))
    if not eligible or mesh.n_faces < PARTS_MIN_FACES:
        return 1
    return math.ceil(mesh.n_faces / PART_FACES)


def decimate_in_parts(mesh: Mesh, fparams, iparams, *, n_parts: int, keep_boundary: bool, locked, threads, progress):
    """Decimate ``mesh`` in ``n_parts`` parts, then globally (see the module docstring).

    ``locked``: None or a flag per vertex of ``mesh``: cut copies of one input vertex, never
    moved or removed, and never joined by a new edge (see ``run_engine``'s ``seam``).  Returns (Mesh,
    stats, max cost, source): ``source[j]`` is the vertex of ``mesh`` that output vertex j is
    (moved, with the vertices collapsed into it).
    """
    he = mesh.halfedges  # raises NonManifoldError (with the `meshforge repair` hint)
    points = mesh.vertices
    n_faces = mesh.n_faces
    quadrics = np.zeros((mesh.n_vertices, 10))
    global_quadrics(he.he_to_vertex, he.he_next, he.he_face, he.face_he, points, iparams[I_AREA_WEIGHTED] != 0,
                    iparams[I_BOUNDARY_QUADRICS] != 0, fparams[P_BOUNDARY_WEIGHT], quadrics)
    part_of_face = _morton_parts(points, mesh.faces, n_parts)
    fan_of_he, fan_vertex, fan_part, first_fan = _fans(he.he_to_vertex, he.he_next, he.he_face, he.vertex_he,
                                                       part_of_face, n_parts)
    copies = np.bincount(fan_vertex, minlength=mesh.n_vertices)
    fan_seam = copies[fan_vertex] > 1
    fan_order, fan_starts = _group(fan_part, n_parts)
    face_order, face_starts = _group(part_of_face, n_parts)
    local = np.empty(len(fan_vertex), np.int32)
    local[fan_order] = np.arange(len(fan_order)) - np.repeat(fan_starts[:-1], np.diff(fan_starts))
    corners = np.stack([he.face_he, he.he_next[he.face_he], he.he_next[he.he_next[he.face_he]]], axis=1)
    local_faces = local[fan_of_he[corners]]

    def start_part(p):
        fans = fan_order[fan_starts[p]:fan_starts[p + 1]]
        faces = face_order[face_starts[p]:face_starts[p + 1]]
        vertices = fan_vertex[fans]
        part = Mesh(points[vertices], local_faces[faces],
                    vertex_attributes={k: v[vertices] for k, v in mesh.vertex_attributes.items()},
                    face_attributes={k: v[faces] for k, v in mesh.face_attributes.items()})
        em = EditableMesh.from_mesh(part)
        if keep_boundary:
            em.lock_boundary()
        seam = fan_seam[fans] if locked is None else fan_seam[fans] | locked[vertices]
        em.locked_vertex[seam] = True
        engine = Engine(em, fparams, iparams, quadrics=quadrics[vertices] * first_fan[fans, None], seam=seam)
        floor = math.ceil(target * len(faces) / max(n_faces, 1))  # its share: the parts never undershoot the target
        return engine, fans, floor

    target = int(iparams[I_TARGET_FACES])
    bound = float(fparams[P_MAX_COST])
    # The locked seams keep their full resolution through the parts (about two faces per seam
    # vertex more than the global pass will leave): they do not count against the target.
    enough = PART_SLACK * target + 2 * int(np.count_nonzero(copies > 1))
    workers = max(1, min(int(threads) if threads else (os.cpu_count() or 1), n_parts))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        started = list(pool.map(start_part, range(n_parts)))
        tau = min(bound, _first_level([engine for engine, _, _ in started]))
        while True:
            statuses = list(pool.map(partial(_run_part, tau), started))
            faces_now = sum(engine.em.n_faces for engine, _, _ in started)
            if progress is not None:
                progress(faces_now)
            if faces_now <= enough or tau >= bound or all(x != STOP_MAX_ERROR for x in statuses):
                break
            tau = min(bound, LEVEL_STEP * tau)
        done = list(pool.map(_finish_part, started))
    merged, merged_quadrics, merged_source = _glue(mesh, done, fan_vertex, fan_seam)
    em = EditableMesh.from_mesh(merged)
    if keep_boundary:
        em.lock_boundary()
    seam = None
    if locked is not None:
        seam = locked[merged_source]
        em.locked_vertex[seam] = True
    final = Engine(em, fparams, iparams, quadrics=merged_quadrics, seam=seam)
    final.run(progress=progress)
    out, vertex_map, _ = em.compact()
    engines = [engine for engine, _, _ in started] + [final]
    total = np.zeros(N_STATS, np.int64)
    counted = list(_COUNTED)
    for engine in engines:
        total[counted] += engine.stats[counted]
    total[S_STATUS] = final.stats[S_STATUS]
    return out, total, max(engine.max_cost for engine in engines), merged_source[surviving_slots(vertex_map)]


def _run_part(tau, started) -> int:
    engine, _, floor = started
    return engine.run(max_cost=tau, target_faces=floor)


def _first_level(engines) -> float:
    """The first cost bound of the parts: the median of (a sample of) the first edge costs."""
    sample = np.concatenate([engine.cost[::16] for engine in engines])
    sample = sample[np.isfinite(sample)]
    return float(np.median(sample)) if len(sample) else np.inf


def _finish_part(started):
    """A part's mesh, and per vertex its quadric and fan."""
    engine, fans, _ = started
    out, vertex_map, _ = engine.em.compact()
    kept = surviving_slots(vertex_map)
    return out, engine.quadrics[kept], fans[kept]


def surviving_slots(vertex_map):
    """The inverse of a compaction's old → new vertex map (−1: deleted): the old slot of each new vertex."""
    kept = np.flatnonzero(vertex_map >= 0)
    return kept[np.argsort(vertex_map[kept])]


def _glue(mesh: Mesh, done, fan_vertex, fan_seam):
    """One mesh from the decimated parts (the copies of each seam vertex become one vertex again),
    its vertices' quadrics, and the input vertex each of them is."""
    fans = np.concatenate([part_fans for _, _, part_fans in done])
    # a seam copy's key is its input vertex; every other vertex gets a key of its own
    keys = np.where(fan_seam[fans], fan_vertex[fans], mesh.n_vertices + np.arange(len(fans)))
    offsets = np.cumsum([0] + [out.n_vertices for out, *_ in done])
    _, first, merged_of = np.unique(keys, return_index=True, return_inverse=True)
    stacked = np.concatenate([out.vertices for out, *_ in done])
    q = np.concatenate([part_q for _, part_q, *_ in done])
    quadrics = np.zeros((len(first), 10))
    np.add.at(quadrics, merged_of, q)
    faces = np.concatenate([merged_of[out.faces + offsets[i]] for i, (out, *_) in enumerate(done)])
    vertex_attributes = {k: np.concatenate([out.vertex_attributes[k] for out, *_ in done])[first]
                         for k in mesh.vertex_attributes}
    face_attributes = {k: np.concatenate([out.face_attributes[k] for out, *_ in done]) for k in mesh.face_attributes}
    merged = Mesh(stacked[first], faces, vertex_attributes=vertex_attributes, face_attributes=face_attributes)
    return merged, quadrics, fan_vertex[fans[first]]


def _group(labels, n_groups):
    """(order, starts): the indices sorted by label (stable, a counting sort), and where each label's run starts."""
    starts = np.zeros(n_groups + 1, np.int64)
    starts[1:] = np.cumsum(np.bincount(labels, minlength=n_groups))
    return _counting_sort(labels, starts), starts


# ---------------------------------------------------------------------- kernels
@kernel
def global_quadrics(he_to, he_next, he_face, face_he, points, area_weighted, boundary_planes, boundary_weight,
                    quadrics):
    """The vertex quadrics of a whole (immutable) half-edge mesh, as the engine computes them."""
    none_deleted_f = np.zeros(len(face_he), np.bool_)
    none_deleted_e = np.zeros(len(he_to) // 2, np.bool_)
    vertex_quadrics(he_to, he_next, he_face, face_he, none_deleted_f, none_deleted_e, points, len(face_he),
                    len(he_to) // 2, area_weighted, boundary_planes, boundary_weight, quadrics)


@kernel
def _morton_parts(points, faces, n_parts):
    """Part of each face: ``n_parts`` runs of about equal length along the Z-order curve of the
    centroids (a counting sort on the codes' top 16 bits: O(F))."""
    codes = _morton_codes(points, faces)
    n = len(faces)
    counts = np.zeros((1 << 16) + 1, np.int64)
    for f in range(n):
        counts[(codes[f] >> np.uint64(14)) + np.uint64(1)] += 1
    for b in range(1 << 16):
        counts[b + 1] += counts[b]
    part = np.empty(n, np.int32)
    for f in range(n):
        part[f] = counts[codes[f] >> np.uint64(14)] * n_parts // max(n, 1)
    return part


@kernel(inner=True)
def _morton_codes(points, faces):
    """30-bit Z-order codes of the face centroids in the bounding box (10 bits per axis)."""
    n = len(faces)
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for v in range(len(points)):
        for k in range(3):
            lo[k] = min(lo[k], points[v, k])
            hi[k] = max(hi[k], points[v, k])
    extent = max(hi[0] - lo[0], max(hi[1] - lo[1], hi[2] - lo[2]))
    scale = 1023.0 / extent if extent > 0.0 else 0.0
    codes = np.zeros(n, np.uint64)
    for f in range(n):
        code = np.uint64(0)
        for k in range(3):
            c = (points[faces[f, 0], k] + points[faces[f, 1], k] + points[faces[f, 2], k]) / 3.0
            q = np.uint64(min(1023.0, max(0.0, (c - lo[k]) * scale)))
            for bit in range(10):
                code |= ((q >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + k)
        codes[f] = code
    return codes


@kernel
def _fans(he_to, he_next, he_face, vertex_he, part_of_face, n_parts):
    """Cut each vertex's ring of faces into fans: maximal runs of consecutive faces of one part.

    Returns ``fan_of_he`` (the fan of the corner of he_face[g] at the tail of each half-edge g;
    −1 on the boundary), and per fan its vertex, its part and whether it is its vertex's first
    fan (the copy that carries the vertex's quadric).
    """
    n_h = len(he_to)
    fan_of_he = np.full(n_h, -1, np.int32)
    fan_vertex = np.empty(n_h, np.int32)
    fan_part = np.empty(n_h, np.int32)
    first = np.zeros(n_h, np.bool_)
    ring = np.empty(max(n_h, 1), np.int64)
    n_fans = 0
    for v in range(len(vertex_he)):
        g0 = vertex_he[v]
        if g0 < 0:
            continue
        k = 0
        g = g0
        while True:
            ring[k] = g
            k += 1
            g = he_next[g ^ 1]
            if g == g0:
                break
        # Start after a cut: the boundary gap (vertex_he is the boundary half-edge) or a part change.
        start = 0
        for i in range(k):
            f_prev = he_face[ring[(i + k - 1) % k]]
            f = he_face[ring[i]]
            if f >= 0 and (f_prev < 0 or part_of_face[f_prev] != part_of_face[f]):
                start = i
                break
        is_first = True
        previous = -1
        for j in range(k):
            g = ring[(start + j) % k]
            f = he_face[g]
            if f < 0:
                previous = -1
                continue
            if previous < 0 or part_of_face[f] != previous:
                fan_vertex[n_fans] = v
                fan_part[n_fans] = part_of_face[f]
                first[n_fans] = is_first
                is_first = False
                n_fans += 1
                previous = part_of_face[f]
            fan_of_he[g] = n_fans - 1
    return fan_of_he, fan_vertex[:n_fans].copy(), fan_part[:n_fans].copy(), first[:n_fans].copy()
