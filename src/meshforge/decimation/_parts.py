"""Decimation of large meshes in parts: cache-sized leaves in parallel threads, glued level by level.

The greedy engine is bound by memory latency: consecutive collapses are far apart on the
surface, so on a large mesh almost every half-edge, position and quadric it touches is a cache
miss (measured per collapse: 7.3 µs on a 1M-face mesh, 2 µs on 60k faces, 1 µs on 8k faces).
So the mesh is cut into leaf parts of about ``PART_FACES`` faces, consecutive runs of the
Morton (Z-order) curve of the face centroids, whose editable states are cut straight from the
whole mesh's half-edges (the editing core's cut, :class:`meshforge.editing.MeshCut`).  Every part is decimated by the same engine with the vertices on its
seams locked; the parts run in threads (the kernels release the GIL) and advance in lock-step
through growing cost bounds (secant steps on log faces against log bound, at least
``LEVEL_STEP`` and at most ``MAX_LEVEL_STEP`` times the last), so that no part gets ahead of the
others in cost: the order stays close to the global greedy order.  A level stops once its parts
have at most ``PART_SLACK`` times the target's faces plus those their seams keep; then
``GROUP_PARTS`` consecutive parts are glued into one part of the next level (their common seams
freed), straight from their editable states (the editing core's :func:`meshforge.editing.glue`)
and with their candidate collapses carried over (:func:`_glue`), and so on; the last level is the whole mesh, decimated to the exact target, so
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
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from functools import partial
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from .._kernels import counting_sort
from ..editing import MeshCut, glue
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
    CarriedCosts,
    Engine,
)
from ._heap import as_int64
from ..errors import ParameterError

if TYPE_CHECKING:
    from ..editing import EditableMesh
    from ..halfedge import HalfEdges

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

_Piece = tuple[Engine, NDArray[np.int32], int]
"""A part at work: its engine, the leaf fan of each of its vertices, its floor (its share of the target)."""
_Scalar = TypeVar("_Scalar", bound=np.generic)

_COUNTED = (S_COLLAPSES, S_POPPED, S_REFUSED_TOPOLOGY, S_REFUSED_NORMAL, S_REFUSED_QUALITY, S_REFUSED_VALENCE)


def parts_for(mesh: Mesh, *, cost: str, parts: int | None, record: bool, feature_angle: float | None,
              target_vertices: int | None, target: int = 0, attributes: bool = False) -> int:
    """How many (leaf) parts ``decimate`` uses: ``parts`` if given, else 1 below ``PARTS_MIN_FACES``
    faces, else one per ``PART_FACES`` faces but at most one per ``LEAF_SHARE`` faces of a face
    ``target`` (> 0): a leaf whose share of the target is small is mostly seam, and decimating
    around locked seams that far costs quality (skull to 1 %: 13 leaves, RMS +14 %)."""
    eligible = cost == "qem" and not record and feature_angle is None and target_vertices is None and not attributes
    if parts is not None:  # (>= 1: DecimationSettings checked it)
        parts = int(parts)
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


def decimate_in_parts(mesh: Mesh, fparams: NDArray[np.float64], iparams: NDArray[np.int64], *, n_parts: int,
                      keep_boundary: bool, locked: NDArray[np.bool_] | None, threads: int | None,
                      progress: Callable[[int], object] | None
                      ) -> tuple[Mesh, NDArray[np.int64], float, NDArray[np.int32]]:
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

    def __init__(self, mesh: Mesh, he: HalfEdges, fparams: NDArray[np.float64], iparams: NDArray[np.int64],
                 n_parts: int, keep_boundary: bool, locked: NDArray[np.bool_] | None, pool: ThreadPoolExecutor) -> None:
        self.mesh, self.he, self.fparams, self.iparams = mesh, he, fparams, iparams
        self.keep_boundary, self.locked, self.n_parts = keep_boundary, locked, n_parts
        points = mesh.vertices
        self.quadrics = np.zeros((mesh.n_vertices, 10))
        quadrics_done = pool.submit(global_quadrics, he.he_to_vertex, he.he_next, he.he_face, he.face_he, points,
                                    iparams[I_AREA_WEIGHTED] != 0, iparams[I_BOUNDARY_QUADRICS] != 0,
                                    fparams[P_BOUNDARY_WEIGHT], self.quadrics)
        self.cut = MeshCut(mesh, _morton_parts(points, mesh.faces, n_parts), n_parts, _group)
        self.fan_vertex, self.first_fan = self.cut.fan_vertex, self.cut.first_fan
        self.sizes = level_sizes(n_parts)
        self.labels, self.seam_of_fan, self.seam_vertices = _level_fans(self.fan_vertex, self.cut.fan_part,
                                                                        self.cut.joined, np.array(self.sizes, np.int64))
        # The glue's scratch per level (its parts' labels are apart: each part writes its own entries).
        self._new_of_label = np.full((len(self.sizes), len(self.fan_vertex)), -1, np.int32)
        quadrics_done.result()

    def enough(self, level: int, target: int) -> float:
        """The parts of ``level`` stop at this many faces: PART_SLACK times the target, and the
        faces their locked seams keep (about two per seam vertex, which the next level frees)."""
        return PART_SLACK * target + 2 * int(self.seam_vertices[level])

    def next_level(self, level: int, target: int, faces: int) -> int:
        """The next level up whose parts have work to do with ``faces`` faces (the last, global one always has)."""
        last = len(self.sizes) - 1
        return next((k for k in range(level + 1, last) if self.enough(k, target) < faces), last)

    def start_leaf(self, tau: float, p: int) -> tuple[_Piece, int]:
        """The engine of leaf part p, its state cut straight from the whole mesh's half-edges, run to ``tau``."""
        em, fans = self.cut.part(p), self.cut.fans_of(p)
        return self._start(0, tau, em, fans, self.quadrics[self.fan_vertex[fans]] * self.first_fan[fans, None], p)

    def start_group(self, level: int, tau: float, g: int, pieces: Sequence[_Piece]) -> tuple[_Piece, int]:
        """The engine of part g of ``level`` (the finished ``pieces`` of the level below, glued), run to ``tau``."""
        em, fans, quadrics, costs = self.glued(level, pieces)
        return self._start(level, tau, em, fans, quadrics, g * self.sizes[level], costs)

    def glued(self, level: int,
              pieces: Sequence[_Piece]) -> tuple[EditableMesh, NDArray[np.int32], NDArray[np.float64], CarriedCosts]:
        """(EditableMesh, leaf fan per vertex, quadrics, carried candidates) of the finished
        ``pieces`` glued into one part of ``level``: see :func:`_glue`."""
        return _glue([engine for engine, _, _ in pieces], [fans for _, fans, _ in pieces], self.labels[level],
                     self._new_of_label[level])

    def engine(self, level: int, em: EditableMesh, fans: NDArray[np.int32], quadrics: NDArray[np.float64],
               costs: CarriedCosts | None = None) -> Engine:
        """The engine of a part of ``level``: the level's seam vertices and the cut copies locked."""
        if self.keep_boundary:
            em.lock_boundary()
        seam = self.seam_of_fan[level, fans]
        if self.locked is not None:
            seam = seam | self.locked[self.fan_vertex[fans]]
        em.locked_vertex[seam] = True
        return Engine(em, self.fparams, self.iparams, quadrics=quadrics, seam=seam, costs=costs)

    def _start(self, level: int, tau: float, em: EditableMesh, fans: NDArray[np.int32], quadrics: NDArray[np.float64],
               first_leaf: int, costs: CarriedCosts | None = None) -> tuple[_Piece, int]:
        """((engine, fans, floor), the stop code of its first run, to ``tau`` while its arrays are in the cache)."""
        engine = self.engine(level, em, fans, quadrics, costs)
        starts = self.cut.face_starts
        faces = starts[min(first_leaf + self.sizes[level], self.n_parts)] - starts[first_leaf]
        floor = math.ceil(int(self.iparams[I_TARGET_FACES]) * faces / max(self.mesh.n_faces, 1))
        piece = engine, fans, floor  # the floor, its share of the target: the parts never undershoot it
        return piece, _run_part(tau, piece)


def _advance(pool: ThreadPoolExecutor, pieces: Sequence[_Piece], tau: float, bound: float, enough: float,
             progress: Callable[[int], object] | None, statuses: list[int] | None) -> float:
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


def _run_part(tau: float, piece: _Piece) -> int:
    engine, _, floor = piece
    return engine.run(max_cost=tau, target_faces=floor)


def _first_level(he: HalfEdges, quadrics: NDArray[np.float64], points: NDArray[np.float64]) -> float:
    """The first cost bound of the parts: the median QEM cost of every 64th edge of the whole mesh."""
    sample = _sample_costs(he.he_to_vertex, quadrics, points, 64)
    sample = sample[np.isfinite(sample)]
    return float(np.median(sample)) if len(sample) else np.inf


def surviving_slots(vertex_map: NDArray[np.int32]) -> NDArray[np.intp]:
    """The inverse of a compaction's old → new vertex map (−1: deleted): the old slot of each new vertex."""
    kept = np.flatnonzero(vertex_map >= 0)
    return kept[np.argsort(vertex_map[kept])]


def _glue(engines: Sequence[Engine], fans: Sequence[NDArray[np.int32]], label_of_fan: NDArray[np.int32],
          new_of_label: NDArray[np.int32]) -> tuple[EditableMesh, NDArray[np.int32], NDArray[np.float64], CarriedCosts]:
    """One editable part from finished parts (:func:`meshforge.editing.glue`): the vertices whose
    leaf fans have one label (the copies of a vertex in one fan of the level) become one vertex
    again, and the part-boundary edges of two parts between two such vertices one edge.

    Returns the EditableMesh, a leaf fan of each of its vertices, their quadrics (the sums over
    the copies), and the candidates to carry over (``Engine``'s ``costs``): every edge keeps its
    cost, placement and lazy flag, except that these are costed anew: the glued seam edges, the
    edges with an end of several copies (a merged seam vertex, whose quadric and lock change),
    and those out of the heap (refused, maybe by a seam rule that no longer holds).
    """
    glued = glue([engine.em for engine in engines], [label_of_fan[f] for f in fans], new_of_label)
    starts, n_v, n_e = glued.starts, np.diff(glued.starts[:, 0]), np.diff(glued.starts[:, 1])

    def side_by_side(arrays: Sequence[NDArray[_Scalar]], counts: NDArray[np.int64]) -> NDArray[_Scalar]:
        """The first counts[i] rows of arrays[i], one part after the other (slot numbers unchanged)."""
        return np.concatenate([x[:c] for x, c in zip(arrays, counts, strict=True)])

    live = glued.vertex_new >= 0
    quadrics = _sum_rows(side_by_side([e.quadrics for e in engines], n_v)[live], glued.vertex_new[live],
                         len(glued.first_slot))
    carried = glued.edge_old >= 0
    old = np.where(carried, glued.edge_old, 0)
    place, part_best_h, dirty = zip(*(engine.candidates for engine in engines), strict=True)
    best_h = side_by_side([b + 2 * o for b, o in zip(part_best_h, starts[:-1, 1], strict=True)], n_e)
    cost, ends = side_by_side([e.cost for e in engines], n_e)[old], glued.mesh.state.he_to[:2 * len(old)]
    copies = glued.copies
    recost = ~carried | ~np.isfinite(cost) | (copies[ends[0::2]] > 1) | (copies[ends[1::2]] > 1)
    costs = (cost, side_by_side([p[:, :3] for p in place], n_e)[old], glued.he_new[best_h[old]],
             side_by_side(dirty, n_e)[old] & ~recost, recost)
    return glued.mesh, side_by_side(fans, n_v)[glued.first_slot], quadrics, costs


@kernel
def _group(labels: NDArray[np.int32], n_groups: int) -> tuple[NDArray[np.int32], NDArray[np.int64], NDArray[np.int32]]:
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
def global_quadrics(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
                    face_he: NDArray[np.int32], points: NDArray[np.float64], area_weighted: bool, boundary_planes: bool,
                    boundary_weight: float, quadrics: NDArray[np.float64]) -> None:
    """The vertex quadrics of a whole (immutable) half-edge mesh, as the engine computes them."""
    none_deleted_f = np.zeros(len(face_he), np.bool_)
    none_deleted_e = np.zeros(len(he_to) // 2, np.bool_)
    vertex_quadrics(he_to, he_next, he_face, face_he, none_deleted_f, none_deleted_e, points, len(face_he),
                    len(he_to) // 2, area_weighted, boundary_planes, boundary_weight, quadrics)


@kernel(inner=True)
def _runs_on(joined: NDArray[np.bool_], fan_part: NDArray[np.int32], size: int, i: int, after: int) -> bool:
    """Leaf fan i runs on into the fan ``after`` (the next of its vertex) at the level of parts of ``size`` leaves."""
    runs_on: bool = joined[i] and fan_part[i] // size == fan_part[after] // size
    return runs_on


@kernel
def _sample_costs(he_to: NDArray[np.int32], quadrics: NDArray[np.float64], points: NDArray[np.float64],
                  stride: int) -> NDArray[np.float64]:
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
def _sum_rows(rows: NDArray[np.float64], into: NDArray[np.int32], n: int) -> NDArray[np.float64]:
    """(n, columns): the sum of the ``rows`` that go to each of n rows (``into``: the target row of each)."""
    out = np.zeros((n, rows.shape[1]))
    for i in range(len(rows)):
        for k in range(rows.shape[1]):
            out[into[i], k] += rows[i, k]
    return out


def _morton_parts(points: NDArray[np.float64], faces: NDArray[np.integer[Any]], n_parts: int) -> NDArray[np.int32]:
    """Part of each face: ``n_parts`` runs of about equal length along the Z-order curve of the
    centroids (10 bits per axis in the vertices' bounding cube, as ``morton_codes(bits=10,
    cube=True)``; a counting sort on the codes' top 16 bits: O(F), one kernel — the numpy
    version's temporaries took 0.3 s of serial set-up on 1M faces)."""
    parts: NDArray[np.int32] = _face_parts(np.ascontiguousarray(points, np.float64),
                                           np.ascontiguousarray(faces, np.int32), n_parts)
    return parts


@kernel(inner=True)
def _spread10(x: int) -> int:
    """The low 10 bits of x moved to bits 0, 3, 6, …, 27."""
    x = (x | (x << 16)) & 0x030000FF
    x = (x | (x << 8)) & 0x0300F00F
    x = (x | (x << 4)) & 0x030C30C3
    return (x | (x << 2)) & 0x09249249


@kernel
def _face_parts(points: NDArray[np.float64], faces: NDArray[np.int32], n_parts: int) -> NDArray[np.int32]:
    """The kernel of :func:`_morton_parts`."""
    n = len(faces)
    low = np.zeros(3)
    high = np.zeros(3)
    for k in range(3):
        low[k] = np.inf
        high[k] = -np.inf
    for v in range(len(points)):
        for k in range(3):
            low[k] = min(low[k], points[v, k])
            high[k] = max(high[k], points[v, k])
    longest = max(high[0] - low[0], max(high[1] - low[1], high[2] - low[2]))
    scale = 1023.0 / longest if longest > 0 else 0.0
    bucket = np.empty(n, np.int32)
    starts = np.zeros((1 << 16) + 1, np.int64)
    for i in range(n):
        a, b, c = faces[i, 0], faces[i, 1], faces[i, 2]
        code = 0
        for k in range(3):
            centroid = (points[a, k] + points[b, k] + points[c, k]) / 3.0
            q = min(max((centroid - low[k]) * scale, 0.0), 1023.0)
            code |= _spread10(as_int64(q)) << k
        bucket[i] = code >> 14
        starts[(code >> 14) + 1] += 1
    for k in range(1 << 16):
        starts[k + 1] += starts[k]  # faces in lower buckets
    parts = np.empty(n, np.int32)
    for i in range(n):
        parts[i] = starts[bucket[i]] * n_parts // max(n, 1)
    return parts


@kernel
def _level_fans(fan_vertex: NDArray[np.int32], fan_part: NDArray[np.int32], joined: NDArray[np.bool_],
                sizes: NDArray[np.int64]) -> tuple[NDArray[np.int32], NDArray[np.bool_], NDArray[np.int64]]:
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
