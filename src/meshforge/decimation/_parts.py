"""Decimation of large meshes in parts: cache-sized leaves in parallel threads, glued level by level.

The greedy engine is bound by memory latency: consecutive collapses are far apart on the
surface, so on a large mesh almost every half-edge, position and quadric it touches is a cache
miss (measured per collapse: 7.3 µs on a 1M-face mesh, 2 µs on 60k faces, 1 µs on 8k faces).
So the mesh is cut into leaf parts of about ``PART_FACES`` faces, consecutive runs of the
Morton (Z-order) curve of the face centroids, whose editable states are cut straight from the
whole mesh's half-edges.  Every part is decimated by the same engine with the vertices on its
seams locked; the parts run in threads (the kernels release the GIL) and advance in lock-step
through growing cost bounds (secant steps on log faces against log bound, at least
``LEVEL_STEP`` and at most ``MAX_LEVEL_STEP`` times the last), so that no part gets ahead of the
others in cost: the order stays close to the global greedy order.  A level stops once its parts
have at most ``PART_SLACK`` times the target's faces plus those their seams keep; then
``GROUP_PARTS`` consecutive parts are glued into one part of the next level (their common seams
freed), straight from their editable states and with their candidate collapses carried over
(:func:`_glue`), and so on; the last level is the whole mesh, decimated to the exact target, so
the last collapses and the distribution of faces between the parts are decided by the global order.

The quadrics are exact throughout: every vertex's quadric (face planes and boundary planes of
the whole input) is given to one of its copies only, so the sum over the copies after gluing is
the quadric the one-piece engine would have (the parts' collapses add to it as usual).  A
vertex whose faces in a part form several fans (the Z-order cut can pinch a part at a vertex)
gets one copy per fan, so every part is a manifold; a level's fans are runs of the leaves'
fans, so every glued part is one too.

The approach is that of MeshLib's ``decimateMesh`` with ``subdivideParts`` (parts decimated in
parallel with locked borders, then the borders); the exact quadric split, the levels and the
lock-step cost bounds are ours.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor
from functools import partial

import numpy as np

from .._numba import kernel
from ..editing import EDGE_SLOTS, FACE_SLOTS, VERTEX_SLOTS, EditableMesh
from .._kernels import counting_sort, morton_codes
from ..mesh import Mesh
from ._costs import qem_place, vertex_quadrics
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
from ..errors import ParameterError

PARTS_MIN_FACES = 50_000
"""Meshes with fewer faces are decimated in one piece (unless ``parts`` is given)."""
PART_FACES = 8_000
"""Faces per leaf part: the engine's working set of a leaf then stays in a core's L2 cache."""
LEAF_SHARE = 200
"""A leaf part's share of the target is at least this many faces (fewer, larger leaves for small targets)."""
GROUP_PARTS = 8
"""Parts glued into one part of the next level up."""
PART_SLACK = 1.5
"""The parts of a level stop once all of them together have at most this many times the
target's faces (plus the faces kept by the level's locked seams); the next level does the rest."""
LEVEL_STEP = 2.0
"""The parts advance in lock-step through cost bounds growing by at least this factor …"""
MAX_LEVEL_STEP = 64.0
"""… and at most this one."""
FACES_SLOPE = 0.25
"""The slope of log faces against log cost bound assumed for a level's first step, before two
bounds have measured it: 0.23–0.28 on igea and its 1M-face subdivision from 10 % down to 1 %
(a smooth surface decimated evenly would give 1/3: QEM cost ∝ h⁶, faces ∝ h⁻²).  A steeper
true slope makes the first step overshoot the level's goal a little, which the levels above absorb."""

_COUNTED = (S_COLLAPSES, S_POPPED, S_REFUSED_TOPOLOGY, S_REFUSED_NORMAL, S_REFUSED_QUALITY, S_REFUSED_VALENCE)


def parts_for(mesh: Mesh, *, cost: str, parts, record: bool, feature_angle, target_vertices, target=0,
              attributes=False) -> int:
    """How many (leaf) parts ``decimate`` uses: ``parts`` if given, else 1 below ``PARTS_MIN_FACES``
    faces, else one per ``PART_FACES`` faces but at most one per ``LEAF_SHARE`` faces of a face
    ``target`` (> 0): a leaf whose share of the target is small is mostly seam, and decimating
    around locked seams that far costs quality (skull to 1 %: 13 leaves, RMS +14 %)."""
    eligible = cost == "qem" and not record and feature_angle is None and target_vertices is None and not attributes
    if parts is not None:
        parts = int(parts)
        if parts < 1:
            raise ParameterError(f"parts must be >= 1, got {parts}")
        if parts > 1 and not eligible:
            raise ParameterError("parts > 1 needs cost='qem' and no record, feature_angle, target_vertices or attributes")
        return min(parts, max(mesh.n_faces, 1))
    if not eligible or mesh.n_faces < PARTS_MIN_FACES:
        return 1
    leaves = math.ceil(mesh.n_faces / PART_FACES)
    return max(1, min(leaves, target // LEAF_SHARE)) if target > 0 else leaves


def level_sizes(n_parts: int) -> list[int]:
    """Leaf parts per part at each level: 1, GROUP_PARTS, GROUP_PARTS², … while a level has
    several parts, then ``n_parts`` (the whole mesh: the global pass)."""
    sizes = [1]
    while sizes[-1] * GROUP_PARTS < n_parts:
        sizes.append(sizes[-1] * GROUP_PARTS)
    return sizes + [n_parts] if n_parts > 1 else sizes


def decimate_in_parts(mesh: Mesh, fparams, iparams, *, n_parts: int, keep_boundary: bool, locked, threads, progress):
    """Decimate ``mesh`` in ``n_parts`` leaf parts, level by level up to the whole (see the module docstring).

    ``locked``: None or a flag per vertex of ``mesh``: cut copies of one input vertex, never
    moved or removed, and never joined by a new edge (see ``run_engine``'s ``seam``).  Returns (Mesh,
    stats, max cost, source): ``source[j]`` is the vertex of ``mesh`` that output vertex j is
    (moved, with the vertices collapsed into it).
    """
    he = mesh.halfedges  # raises NonManifoldError (with the `meshforge repair` hint)
    target = int(iparams[I_TARGET_FACES])
    bound = float(fparams[P_MAX_COST])
    finished = []  # (stats, max cost) of each engine once its level is done (the engines themselves can go)
    workers = max(1, min(int(threads) if threads else (os.cpu_count() or 1), n_parts))
    with ThreadPoolExecutor(max_workers=workers) as pool:
        cut = _Cut(mesh, he, fparams, iparams, n_parts, keep_boundary, locked, pool)
        tau = min(bound, _first_level(he, cut.quadrics, mesh.vertices))
        started = list(pool.map(partial(cut.start_leaf, tau), range(n_parts)))
        level = 0
        while True:
            pieces = [piece for piece, _ in started]
            tau = _advance(pool, pieces, tau, bound, cut.enough(level, target), progress,
                           [status for _, status in started])
            finished += [(engine.stats, engine.max_cost) for engine, _, _ in pieces]
            below = level
            level = cut.next_level(level, target, sum(engine.em.n_faces for engine, _, _ in pieces))
            if level == len(cut.sizes) - 1:  # the global pass
                break
            step = cut.sizes[level] // cut.sizes[below]
            groups = [pieces[i:i + step] for i in range(0, len(pieces), step)]
            started = list(pool.map(partial(cut.start_group, level, tau), range(len(groups)), groups))
    em, fans, merged_quadrics, costs = cut.glued(level, pieces)  # the last level: the whole mesh, no seams
    final = cut.engine(level, em, fans, merged_quadrics, costs)
    final.run(progress=progress)
    out, vertex_map, _ = em.compact()
    finished.append((final.stats, final.max_cost))
    total = np.zeros(N_STATS, np.int64)
    counted = list(_COUNTED)
    for stats, _ in finished:
        total[counted] += stats[counted]
    total[S_STATUS] = final.stats[S_STATUS]
    return out, total, max(worst for _, worst in finished), cut.fan_vertex[fans[surviving_slots(vertex_map)]]


class _Cut:
    """The cut of a mesh into leaf parts (Z-order runs), its fans at every level, and the engines of the parts.

    A part's engine has its level's seam vertices (and the cut copies ``locked``) locked, the
    exact share of the quadrics, and its share of the target as a floor.  The vertex quadrics
    are computed in ``pool`` while the cut is made.
    """

    def __init__(self, mesh, he, fparams, iparams, n_parts, keep_boundary, locked, pool):
        self.mesh, self.he, self.fparams, self.iparams = mesh, he, fparams, iparams
        self.keep_boundary, self.locked, self.n_parts = keep_boundary, locked, n_parts
        points = mesh.vertices
        self.quadrics = np.zeros((mesh.n_vertices, 10))
        quadrics_done = pool.submit(global_quadrics, he.he_to_vertex, he.he_next, he.he_face, he.face_he, points,
                                    iparams[I_AREA_WEIGHTED] != 0, iparams[I_BOUNDARY_QUADRICS] != 0,
                                    fparams[P_BOUNDARY_WEIGHT], self.quadrics)
        self.part_of_face = _morton_parts(points, mesh.faces, n_parts)
        self.fan_of_he, self.fan_vertex, fan_part, self.first_fan, joined = _fans(
            he.he_to_vertex, he.he_next, he.he_face, he.vertex_he, self.part_of_face, n_parts)
        self.sizes = level_sizes(n_parts)
        self.labels, self.seam_of_fan, self.seam_vertices = _level_fans(self.fan_vertex, fan_part, joined,
                                                                        np.array(self.sizes, np.int64))
        self.fan_order, self.fan_starts, self.fan_local = _group(fan_part, n_parts)
        self.face_order, self.face_starts, self.face_local = _group(self.part_of_face, n_parts)
        self.he_local = np.empty(len(he.he_next), np.int32)  # the leaves' scratch: each writes its own faces' entries
        # The glue's scratch per level (its parts' labels are apart: each part writes its own entries).
        self._new_of_label = np.full((len(self.sizes), len(self.fan_vertex)), -1, np.int32)
        quadrics_done.result()

    def enough(self, level, target) -> float:
        """The parts of ``level`` stop at this many faces: PART_SLACK times the target, and the
        faces their locked seams keep (about two per seam vertex, which the next level frees)."""
        return PART_SLACK * target + 2 * int(self.seam_vertices[level])

    def next_level(self, level, target, faces) -> int:
        """The next level up whose parts have work to do with ``faces`` faces (the last, global one always has)."""
        last = len(self.sizes) - 1
        return next((k for k in range(level + 1, last) if self.enough(k, target) < faces), last)

    def start_leaf(self, tau, p):
        """The engine of leaf part p, its state cut straight from the whole mesh's half-edges, run to ``tau``."""
        he, mesh = self.he, self.mesh
        fans = self.fan_order[self.fan_starts[p]:self.fan_starts[p + 1]]
        faces = self.face_order[self.face_starts[p]:self.face_starts[p + 1]]
        vertices = self.fan_vertex[fans]
        arrays = _leaf_halfedges(he.he_next, he.he_prev, he.he_face, he.face_he, self.fan_of_he, self.fan_local,
                                 self.part_of_face, self.face_local, faces, p, len(fans), self.he_local)
        em = EditableMesh.from_halfedges(mesh.vertices[vertices], arrays,
                                         vertex_attributes={k: v[vertices] for k, v in mesh.vertex_attributes.items()},
                                         face_attributes={k: v[faces] for k, v in mesh.face_attributes.items()})
        return self._start(0, tau, em, fans, self.quadrics[vertices] * self.first_fan[fans, None], p)

    def start_group(self, level, tau, g, pieces):
        """The engine of part g of ``level`` (the finished ``pieces`` of the level below, glued), run to ``tau``."""
        em, fans, quadrics, costs = self.glued(level, pieces)
        return self._start(level, tau, em, fans, quadrics, g * self.sizes[level], costs)

    def glued(self, level, pieces):
        """(EditableMesh, leaf fan per vertex, quadrics, carried candidates) of the finished
        ``pieces`` glued into one part of ``level``: see :func:`_glue`."""
        return _glue([engine for engine, _, _ in pieces], [fans for _, fans, _ in pieces], self.labels[level],
                     self._new_of_label[level])

    def engine(self, level, em, fans, quadrics, costs=None) -> Engine:
        """The engine of a part of ``level``: the level's seam vertices and the cut copies locked."""
        if self.keep_boundary:
            em.lock_boundary()
        seam = self.seam_of_fan[level, fans]
        if self.locked is not None:
            seam = seam | self.locked[self.fan_vertex[fans]]
        em.locked_vertex[seam] = True
        return Engine(em, self.fparams, self.iparams, quadrics=quadrics, seam=seam, costs=costs)

    def _start(self, level, tau, em, fans, quadrics, first_leaf, costs=None):
        """((engine, fans, floor), the stop code of its first run, to ``tau`` while its arrays are in the cache)."""
        engine = self.engine(level, em, fans, quadrics, costs)
        starts = self.face_starts
        faces = starts[min(first_leaf + self.sizes[level], self.n_parts)] - starts[first_leaf]
        floor = math.ceil(int(self.iparams[I_TARGET_FACES]) * faces / max(self.mesh.n_faces, 1))
        piece = engine, fans, floor  # the floor, its share of the target: the parts never undershoot it
        return piece, _run_part(tau, piece)


def _advance(pool, pieces, tau, bound, enough, progress, statuses) -> float:
    """Run the parts through growing cost bounds until they have at most ``enough`` faces
    together, the bound is reached or no part can go on; returns the last bound.

    Each bound is the secant step on log faces against log bound aimed at ``enough`` (the slope
    measured by the last two bounds, ``FACES_SLOPE`` before there are two), kept between
    LEVEL_STEP and MAX_LEVEL_STEP times the last one: a part re-entered at a new bound starts
    with cold caches (0.3 ms per leaf), so the bounds are few and aimed.
    ``statuses``: the stop codes of the parts' runs to ``tau``, already done.
    """
    previous = None
    while True:
        if statuses is None:
            statuses = list(pool.map(partial(_run_part, tau), pieces))
        faces_now = sum(engine.em.n_faces for engine, _, _ in pieces)
        if progress is not None:
            progress(faces_now)
        if faces_now <= enough or tau >= bound or all(x != STOP_MAX_ERROR for x in statuses):
            return tau
        slope = FACES_SLOPE
        if previous is not None and 0.0 < previous[0] < tau and previous[1] > faces_now:
            slope = math.log(previous[1] / faces_now) / math.log(tau / previous[0])
        wanted = math.log(faces_now / max(enough, 1.0)) / slope  # log of the step
        step = math.exp(min(math.log(MAX_LEVEL_STEP), max(math.log(LEVEL_STEP), wanted)))
        previous = (tau, faces_now)
        # at least to the cheapest candidate left (a bound of 0 — a flat mesh — would never grow)
        tau = min(bound, max(step * tau, min(engine.next_cost for engine, _, _ in pieces)))
        statuses = None


def _run_part(tau, piece) -> int:
    engine, _, floor = piece
    return engine.run(max_cost=tau, target_faces=floor)


def _first_level(he, quadrics, points) -> float:
    """The first cost bound of the parts: the median QEM cost of every 64th edge of the whole mesh."""
    sample = _sample_costs(he.he_to_vertex, quadrics, points, 64)
    sample = sample[np.isfinite(sample)]
    return float(np.median(sample)) if len(sample) else np.inf


def surviving_slots(vertex_map):
    """The inverse of a compaction's old → new vertex map (−1: deleted): the old slot of each new vertex."""
    kept = np.flatnonzero(vertex_map >= 0)
    return kept[np.argsort(vertex_map[kept])]


def _glue(engines, fans, label_of_fan, new_of_label):
    """One editable part from finished parts: the vertices whose leaf fans have one label (the
    copies of a vertex in one fan of the level) become one vertex again, and the part-boundary
    edges of two parts between two such vertices one edge (:func:`_glued_halfedges`).

    Returns the EditableMesh, a leaf fan of each of its vertices, their quadrics (the sums over
    the copies), and the candidates to carry over (``Engine``'s ``costs``): every edge keeps its
    cost, placement and lazy flag, except that these are costed anew: the glued seam edges, the
    edges with an end of several copies (a merged seam vertex, whose quadric and lock change),
    and those out of the heap (refused, maybe by a seam rule that no longer holds).
    """
    states = [engine.em.state for engine in engines]
    slots = np.array([[st.counts[k] for k in (VERTEX_SLOTS, EDGE_SLOTS, FACE_SLOTS)] for st in states])
    starts = np.zeros((len(states) + 1, 3), np.int64)
    starts[1:] = np.cumsum(slots, axis=0)
    n_v, n_e, n_f = slots.T

    def side_by_side(arrays, counts):
        """The first counts[i] rows of arrays[i], one part after the other (slot numbers unchanged)."""
        return np.concatenate([x[:c] for x, c in zip(arrays, counts, strict=True)])

    def state_field(name, counts):
        return side_by_side([getattr(st, name) for st in states], counts)

    leaf_fans = side_by_side(fans, n_v)
    arrays, vertex_new, first_slot, copies, face_slot, edge_old, he_new = _glued_halfedges(
        starts, state_field("he_to", 2 * n_e), state_field("he_next", 2 * n_e), state_field("he_prev", 2 * n_e),
        state_field("he_face", 2 * n_e), state_field("face_he", n_f), state_field("vertex_deleted", n_v),
        state_field("edge_deleted", n_e), state_field("face_deleted", n_f), label_of_fan[leaf_fans], new_of_label)
    live = vertex_new >= 0
    quadrics = _sum_rows(side_by_side([e.quadrics for e in engines], n_v)[live], vertex_new[live], len(first_slot))
    attributes = [engine.em.attributes_of(slice(None), slice(None)) for engine in engines]
    vertex_attributes = {k: np.concatenate([a[k] for a, _ in attributes])[first_slot] for k in attributes[0][0]}
    face_attributes = {k: np.concatenate([a[k] for _, a in attributes])[face_slot] for k in attributes[0][1]}
    em = EditableMesh.from_halfedges(state_field("points", n_v)[first_slot], arrays,
                                     vertex_attributes=vertex_attributes, face_attributes=face_attributes)
    carried = edge_old >= 0
    old = np.where(carried, edge_old, 0)
    place, best_h, dirty = zip(*(engine.candidates for engine in engines), strict=True)
    best_h = side_by_side([b + 2 * o for b, o in zip(best_h, starts[:-1, 1], strict=True)], n_e)
    cost, ends = side_by_side([e.cost for e in engines], n_e)[old], arrays[0]
    recost = ~carried | ~np.isfinite(cost) | (copies[ends[0::2]] > 1) | (copies[ends[1::2]] > 1)
    costs = (cost, side_by_side([p[:, :3] for p in place], n_e)[old], he_new[best_h[old]],
             side_by_side(dirty, n_e)[old] & ~recost, recost)
    return em, leaf_fans[first_slot], quadrics, costs


@kernel
def _group(labels, n_groups):
    """(order, starts, rank): the indices sorted by label (a stable counting sort), where each
    label's run starts, and each index's position within its label's run."""
    starts = np.zeros(n_groups + 1, np.int64)
    for i in range(len(labels)):
        starts[labels[i] + 1] += 1
    for k in range(n_groups):
        starts[k + 1] += starts[k]
    order = counting_sort(labels, starts)
    rank = np.empty(len(labels), np.int32)
    for j in range(len(order)):
        rank[order[j]] = j - starts[labels[order[j]]]
    return order, starts, rank


# ---------------------------------------------------------------------- kernels
@kernel
def global_quadrics(he_to, he_next, he_face, face_he, points, area_weighted, boundary_planes, boundary_weight,
                    quadrics):
    """The vertex quadrics of a whole (immutable) half-edge mesh, as the engine computes them."""
    none_deleted_f = np.zeros(len(face_he), np.bool_)
    none_deleted_e = np.zeros(len(he_to) // 2, np.bool_)
    vertex_quadrics(he_to, he_next, he_face, face_he, none_deleted_f, none_deleted_e, points, len(face_he),
                    len(he_to) // 2, area_weighted, boundary_planes, boundary_weight, quadrics)


@kernel(inner=True)
def _runs_on(joined, fan_part, size, i, after):
    """Leaf fan i runs on into the fan ``after`` (the next of its vertex) at the level of parts of ``size`` leaves."""
    return joined[i] and fan_part[i] // size == fan_part[after] // size


@kernel
def _sample_costs(he_to, quadrics, points, stride):
    """The QEM costs (optimal placement) of the edges 0, stride, 2·stride, … from the vertex quadrics."""
    n = (len(he_to) // 2 + stride - 1) // stride
    costs = np.empty(n)
    merged = np.empty(10)
    for i in range(n):
        a = he_to[2 * i * stride + 1]
        b = he_to[2 * i * stride]
        for k in range(10):
            merged[k] = quadrics[a, k] + quadrics[b, k]
        costs[i] = qem_place(merged, points[a, 0], points[a, 1], points[a, 2], points[b, 0], points[b, 1],
                             points[b, 2], False)[0]
    return costs


@kernel
def _sum_rows(rows, into, n):
    """(n, columns): the sum of the ``rows`` that go to each of n rows (``into``: the target row of each)."""
    out = np.zeros((n, rows.shape[1]))
    for i in range(len(rows)):
        for k in range(rows.shape[1]):
            out[into[i], k] += rows[i, k]
    return out


@kernel
def _glued_halfedges(starts, he_to, he_next, he_prev, he_face, face_he, vertex_dead, edge_dead, face_dead,
                     vertex_label, new_of_label):
    """The half-edge arrays (``EditableMesh.from_halfedges``' layout) of parts glued into one.

    The input is the parts' editable states side by side, each numbered in its own slots
    (``starts[p]``: where part p's vertex, edge and face slots start), deleted slots flagged,
    and each vertex slot's label: slots with one label are one vertex.  Live vertices and faces
    are numbered in slot order; an edge with faces on both sides keeps its two half-edges; the
    part-boundary edges are sorted by their ends' labels, and two with the same ends (the two
    sides of a seam between two parts) become one edge of their inner half-edges.  The boundary
    loops left are linked by turning around each boundary vertex.  ``new_of_label`` is the
    labels' scratch (−1 where unused; a part writes its own entries).

    Returns (arrays, vertex_new (old slot → new vertex, −1 if deleted), first_slot (new vertex →
    its first old slot), copies (new vertex → its live old slots), face_slot (new face → old
    slot), edge_old (new edge → old edge, −1 for a glued seam edge), he_new (old half-edge →
    new, −1 for the boundary half-edges of a glued seam)); old slots counted side by side.
    """
    n_parts = len(starts) - 1
    n_vs, n_es, n_fs = len(vertex_label), len(edge_dead), len(face_dead)
    vertex_new = np.full(n_vs, -1, np.int32)
    first_slot = np.empty(n_vs, np.int32)
    copies = np.zeros(n_vs, np.int32)
    n_v = 0
    for v in range(n_vs):
        if not vertex_dead[v]:
            w = new_of_label[vertex_label[v]]
            if w < 0:
                w = n_v
                new_of_label[vertex_label[v]] = w
                first_slot[w] = v
                n_v += 1
            vertex_new[v] = w
            copies[w] += 1
    face_new = np.full(n_fs, -1, np.int32)
    face_slot = np.empty(n_fs, np.int32)
    n_f = 0
    for f in range(n_fs):
        if not face_dead[f]:
            face_new[f] = n_f
            face_slot[n_f] = f
            n_f += 1
    he_new = np.full(2 * n_es, -1, np.int32)
    edge_old = np.empty(n_es, np.int32)
    inner = np.empty(n_es, np.int32)  # the inner half-edge of each part-boundary edge
    keys = np.empty(n_es, np.int64)
    n_e = 0
    n_b = 0
    for p in range(n_parts):
        for e in range(starts[p, 1], starts[p + 1, 1]):
            if edge_dead[e]:
                continue
            h = 2 * e
            if he_face[h] >= 0 and he_face[h + 1] >= 0:
                he_new[h] = 2 * n_e
                he_new[h + 1] = 2 * n_e + 1
                edge_old[n_e] = e
                n_e += 1
            else:
                g = h if he_face[h] >= 0 else h + 1
                a = vertex_new[starts[p, 0] + he_to[g ^ 1]]
                b = vertex_new[starts[p, 0] + he_to[g]]
                inner[n_b] = g
                keys[n_b] = np.int64(min(a, b)) * n_v + max(a, b)
                n_b += 1
    order = np.argsort(keys[:n_b])
    i = 0
    while i < n_b:
        g = inner[order[i]]
        if i + 1 < n_b and keys[order[i + 1]] == keys[order[i]]:  # the two sides of a seam
            he_new[g] = 2 * n_e
            he_new[inner[order[i + 1]]] = 2 * n_e + 1
            edge_old[n_e] = -1
            i += 2
        else:
            he_new[g] = 2 * n_e + (g & 1)
            he_new[g ^ 1] = 2 * n_e + 1 - (g & 1)
            edge_old[n_e] = g >> 1
            i += 1
        n_e += 1
    to = np.empty(2 * n_e, np.int32)
    nxt = np.full(2 * n_e, -1, np.int32)
    prv = np.full(2 * n_e, -1, np.int32)
    face = np.full(2 * n_e, -1, np.int32)
    vertex_he = np.full(n_v, -1, np.int32)
    new_face_he = np.empty(n_f, np.int32)
    for p in range(n_parts):
        v0, h0, f0 = starts[p, 0], 2 * starts[p, 1], starts[p, 2]
        for h in range(h0, 2 * starts[p + 1, 1]):
            nh = he_new[h]
            if nh < 0:
                continue
            to[nh] = vertex_new[v0 + he_to[h]]
            if he_face[h] >= 0:
                face[nh] = face_new[f0 + he_face[h]]
                nxt[nh] = he_new[h0 + he_next[h]]
                prv[nh] = he_new[h0 + he_prev[h]]
                vertex_he[vertex_new[v0 + he_to[h ^ 1]]] = nh
        for f in range(starts[p, 2], starts[p + 1, 2]):
            if not face_dead[f]:
                new_face_he[face_new[f]] = he_new[h0 + face_he[f]]
    for b in range(2 * n_e):  # the boundary loops: b ends at u, the tail of its inner twin
        if face[b] >= 0:
            continue
        k = b ^ 1
        while True:  # turn around u through its faces to the boundary half-edge leaving u
            q = prv[k] ^ 1
            if face[q] < 0:
                break
            k = q
        nxt[b] = q
        prv[q] = b
        vertex_he[to[b]] = q
    return ((to, nxt, prv, face, vertex_he, new_face_he), vertex_new, first_slot[:n_v].copy(), copies[:n_v].copy(),
            face_slot[:n_f].copy(), edge_old[:n_e].copy(), he_new)


@kernel
def _leaf_halfedges(he_next, he_prev, he_face, face_he, fan_of_he, fan_local, part_of_face, face_local, faces, p,
                    n_vertices, he_local):
    """The half-edge arrays (``EditableMesh.from_halfedges``' layout) of leaf part p, straight
    from the whole mesh's half-edges: its vertices are its fans (numbered by ``fan_local``), its
    faces ``faces`` (in that order), its edges numbered as its faces meet them.

    An edge whose other face is outside the part is a boundary edge of the part; the successor
    of its boundary half-edge, which ends at the fan of the tail u of the inner half-edge g, is
    found by turning around u from g, face by face within the part, to the last inner
    half-edge k into u: the boundary half-edge leaves u along k's edge.  ``he_local`` (one per
    half-edge of the whole mesh) is scratch: the part writes the entries of its faces' half-edges only.
    """
    n_f = len(faces)
    n_e = 0
    for lf in range(n_f):  # number the edges: an inner edge takes the number its first face gave it
        g = face_he[faces[lf]]
        for _ in range(3):
            t = he_face[g ^ 1]
            if t >= 0 and part_of_face[t] == p and face_local[t] < lf:
                he_local[g] = he_local[g ^ 1]
            else:
                he_local[g] = n_e
                n_e += 1
            g = he_next[g]
    he_to = np.empty(2 * n_e, np.int32)
    nxt = np.empty(2 * n_e, np.int32)
    prv = np.empty(2 * n_e, np.int32)
    face = np.full(2 * n_e, -1, np.int32)
    vertex_he = np.empty(n_vertices, np.int32)
    local_face_he = np.empty(n_f, np.int32)
    for lf in range(n_f):
        g = face_he[faces[lf]]
        local_face_he[lf] = 2 * he_local[g] + (g & 1)
        for _ in range(3):
            lh = 2 * he_local[g] + (g & 1)
            n = he_next[g]
            q = he_prev[g]
            face[lh] = lf
            nxt[lh] = 2 * he_local[n] + (n & 1)
            prv[lh] = 2 * he_local[q] + (q & 1)
            he_to[lh] = fan_local[fan_of_he[n]]
            he_to[lh ^ 1] = fan_local[fan_of_he[g]]
            vertex_he[fan_local[fan_of_he[g]]] = lh
            g = n
    for lf in range(n_f):  # the boundary loops (after the inner links: a boundary vertex_he wins)
        g = face_he[faces[lf]]
        for _ in range(3):
            t = he_face[g ^ 1]
            if t < 0 or part_of_face[t] != p:
                b = (2 * he_local[g] + (g & 1)) ^ 1
                k = g
                while True:
                    q = he_prev[k]
                    f = he_face[q ^ 1]
                    if f < 0 or part_of_face[f] != p:
                        break
                    k = q ^ 1
                out = (2 * he_local[q] + (q & 1)) ^ 1
                nxt[b] = out
                prv[out] = b
                vertex_he[fan_local[fan_of_he[g]]] = out
            g = he_next[g]
    return he_to, nxt, prv, face, vertex_he, local_face_he


def _morton_parts(points, faces, n_parts):
    """Part of each face: ``n_parts`` runs of about equal length along the Z-order curve of the
    centroids (10 bits per axis in the vertices' bounding cube; a counting sort on the codes'
    top 16 bits: O(F))."""
    n = len(faces)
    centroids = (points[faces[:, 0]] + points[faces[:, 1]] + points[faces[:, 2]]) / 3.0
    box = np.stack([points.min(axis=0), points.max(axis=0)]) if len(points) else np.zeros((2, 3))
    bucket = morton_codes(centroids, box, bits=10, cube=True) >> np.uint64(14)
    counts = np.bincount(bucket, minlength=1 << 16)
    starts = np.cumsum(counts) - counts  # faces in lower buckets
    return (starts[bucket] * n_parts // max(n, 1)).astype(np.int32)


@kernel
def _fans(he_to, he_next, he_face, vertex_he, part_of_face, n_parts):
    """Cut each vertex's ring of faces into fans: maximal runs of consecutive faces of one part.

    Returns ``fan_of_he`` (the fan of the corner of he_face[g] at the tail of each half-edge g;
    −1 on the boundary), and per fan its vertex, its part, whether it is its vertex's first
    fan (the copy that carries the vertex's quadric) and whether the next fan of its vertex
    (the first, after the last) follows it with no boundary gap between them.  The fans of a
    vertex are numbered consecutively in ring order.
    """
    n_h = len(he_to)
    fan_of_he = np.full(n_h, -1, np.int32)
    fan_vertex = np.empty(n_h, np.int32)
    fan_part = np.empty(n_h, np.int32)
    first = np.zeros(n_h, np.bool_)
    joined = np.zeros(n_h, np.bool_)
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
        first_of_v = n_fans
        previous = -1
        for j in range(k):
            g = ring[(start + j) % k]
            f = he_face[g]
            if f < 0:
                previous = -1
                continue
            if previous < 0 or part_of_face[f] != previous:
                if previous >= 0:
                    joined[n_fans - 1] = True
                fan_vertex[n_fans] = v
                fan_part[n_fans] = part_of_face[f]
                first[n_fans] = n_fans == first_of_v
                n_fans += 1
                previous = part_of_face[f]
            fan_of_he[g] = n_fans - 1
        if n_fans > first_of_v and he_face[ring[(start + k - 1) % k]] >= 0:
            joined[n_fans - 1] = True  # no gap before the first fan: the ring closes
    return (fan_of_he, fan_vertex[:n_fans].copy(), fan_part[:n_fans].copy(), first[:n_fans].copy(),
            joined[:n_fans].copy())


@kernel
def _level_fans(fan_vertex, fan_part, joined, sizes):
    """The fans of each level: the leaf fans of a vertex that follow each other in its ring with
    their parts in one part of the level (``sizes[level]`` consecutive leaf parts) are one fan.

    Returns ``labels`` (levels × leaf fans: the level's fan of each leaf fan, numbered over the
    whole mesh), ``seam`` (levels × leaf fans: its vertex has several fans at that level — a
    seam vertex of the level's parts) and the number of such vertices per level.
    """
    n_levels = len(sizes)
    n_fans = len(fan_vertex)
    labels = np.empty((n_levels, n_fans), np.int32)
    seam = np.zeros((n_levels, n_fans), np.bool_)
    seam_vertices = np.zeros(n_levels, np.int64)
    n_labels = np.zeros(n_levels, np.int32)
    s = 0
    while s < n_fans:
        e = s + 1
        while e < n_fans and fan_vertex[e] == fan_vertex[s]:
            e += 1
        if e == s + 1:  # a vertex with one fan (most): one fan at every level
            for level in range(n_levels):
                labels[level, s] = n_labels[level]
                n_labels[level] += 1
            s = e
            continue
        for level in range(n_levels):
            size = sizes[level]
            # A fan that does not run on into the next one (cyclically) ends a run: label from after it.
            cut = -1
            for i in range(s, e):
                if not _runs_on(joined, fan_part, size, i, i + 1 if i + 1 < e else s):
                    cut = i
                    break
            if cut < 0:  # one run all around
                for i in range(s, e):
                    labels[level, i] = n_labels[level]
                n_labels[level] += 1
                continue
            runs = 0
            for j in range(e - s):
                i = s + (cut + 1 - s + j) % (e - s)
                if j == 0 or not _runs_on(joined, fan_part, size, i - 1 if i > s else e - 1, i):
                    n_labels[level] += 1
                    runs += 1
                labels[level, i] = n_labels[level] - 1
            if runs > 1:
                seam_vertices[level] += 1
                for i in range(s, e):
                    seam[level, i] = True
        s = e
    return labels, seam, seam_vertices
