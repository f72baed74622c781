"""The four local passes of Botsch & Kobbelt's remeshing loop, as numba kernels over the editing state.

Each pass is one loop over the edge (or vertex) slots of an :class:`~meshforge.editing.EditState`,
calling the editing core's operators and guards directly (no Python per operation):

- :func:`split_long_edges` — split every edge longer than 4/3 · L at its midpoint (re-checking
  the halves, so an edge of any length ends below the bound);
- :func:`collapse_short_edges` — collapse edges shorter than 4/5 · L, refused by the link
  condition (:func:`~meshforge.editing.is_collapse_ok`), by a fold-over of a surviving face
  (:func:`~meshforge.editing.collapse_flips_triangle_normals`) and when the kept vertex would
  end on an edge longer than 4/3 · L;
- :func:`flip_edges` — flip an edge when that lowers Σ (valence − target)² over its four
  vertices (target 6 inside; at a vertex on feature or boundary edges, θ/60° triangles in each
  fan between two of them: 4 edges on a straight boundary), or leaves it equal and the edge is not locally
  Delaunay (Lawson's tie-break: the flip raises the pair's smallest angle), and the two new
  triangles keep the side of the old pair;
- :func:`tangential_relaxation` — move each free vertex to the barycenter of its neighbours
  (Botsch & Kobbelt) or the area-weighted centroid of its faces (Dunyach et al., for a sizing
  field, and beside feature lines), projected into its tangent plane (a feature or boundary vertex: to the midpoint of
  its two feature neighbours, along the feature's tangent).

L is a per-vertex sizing field ``sizing`` (constant for isotropic remeshing); an edge is judged
against the smaller sizing of its ends, as in PMP's ``Remeshing``.

**Features.**  Feature edges (sharp edges and boundary edges) are the state's locked edges:
the editing core never flips them and a split passes the lock on to both halves.  Feature
corners (vertices on a number of feature edges other than 0 and 2) are locked vertices: never
moved, never removed.  A vertex on two feature edges may be collapsed only along one of them:
its two feature edges are unlocked for the link-condition test and locked again.

M. Botsch, L. Kobbelt, *A Remeshing Approach to Multiresolution Modeling*, SGP 2004.
M. Dunyach, D. Vanderhaeghe, L. Barthe, M. Botsch, *Adaptive Remeshing for Real-Time Mesh
Deformation*, Eurographics 2013 short papers (area-weighted centroids, sizing field).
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
    NO_CAPACITY,
    OK,
    REFUSED,
    VERTEX_SLOTS,
    collapse,
    collapse_flips_triangle_normals,
    collapse_quality,
    edge_parameter,
    face_quality,
    flip,
    interpolate_vertex_data,
    is_collapse_ok,
    is_flip_ok,
    split_edge,
    triangle_min_angle,
    vertex_quality,
)

if TYPE_CHECKING:
    from ..editing import EditState

_inner = kernel(inner=True, refcount=False)

SPLIT_FACTOR = 4.0 / 3.0
"""Botsch & Kobbelt's upper bound: edges longer than 4/3 · L are split."""
COLLAPSE_FACTOR = 4.0 / 5.0
"""Botsch & Kobbelt's lower bound: edges shorter than 4/5 · L are collapsed."""
SLIDE_STEPS = (0.05, 0.1)
"""The clean-up tries moving a feature vertex these fractions of the way to either feature neighbour
(on fandisk.off steps up to 0.3 left more triangles below 30°: a long slide shortens the next edge)."""
UNPRODUCTIVE_SPOKE = 1.0
"""A split is refused when a new spoke (from the edge's midpoint to an opposite vertex) would be at
least this fraction of the edge's length: the split would not shorten that face's edges.  It
happens where a face's other two edges are much longer than the edge and cannot be split (a kept
boundary edge, or one refused itself): splitting again and again only drives the apex onto the
long edge (slivers without end)."""


# ---------------------------------------------------------------------- small helpers
@_inner
def _distance2(points: NDArray[np.float64], a: int, b: int) -> float:
    dx = points[a, 0] - points[b, 0]
    dy = points[a, 1] - points[b, 1]
    dz = points[a, 2] - points[b, 2]
    distance2: float = dx * dx + dy * dy + dz * dz
    return distance2


@_inner
def _feature_degree(he_next: NDArray[np.int32], vertex_he: NDArray[np.int32], locked_edge: NDArray[np.bool_],
                    v: int) -> int:
    """Number of feature (locked) edges at ``v``."""
    h0 = vertex_he[v]
    if h0 < 0:
        return 0
    n = 0
    h = h0
    while True:
        if locked_edge[h >> 1]:
            n += 1
        h = he_next[h ^ 1]
        if h == h0:
            return n


@_inner
def _valence_and_boundary(he_next: NDArray[np.int32], he_face: NDArray[np.int32], vertex_he: NDArray[np.int32],
                          v: int) -> tuple[int, bool]:
    """(valence, on the boundary) of ``v``."""
    h0 = vertex_he[v]
    if h0 < 0:
        return 0, True
    n = 0
    boundary = False
    h = h0
    while True:
        n += 1
        if he_face[h] < 0:
            boundary = True
        h = he_next[h ^ 1]
        if h == h0:
            return n, boundary


# ---------------------------------------------------------------------- split
@_inner
def _split_is_unproductive(state: EditState, e: int, length2: float) -> bool:
    """A face beside ``e`` (squared length ``length2``) would get a spoke from the midpoint of
    ``e`` at least as long as ``e`` (:data:`UNPRODUCTIVE_SPOKE`).

    The spoke is the median: m² = (2b² + 2c² − a²) / 4 for the face's sides a = |e|, b, c, so
    m ≥ a ⟺ b² + c² ≥ 5/2 · a² (for the factor 1)."""
    he_to, he_next, he_face, points = state.he_to, state.he_next, state.he_face, state.points
    limit = UNPRODUCTIVE_SPOKE * UNPRODUCTIVE_SPOKE * length2
    for h in (2 * e, 2 * e + 1):
        if he_face[h] < 0:
            continue
        c = he_to[he_next[h]]
        median2 = 0.25 * (2.0 * _distance2(points, he_to[h], c) + 2.0 * _distance2(points, he_to[h ^ 1], c)
                          - length2)
        if median2 >= limit:
            return True
    return False


@kernel
def split_long_edges(state: EditState, sizing: NDArray[np.float64], keep_boundary: bool, order: NDArray[np.int64],
                     start: np.int64, max_faces: np.int64, stats: NDArray[np.int64]) -> tuple[int, np.int64]:
    """Split edges longer than 4/3 · min(sizing of their ends) at their midpoints.

    The edges that exist when the pass begins are visited in ``order`` (longest first: a long
    sliver is then cut into O(length / L) pieces, not O((length / L)²) as in any order, because
    the new spokes are shorter than the edge just split); edges added by the splits are visited
    after them, and a split edge is checked again, so every edge ends shorter than the bound.
    ``start`` is the position to resume from (positions ≥ len(order) are edge ids).  New vertices
    take the mean sizing of the edge's ends.  With ``keep_boundary`` boundary edges are not split.
    A split that would not shorten a face beside the edge is refused (:func:`_split_is_unproductive`).
    The pass stops once the mesh has ``max_faces`` faces (a bound on the work for degenerate
    input).  Returns (``OK``, ``NO_CAPACITY`` or ``REFUSED`` when the face bound stopped it, the
    position to resume from); ``stats[0]`` counts the splits.
    """
    he_to, he_face, points, edge_deleted, counts = state.he_to, state.he_face, state.points, state.edge_deleted, \
        state.counts
    p = np.empty(3)
    n_order = order.shape[0]
    position = start
    while True:
        if position < n_order:
            e = order[position]
        else:
            e = position
            if e >= counts[EDGE_SLOTS]:
                return OK, position
        if edge_deleted[e]:
            position += 1
            continue
        if keep_boundary and min(he_face[2 * e], he_face[2 * e + 1]) < 0:
            position += 1
            continue
        a = he_to[2 * e + 1]
        b = he_to[2 * e]
        bound = SPLIT_FACTOR * min(sizing[a], sizing[b])
        length2 = _distance2(points, a, b)
        if not length2 > bound * bound or _split_is_unproductive(state, e, length2):
            position += 1
            continue
        if counts[LIVE_FACES] >= max_faces:
            return REFUSED, position
        for k in range(3):
            p[k] = 0.5 * (points[a, k] + points[b, k])
        v = split_edge(state, e, p)
        if v == NO_CAPACITY:
            return NO_CAPACITY, position
        if v < 0:
            position += 1
            continue
        sizing[v] = 0.5 * (sizing[a] + sizing[b])
        stats[0] += 1


# ---------------------------------------------------------------------- collapse
@_inner
def _unlock_features(he_next: NDArray[np.int32], vertex_he: NDArray[np.int32], locked_edge: NDArray[np.bool_], v: int,
                     saved: NDArray[np.int64]) -> int:
    """Unlock the feature edges at ``v`` (at most two: v is not a corner), their ids into ``saved``."""
    saved[0] = -1
    saved[1] = -1
    n = 0
    h0 = vertex_he[v]
    h = h0
    while True:
        if locked_edge[h >> 1] and n < 2:
            saved[n] = h >> 1
            locked_edge[h >> 1] = False
            n += 1
        h = he_next[h ^ 1]
        if h == h0:
            return n


@_inner
def _collapse_allowed(state: EditState, h: int, p: NDArray[np.float64], bound2: float, min_cos: float,
                      saved: NDArray[np.int64]) -> bool:
    """Collapsing ``h`` (from-vertex removed) with the kept vertex at ``p`` passes every guard.

    Feature rule: a vertex on feature edges goes only along one of them.  Topology: the link
    condition with its boundary rules.  Geometry: no surviving face folds (turns by more than
    acos(min_cos) or degenerates), no edge at the kept vertex becomes longer than √bound2.
    """
    he_to, he_next, he_prev, vertex_he, locked_edge = state.he_to, state.he_next, state.he_prev, state.vertex_he, \
        state.locked_edge
    v0 = he_to[h ^ 1]
    v1 = he_to[h]
    if state.locked_vertex[v0]:
        return False
    feature = _feature_degree(he_next, vertex_he, locked_edge, v0) > 0
    if feature:
        if not locked_edge[h >> 1]:
            return False
        # The triangles beside h vanish with one side at v0 each; if that side and the side at
        # v1 kept in its place are both feature edges, two feature lines would merge into one.
        o = h ^ 1
        if state.he_face[h] >= 0 and locked_edge[he_prev[h] >> 1] and locked_edge[he_next[h] >> 1]:
            return False
        if state.he_face[o] >= 0 and locked_edge[he_next[o] >> 1] and locked_edge[he_prev[o] >> 1]:
            return False
        _unlock_features(he_next, vertex_he, locked_edge, v0, saved)
        ok = is_collapse_ok(state, h)
        for i in range(2):
            if saved[i] >= 0:
                locked_edge[saved[i]] = True
    else:
        ok = is_collapse_ok(state, h)
    if not ok:
        return False
    points = state.points
    for centre in (v0, v1):
        g0 = vertex_he[centre]
        g = g0
        while True:
            w = he_to[g]
            if w != v0 and w != v1:
                dx = points[w, 0] - p[0]
                dy = points[w, 1] - p[1]
                dz = points[w, 2] - p[2]
                if dx * dx + dy * dy + dz * dz > bound2:
                    return False
            g = he_next[g ^ 1]
            if g == g0:
                break
    return not collapse_flips_triangle_normals(state, h, p, min_cos)


@_inner
def _collapse_point(state: EditState, h: int, p: NDArray[np.float64]) -> None:
    """Where the kept vertex goes: the midpoint when both ends may move there, else the kept vertex itself.

    Both ends may move when neither is a corner and either both are off the features or the edge
    is a feature edge (then the midpoint lies on the feature line)."""
    he_to, he_next, vertex_he, locked_edge, points = state.he_to, state.he_next, state.vertex_he, state.locked_edge, \
        state.points
    v0 = he_to[h ^ 1]
    v1 = he_to[h]
    t = 0.5
    if state.locked_vertex[v1]:
        t = 1.0
    elif not locked_edge[h >> 1]:
        if _feature_degree(he_next, vertex_he, locked_edge, v1) > 0:
            t = 1.0
    for k in range(3):
        p[k] = (1.0 - t) * points[v0, k] + t * points[v1, k]


@kernel
def collapse_short_edges(state: EditState, sizing: NDArray[np.float64], min_cos: float,
                         stats: NDArray[np.int64]) -> None:
    """Collapse edges shorter than 4/5 · min(sizing of their ends), one sweep over the edges.

    Of the two directions the one removing the vertex of lower valence is tried first (PMP).  The
    kept vertex moves to :func:`_collapse_point`; its carried data are interpolated there and
    feature flags of the sides that merge are kept.  ``stats[0]`` counts the collapses.
    """
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    edge_deleted, counts = state.edge_deleted, state.counts
    p = np.empty(3)
    q = np.empty(3)
    saved = np.empty(2, np.int64)
    n_edges = counts[EDGE_SLOTS]
    for e in range(n_edges):
        if edge_deleted[e]:
            continue
        a = he_to[2 * e + 1]
        b = he_to[2 * e]
        size = min(sizing[a], sizing[b])
        low = COLLAPSE_FACTOR * size
        if not _distance2(points, a, b) < low * low:
            continue
        high2 = (SPLIT_FACTOR * size) ** 2
        va, _ = _valence_and_boundary(he_next, he_face, vertex_he, a)
        vb, _ = _valence_and_boundary(he_next, he_face, vertex_he, b)
        first = 2 * e if va <= vb else 2 * e + 1  # removes the vertex of lower valence
        h = -1
        for attempt in range(2):
            g = first if attempt == 0 else first ^ 1
            _collapse_point(state, g, q)
            if _collapse_allowed(state, g, q, high2, min_cos, saved):
                h = g
                for k in range(3):
                    p[k] = q[k]
                break
        if h < 0:
            continue
        _collapse_into(state, sizing, h, p)
        stats[0] += 1


@_inner
def _collapse_into(state: EditState, sizing: NDArray[np.float64], h: int, p: NDArray[np.float64]) -> None:
    """Collapse ``h`` (its from-vertex removed) with the kept vertex at ``p``: carried data and
    sizing interpolated there, the feature flags of the sides that merge kept."""
    he_to, he_next, he_prev, he_face, points, locked_edge = state.he_to, state.he_next, state.he_prev, \
        state.he_face, state.points, state.locked_edge
    v0 = he_to[h ^ 1]
    v1 = he_to[h]
    t = edge_parameter(points, v0, v1, p)
    interpolate_vertex_data(state, v1, v0, 1.0 - t, v1, t, -1, 0.0)
    sizing[v1] = (1.0 - t) * sizing[v0] + t * sizing[v1]
    # The sides at v0 of the vanishing triangles merge into the sides at v1.
    merge_a = -1
    keep_a = -1
    merge_b = -1
    keep_b = -1
    if he_face[h] >= 0:
        merge_a = he_prev[h] >> 1
        keep_a = he_next[h] >> 1
    if he_face[h ^ 1] >= 0:
        merge_b = he_next[h ^ 1] >> 1
        keep_b = he_prev[h ^ 1] >> 1
    collapse(state, h)
    for k in range(3):
        points[v1, k] = p[k]
    if merge_a >= 0 and locked_edge[merge_a]:
        locked_edge[keep_a] = True
    if merge_b >= 0 and locked_edge[merge_b]:
        locked_edge[keep_b] = True


# ---------------------------------------------------------------------- flip
@_inner
def _normal(points: NDArray[np.float64], o: int, u: int, w: int) -> tuple[float, float, float, float]:
    """(u − o) × (w − o) and the larger squared length of its two sides."""
    ux, uy, uz = points[u, 0] - points[o, 0], points[u, 1] - points[o, 1], points[u, 2] - points[o, 2]
    wx, wy, wz = points[w, 0] - points[o, 0], points[w, 1] - points[o, 1], points[w, 2] - points[o, 2]
    longest = max(ux * ux + uy * uy + uz * uz, wx * wx + wy * wy + wz * wz)
    return uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx, longest


@_inner
def _flip_keeps_side(points: NDArray[np.float64], a: int, b: int, c: int, d: int, min_cos: float) -> bool:
    """Triangles (b, a, c) and (a, b, d) flipped into (a, c, d) and (c, b, d) stay on the side of
    the old pair (positive dot with its summed normal), are not degenerate, and do not fold more
    than the old pair: the angle between their normals stays within acos(``min_cos``) or within
    the old pair's, whichever is larger."""
    px, py, pz, _ = _normal(points, b, a, c)
    qx, qy, qz, _ = _normal(points, a, b, d)
    mx, my, mz = px + qx, py + qy, pz + qz
    nx, ny, nz, longest = _normal(points, a, c, d)
    if nx * nx + ny * ny + nz * nz <= (1e-12 * longest) ** 2 or nx * mx + ny * my + nz * mz <= 0.0:
        return False
    sx, sy, sz, longest = _normal(points, c, b, d)
    if sx * sx + sy * sy + sz * sz <= (1e-12 * longest) ** 2 or sx * mx + sy * my + sz * mz <= 0.0:
        return False
    new = (nx * sx + ny * sy + nz * sz) / np.sqrt((nx * nx + ny * ny + nz * nz) * (sx * sx + sy * sy + sz * sz))
    if new >= min_cos:
        return True
    scale = (px * px + py * py + pz * pz) * (qx * qx + qy * qy + qz * qz)
    keeps: bool = scale > 0.0 and new >= (px * qx + py * qy + pz * qz) / np.sqrt(scale)
    return keeps


@_inner
def _corner_angle(points: NDArray[np.float64], o: int, u: int, w: int) -> float:
    ux, uy, uz = points[u, 0] - points[o, 0], points[u, 1] - points[o, 1], points[u, 2] - points[o, 2]
    wx, wy, wz = points[w, 0] - points[o, 0], points[w, 1] - points[o, 1], points[w, 2] - points[o, 2]
    cx, cy, cz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    angle: float = np.arctan2(np.sqrt(cx * cx + cy * cy + cz * cz), ux * wx + uy * wy + uz * wz)
    return angle


@_inner
def _opposite_angles_exceed_pi(points: NDArray[np.float64], a: int, b: int, c: int, d: int) -> bool:
    """The angles opposite edge a–b (at c and d) sum to more than π: a–b is not locally Delaunay,
    and flipping it raises the smallest angle of the pair (Lawson's criterion)."""
    exceed: bool = _corner_angle(points, c, a, b) + _corner_angle(points, d, a, b) > np.pi + 1e-9
    return exceed


@_inner
def _is_wall(he_face: NDArray[np.int32], locked_edge: NDArray[np.bool_], g: int) -> bool:
    """Half-edge ``g`` bounds a sector of its origin: a feature (locked) or boundary edge."""
    wall: bool = locked_edge[g >> 1] or he_face[g] < 0 or he_face[g ^ 1] < 0
    return wall


@_inner
def _sector_excess(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
                   locked_edge: NDArray[np.bool_], points: NDArray[np.float64], v: int, g: int) -> float:
    """n − 1 − θ/60° for the sector of ``v`` holding face ``he_face[g]`` (``g`` leaves ``v``): n its
    edges (both walls included), θ the sum of its corner angles at ``v``.  A sector is the fan
    between two walls (feature or boundary edges); the ideal fan of θ has θ/60° equilateral
    triangles — 3 on each side of a straight crease, as on a straight boundary, where the total
    valence alone would accept 2 on one side and 4 on the other.  NaN when ``v`` has no wall
    (the caller uses the valence)."""
    h = g
    for _ in range(1024):
        h = he_next[he_next[h]] ^ 1  # the outgoing edge before h, across he_face[h]
        if _is_wall(he_face, locked_edge, h):
            break
        if h == g:
            return np.nan
    else:
        return np.nan
    n = 1
    angle = 0.0
    for _ in range(1024):
        f = he_face[h ^ 1]
        if f < 0:
            break
        u = he_to[h]
        h = he_next[h ^ 1]
        angle += _corner_angle(points, v, u, he_to[h])
        n += 1
        if _is_wall(he_face, locked_edge, h):
            break
    excess: float = n - 1 - angle / (np.pi / 3.0)
    return excess


@_inner
def _valence_excess(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_face: NDArray[np.int32],
                    locked_edge: NDArray[np.bool_], points: NDArray[np.float64], valence: NDArray[np.int64],
                    walled: NDArray[np.bool_], v: int, g: int) -> float:
    """How many edges ``v`` has beyond its ideal: the sector's excess (:func:`_sector_excess`) at
    a vertex with walls, valence − 6 elsewhere."""
    if walled[v]:
        excess: float = _sector_excess(he_to, he_next, he_face, locked_edge, points, v, g)
        if not np.isnan(excess):
            return excess
    return float(valence[v] - 6)


@kernel
def flip_edges(state: EditState, valence: NDArray[np.int64], walled: NDArray[np.bool_], min_cos: float, delaunay: bool,
               stats: NDArray[np.int64]) -> None:
    """Flip edges that bring their four vertices closer to their ideal valence.

    The deviation summed over the four is (valence − 6)² at a vertex without feature or
    boundary edges (Botsch & Kobbelt 2004), and at a vertex with some, the deviation of each
    sector (the fan between two of them) from θ/60° triangles (:func:`_sector_excess`):
    on a straight boundary that is Botsch & Kobbelt's target 4.  Ties are flipped when the edge
    is not locally Delaunay; with ``delaunay`` every edge that is not locally Delaunay is
    flipped, whatever the valences (the final sweep).  One sweep over the edges; the editing
    core's :func:`~meshforge.editing.is_flip_ok` refuses feature (locked) and boundary edges and
    flips that would duplicate an edge.  ``valence`` and ``walled`` are scratch arrays (one per
    vertex slot), filled here (valence, and whether a vertex has a feature or boundary edge) and
    kept up to date by each flip.  ``stats[0]`` counts the flips.  A flip is refused when the
    new pair would fold more than the old one beyond acos(``min_cos``) (:func:`_flip_keeps_side`).
    """
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    locked_edge, vertex_deleted = state.locked_edge, state.vertex_deleted
    for v in range(state.counts[VERTEX_SLOTS]):
        if not vertex_deleted[v]:
            valence[v], walled[v] = _valence_and_boundary(he_next, he_face, vertex_he, v)
            walled[v] = walled[v] or _feature_degree(he_next, vertex_he, locked_edge, v) > 0
    n_edges = state.counts[EDGE_SLOTS]
    for e in range(n_edges):
        if not is_flip_ok(state, e):
            continue
        h0 = 2 * e
        h1 = h0 + 1
        a = he_to[h0]
        b = he_to[h1]
        c = he_to[he_next[h0]]
        d = he_to[he_next[h1]]
        if delaunay:
            if not _opposite_angles_exceed_pi(points, a, b, c, d):
                continue
        else:
            # The half-edges leaving a, b, c, d inside the pair: the sectors the flip changes.
            gc = he_next[he_next[h0]]
            gd = he_next[he_next[h1]]
            args = (he_to, he_next, he_face, locked_edge, points, valence, walled)
            ea = _valence_excess(*args, a, h1)
            eb = _valence_excess(*args, b, h0)
            ec = _valence_excess(*args, c, gc)
            ed = _valence_excess(*args, d, gd)
            # The flip takes an edge from a and b and gives one to c and d.
            before = ea * ea + eb * eb + ec * ec + ed * ed
            after = (ea - 1) ** 2 + (eb - 1) ** 2 + (ec + 1) ** 2 + (ed + 1) ** 2
            if after > before + 1e-9 or (after >= before - 1e-9 and not _opposite_angles_exceed_pi(points, a, b, c, d)):
                continue
        # A new triangle between two feature sides would span the feature line at their common
        # corner: flat once that corner slides onto the line.
        if _spans_two_features(he_next, locked_edge, e):
            continue
        if not _flip_keeps_side(points, a, b, c, d, min_cos):
            continue
        flip(state, e)
        valence[a] -= 1
        valence[b] -= 1
        valence[c] += 1
        valence[d] += 1
        stats[0] += 1


# ---------------------------------------------------------------------- clean-up of small angles
@_inner
def _min_angle(points: NDArray[np.float64], a: int, b: int, c: int) -> float:
    angle: float = triangle_min_angle(points[a, 0], points[a, 1], points[a, 2], points[b, 0], points[b, 1],
                                      points[b, 2], points[c, 0], points[c, 1], points[c, 2])
    return angle


@_inner
def _spans_two_features(he_next: NDArray[np.int32], locked_edge: NDArray[np.bool_], e: int) -> bool:
    """Flipping ``e`` would make a triangle out of two feature sides (it would span the line)."""
    g1 = he_next[2 * e]
    g2 = he_next[2 * e + 1]
    spans: bool = (locked_edge[g1 >> 1] and locked_edge[he_next[g2] >> 1]) or \
        (locked_edge[g2 >> 1] and locked_edge[he_next[g1] >> 1])
    return spans


@_inner
def _best_flip(state: EditState, f: int, angle: float, flip_cos: float) -> int:
    """The edge of face ``f`` whose flip raises the smallest angle of its two triangles the most
    (−1 if none does); ``angle`` is f's smallest angle."""
    he_to, he_next, he_face, points = state.he_to, state.he_next, state.he_face, state.points
    best = -1
    best_gain = 1e-9
    g = state.face_he[f]
    for _ in range(3):
        e = g >> 1
        g = he_next[g]
        if not is_flip_ok(state, e) or _spans_two_features(he_next, state.locked_edge, e):
            continue
        h0 = 2 * e
        h1 = h0 + 1
        a, b = he_to[h0], he_to[h1]
        c, d = he_to[he_next[h0]], he_to[he_next[h1]]
        other = he_face[h1] if he_face[h0] == f else he_face[h0]
        before = min(angle, face_quality(state, other)[0])
        after = min(_min_angle(points, a, c, d), _min_angle(points, c, b, d))
        if after - before > best_gain and _flip_keeps_side(points, a, b, c, d, flip_cos):
            best = e
            best_gain = after - before
    return best


@_inner
def _best_collapse(state: EditState, sizing: NDArray[np.float64], f: int, min_cos: float, longest: float,
                   p: NDArray[np.float64], q: NDArray[np.float64], saved: NDArray[np.int64]) -> int:
    """The half-edge of face ``f`` whose collapse (every guard of :func:`_collapse_allowed`) raises the
    smallest angle around its two ends the most (−1 if none does); its kept point into ``p``."""
    he_to, he_next = state.he_to, state.he_next
    best = -1
    best_gain = 1e-9
    g = state.face_he[f]
    for _ in range(3):
        for side in range(2):
            h = g ^ side
            v0 = he_to[h ^ 1]
            v1 = he_to[h]
            size = min(sizing[v0], sizing[v1])
            _collapse_point(state, h, q)
            if not _collapse_allowed(state, h, q, (longest * size) ** 2, min_cos, saved):
                continue
            before = min(vertex_quality(state, v0)[0], vertex_quality(state, v1)[0])
            gain = collapse_quality(state, h, q)[0] - before
            if gain > best_gain:
                best = h
                best_gain = gain
                for k in range(3):
                    p[k] = q[k]
        g = he_next[g]
    return best


@_inner
def _split_gain(state: EditState, e: int, p: NDArray[np.float64]) -> float:
    """How much splitting ``e`` at ``p`` raises the smallest angle of the triangles beside it."""
    he_to, he_next, he_face, points = state.he_to, state.he_next, state.he_face, state.points
    before = np.inf
    after = np.inf
    for h in (2 * e, 2 * e + 1):
        if he_face[h] < 0:
            continue
        a = he_to[h ^ 1]
        b = he_to[h]
        c = he_to[he_next[h]]
        before = min(before, _min_angle(points, a, b, c))
        for u, w in ((a, c), (c, b)):
            after = min(after, triangle_min_angle(p[0], p[1], p[2], points[u, 0], points[u, 1], points[u, 2],
                                                  points[w, 0], points[w, 1], points[w, 2]))
    gain: float = after - before
    return gain


@_inner
def _ring_min_angle(state: EditState, v: int, p: NDArray[np.float64]) -> float:
    """The smallest angle of the triangles around ``v`` with ``v`` placed at ``p`` (−1 when that
    turns a triangle over: its normal against the one it has now)."""
    he_to, he_next, he_face, points = state.he_to, state.he_next, state.he_face, state.points
    best = np.inf
    h0 = state.vertex_he[v]
    h = h0
    while True:
        if he_face[h] >= 0:
            b = he_to[h]
            c = he_to[he_next[h]]
            nx, ny, nz, _ = _normal(points, v, b, c)
            ux, uy, uz = points[b, 0] - p[0], points[b, 1] - p[1], points[b, 2] - p[2]
            wx, wy, wz = points[c, 0] - p[0], points[c, 1] - p[1], points[c, 2] - p[2]
            if nx * (uy * wz - uz * wy) + ny * (uz * wx - ux * wz) + nz * (ux * wy - uy * wx) <= 0.0:
                return -1.0
            best = min(best, triangle_min_angle(p[0], p[1], p[2], points[b, 0], points[b, 1], points[b, 2],
                                                points[c, 0], points[c, 1], points[c, 2]))
        h = he_next[h ^ 1]
        if h == h0:
            return best


@_inner
def _add_apex(points: NDArray[np.float64], v: int, b: int, c: int, p: NDArray[np.float64]) -> bool:
    """``p`` += the apex of the equilateral triangle on b–c in the plane of (v, b, c), on v's side
    (False when that triangle has no area)."""
    ex, ey, ez = points[c, 0] - points[b, 0], points[c, 1] - points[b, 1], points[c, 2] - points[b, 2]
    mx, my, mz = 0.5 * (points[b, 0] + points[c, 0]), 0.5 * (points[b, 1] + points[c, 1]), \
        0.5 * (points[b, 2] + points[c, 2])
    # The direction in the face's plane, perpendicular to b–c, toward v.
    wx, wy, wz = points[v, 0] - mx, points[v, 1] - my, points[v, 2] - mz
    e2 = ex * ex + ey * ey + ez * ez
    if not e2 > 0.0:
        return False
    s = (wx * ex + wy * ey + wz * ez) / e2
    wx, wy, wz = wx - s * ex, wy - s * ey, wz - s * ez
    w = np.sqrt(wx * wx + wy * wy + wz * wz)
    if not w > 0.0:
        return False
    height = 0.5 * np.sqrt(3.0 * e2) / w
    p[0] += mx + height * wx
    p[1] += my + height * wy
    p[2] += mz + height * wz
    return True


@_inner
def _equilateral_apexes(state: EditState, v: int, p: NDArray[np.float64]) -> bool:
    """``p`` ← the mean over the faces (v, b, c) around ``v`` of the apex of the equilateral
    triangle on b–c, in the face's plane on v's side (False when a face has no area)."""
    he_to, he_next, he_face = state.he_to, state.he_next, state.he_face
    for k in range(3):
        p[k] = 0.0
    count = 0
    g0 = state.vertex_he[v]
    g = g0
    while True:
        if he_face[g] >= 0:
            if not _add_apex(state.points, v, he_to[g], he_to[he_next[g]], p):
                return False
            count += 1
        g = he_next[g ^ 1]
        if g == g0:
            break
    if count == 0:
        return False
    for k in range(3):
        p[k] /= count
    return True


@_inner
def _better_move(state: EditState, v: int, q: NDArray[np.float64], now: float, best_gain: float,
                 p: NDArray[np.float64]) -> float:
    """The gain in the smallest angle around ``v`` (``now``) of moving it to ``q`` if it exceeds
    ``best_gain`` (then ``q`` is copied into ``p``), else ``best_gain``."""
    gain: float = _ring_min_angle(state, v, q) - now
    if gain > best_gain:
        for k in range(3):
            p[k] = q[k]
        return gain
    return best_gain


@_inner
def _best_move(state: EditState, f: int, p: NDArray[np.float64], q: NDArray[np.float64]) -> int:
    """The corner of face ``f`` whose move raises the smallest angle around it the most (−1 if
    none does), its new position into ``p``: a vertex off the features goes to
    :func:`_equilateral_apexes`, a vertex on a feature line slides :data:`SLIDE_STEPS` of the way
    toward either feature neighbour; corners stay."""
    he_to, he_next, vertex_he, locked_edge = state.he_to, state.he_next, state.vertex_he, state.locked_edge
    best = -1
    best_gain = 1e-9
    g = state.face_he[f]
    for _ in range(3):
        v = he_to[g]
        g = he_next[g]
        if state.locked_vertex[v]:
            continue
        now = _ring_min_angle(state, v, state.points[v])
        degree = _feature_degree(he_next, vertex_he, locked_edge, v)
        gain = best_gain
        if degree == 0:
            if _equilateral_apexes(state, v, q):
                gain = _better_move(state, v, q, now, gain, p)
        elif degree == 2:
            # Slide along the line: a few steps toward either feature neighbour.
            h0 = vertex_he[v]
            h = h0
            while True:
                if locked_edge[h >> 1]:
                    w = he_to[h]
                    for step in SLIDE_STEPS:
                        for k in range(3):
                            q[k] = state.points[v, k] + step * (state.points[w, k] - state.points[v, k])
                        gain = _better_move(state, v, q, now, gain, p)
                h = he_next[h ^ 1]
                if h == h0:
                    break
        if gain > best_gain:
            best = v
            best_gain = gain
    return best


@kernel
def improve_small_angles(state: EditState, sizing: NDArray[np.float64], min_angle: float, min_cos: float,
                         flip_cos: float, longest_edge: float, touched: NDArray[np.bool_], splits: NDArray[np.int64],
                         collapses: NDArray[np.int64], flips: NDArray[np.int64]) -> int:
    """One sweep over the faces with a corner angle below ``min_angle`` (radians), each improved
    locally by the first of these that raises the smallest angle where it acts:

    1. flip the edge of the face that raises the smallest angle of its pair the most (the flip
       pass's guards: no feature edge, no triangle spanning a feature line, no fold);
    2. collapse the edge that raises the smallest angle around its two ends the most, with the
       collapse pass's guards (link condition, features, no fold) but edges of up to
       ``longest_edge`` · L at the kept vertex;
    3. move a corner of the face: one off the features to the mean of the apexes of the
       equilateral triangles on its ring edges, one on a feature line 5 % or 10 % of the way
       toward either feature neighbour (the caller projects it back onto the line); the move
       that raises the smallest angle around it the most, if one does without turning a
       triangle over;
    4. split the face's longest edge at its midpoint (not a boundary edge).

    Returns the number of operations.  Moved and new vertices are off the input until the
    caller projects them: ``touched[v]`` is set for each (the kept vertex of a collapse too)."""
    he_to, he_next, points, face_deleted, counts = state.he_to, state.he_next, state.points, state.face_deleted, \
        state.counts
    p = np.empty(3)
    q = np.empty(3)
    saved = np.empty(2, np.int64)
    done = 0
    n_faces = counts[FACE_SLOTS]
    for f in range(n_faces):
        if face_deleted[f]:
            continue
        angle = face_quality(state, f)[0]
        if not angle < min_angle:
            continue
        e = _best_flip(state, f, angle, flip_cos)
        if e >= 0:
            flip(state, e)
            flips[0] += 1
            done += 1
            continue
        h = _best_collapse(state, sizing, f, min_cos, longest_edge, p, q, saved)
        if h >= 0:
            touched[he_to[h]] = True
            _collapse_into(state, sizing, h, p)
            collapses[0] += 1
            done += 1
            continue
        v = _best_move(state, f, p, q)
        if v >= 0:
            for k in range(3):
                points[v, k] = p[k]
            touched[v] = True
            done += 1
            continue
        g = state.face_he[f]
        longest = -1
        length2 = 0.0
        for _ in range(3):
            d2 = _distance2(points, he_to[g], he_to[g ^ 1])
            if d2 > length2:
                length2 = d2
                longest = g >> 1
            g = he_next[g]
        a = he_to[2 * longest + 1]
        b = he_to[2 * longest]
        for k in range(3):
            p[k] = 0.5 * (points[a, k] + points[b, k])
        if min(state.he_face[2 * longest], state.he_face[2 * longest + 1]) >= 0 and \
                _split_gain(state, longest, p) > 1e-9:
            v = split_edge(state, longest, p)
            if v == NO_CAPACITY:
                return done
            if v >= 0:
                sizing[v] = 0.5 * (sizing[a] + sizing[b])
                touched[v] = True
                splits[0] += 1
                done += 1
    return done


# ---------------------------------------------------------------------- relaxation
@kernel
def tangential_relaxation(state: EditState, uniform: bool, degree: NDArray[np.int32], target: NDArray[np.float64],
                          moved: NDArray[np.bool_]) -> None:
    """Jacobi step of tangential relaxation: ``target[v]`` ← where v moves; ``moved[v]`` says whether it does.

    A vertex off the features goes to c projected into its tangent plane: p + (I − n nᵀ)(c − p),
    n the area-weighted face normal; c is the barycenter of its neighbours with ``uniform``
    (Botsch & Kobbelt 2004), else the area-weighted centroid of its faces (Dunyach et al. 2013).
    A vertex beside a feature line (a neighbour with ``degree`` > 0 feature edges) takes the
    area-weighted centroid in both cases: where the row beside a line holds one vertex fewer than
    the line, a row vertex has three line neighbours, and their barycenter pulls it down onto
    the line (right triangles with a 25° angle along fandisk's creases); the centroid of its
    faces keeps it at the height of an equilateral triangle.  A vertex on two feature edges goes to the midpoint m of its two feature neighbours
    along the feature's tangent t = (b − a)/|b − a|: p + t tᵀ(m − p).  Corners (locked) stay;
    a vertex whose faces have no area (or no tangent) stays.  Positions are written by the
    caller, after projection.
    """
    he_to, he_next, he_face, vertex_he, points = state.he_to, state.he_next, state.he_face, state.vertex_he, \
        state.points
    locked_vertex, locked_edge, vertex_deleted = state.locked_vertex, state.locked_edge, state.vertex_deleted
    n_v = state.counts[VERTEX_SLOTS]
    for v in range(n_v):
        moved[v] = False
        if vertex_deleted[v] or locked_vertex[v]:
            continue
        h0 = vertex_he[v]
        if h0 < 0:
            continue
        px, py, pz = points[v, 0], points[v, 1], points[v, 2]
        # Feature neighbours, centroid and normal in one walk around v.
        fa = -1
        fb = -1
        n_feature = 0
        cx = cy = cz = 0.0
        nx = ny = nz = 0.0
        weight = 0.0
        cu_x = cu_y = cu_z = 0.0
        count = 0.0
        beside_line = False
        h = h0
        while True:
            if locked_edge[h >> 1]:
                if n_feature == 0:
                    fa = he_to[h]
                else:
                    fb = he_to[h]
                n_feature += 1
            if he_face[h] >= 0:
                b = he_to[h]
                c = he_to[he_next[h]]
                ux, uy, uz = points[b, 0] - px, points[b, 1] - py, points[b, 2] - pz
                wx, wy, wz = points[c, 0] - px, points[c, 1] - py, points[c, 2] - pz
                sx, sy, sz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
                area = 0.5 * np.sqrt(sx * sx + sy * sy + sz * sz)
                nx += sx
                ny += sy
                nz += sz
                cx += area * (px + points[b, 0] + points[c, 0]) / 3.0
                cy += area * (py + points[b, 1] + points[c, 1]) / 3.0
                cz += area * (pz + points[b, 2] + points[c, 2]) / 3.0
                weight += area
            w = he_to[h]
            cu_x += points[w, 0]
            cu_y += points[w, 1]
            cu_z += points[w, 2]
            count += 1.0
            beside_line = beside_line or degree[w] > 0
            h = he_next[h ^ 1]
            if h == h0:
                break
        if n_feature == 2:
            tx = points[fb, 0] - points[fa, 0]
            ty = points[fb, 1] - points[fa, 1]
            tz = points[fb, 2] - points[fa, 2]
            length2 = tx * tx + ty * ty + tz * tz
            if not length2 > 0.0:
                continue
            mx = 0.5 * (points[fa, 0] + points[fb, 0]) - px
            my = 0.5 * (points[fa, 1] + points[fb, 1]) - py
            mz = 0.5 * (points[fa, 2] + points[fb, 2]) - pz
            s = (tx * mx + ty * my + tz * mz) / length2
            target[v, 0] = px + s * tx
            target[v, 1] = py + s * ty
            target[v, 2] = pz + s * tz
            moved[v] = True
            continue
        if n_feature != 0:
            continue
        if uniform and not beside_line:
            cx, cy, cz, weight = cu_x, cu_y, cu_z, count
        norm = np.sqrt(nx * nx + ny * ny + nz * nz)
        if not (weight > 0.0 and norm > 0.0):
            continue
        nx /= norm
        ny /= norm
        nz /= norm
        ux = cx / weight - px
        uy = cy / weight - py
        uz = cz / weight - pz
        s = ux * nx + uy * ny + uz * nz
        target[v, 0] = px + ux - s * nx
        target[v, 1] = py + uy - s * ny
        target[v, 2] = pz + uz - s * nz
        moved[v] = True


@kernel
def feature_degrees(state: EditState, out: NDArray[np.int32]) -> None:
    """``out[v]`` ← the number of feature (locked) edges at each live vertex (−1 for deleted or isolated)."""
    he_next, vertex_he, locked_edge, vertex_deleted = state.he_next, state.vertex_he, state.locked_edge, \
        state.vertex_deleted
    for v in range(state.counts[VERTEX_SLOTS]):
        if vertex_deleted[v] or vertex_he[v] < 0:
            out[v] = -1
        else:
            out[v] = _feature_degree(he_next, vertex_he, locked_edge, v)


@kernel
def revert_folds(state: EditState, old: NDArray[np.float64], reference: NDArray[np.float64]) -> int:
    """Put back the old positions (``old``) of the corners of every face that the relaxation and
    projection folded: turned by 90° or more against its old normal, or turned against the input —
    its normal n has a negative dot product with r = Σ ``reference`` over its corners (the input's
    normal at each corner's projection; zero rows for corners without one) and a smaller cosine
    with r than before the move.  Returns how many faces that was.

    Relaxation moves each vertex toward its neighbours' centroid and projection snaps it onto the
    input: on a coarse or noisy input the two can fold a face over.  The caller repeats until no
    face folds (each round only restores positions, so a few rounds settle it; a face that was
    against the input before the move already is left to the other passes)."""
    he_to, he_next, face_he, face_deleted, points = state.he_to, state.he_next, state.face_he, state.face_deleted, \
        state.points
    folded = 0
    for f in range(state.counts[2]):
        if face_deleted[f]:
            continue
        h = face_he[f]
        a = he_to[h]
        b = he_to[he_next[h]]
        c = he_to[he_next[he_next[h]]]
        ux, uy, uz = old[b, 0] - old[a, 0], old[b, 1] - old[a, 1], old[b, 2] - old[a, 2]
        wx, wy, wz = old[c, 0] - old[a, 0], old[c, 1] - old[a, 1], old[c, 2] - old[a, 2]
        nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        ux, uy, uz = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
        wx, wy, wz = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
        mx, my, mz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        n2 = nx * nx + ny * ny + nz * nz
        if not (n2 > 0.0):
            continue  # degenerate before: no side to keep
        rx = reference[a, 0] + reference[b, 0] + reference[c, 0]
        ry = reference[a, 1] + reference[b, 1] + reference[c, 1]
        rz = reference[a, 2] + reference[b, 2] + reference[c, 2]
        along = rx * mx + ry * my + rz * mz
        if nx * mx + ny * my + nz * mz > 0.0:
            if along >= 0.0:
                continue
            # cos(n_new, r) ≥ cos(n_old, r): turned against the input before the move already,
            # and not further — not this move's fold (putting it back would change nothing).
            if along * np.sqrt(n2) >= (rx * nx + ry * ny + rz * nz) * np.sqrt(mx * mx + my * my + mz * mz):
                continue
        folded += 1
        for v in (a, b, c):
            for k in range(3):
                points[v, k] = old[v, k]
    return folded
