"""Vertex decimation (Schroeder, Zarge & Lorensen 1992): remove vertices, re-triangulate each hole.

>>> import meshforge as mf
>>> from meshforge.decimation._vertex_removal import vertex_decimation
>>> coarse, result = vertex_decimation(mf.shapes.icosphere(4), ratio=0.1)
>>> result.reached, coarse.n_faces
(True, 512)

Every vertex is classified from its loop of neighbours (simple, boundary, interior edge,
corner, complex) and gets the paper's error:

- simple (a closed fan, no feature edge): d = |N · (v − x̄)|, the distance to the *average
  plane* of its triangles, N = Σ Aᵢnᵢ / |Σ Aᵢnᵢ| and x̄ = Σ Aᵢcᵢ / Σ Aᵢ (triangle areas Aᵢ,
  unit normals nᵢ, centroids cᵢ);
- boundary (a half fan) and interior edge (exactly two feature edges): the distance from v to
  the line through its two boundary (feature) neighbours;
- corner (one, or three or more feature edges; a boundary vertex with a feature edge) and
  complex (refused by the editing core's ``is_remove_vertex_ok``): never removed.

Instead of the paper's passes over all vertices with a growing threshold, the cheapest vertex
is removed first (an indexed min-heap, :mod:`._heap`).  Its hole is triangulated by *recursive
loop splitting*: a split line joins two non-neighbouring loop vertices; its split plane
contains the line and is perpendicular to the average plane; a split is valid when the two
halves of the loop lie strictly on either side of the plane (on the side their orientation
requires), and the best split maximises the aspect ratio min distance of the loop vertices to
the split plane / split length.  Each half is split again until triangles remain.  The hole of
an interior-edge vertex is split first along its feature line, which then runs through the new
edge.  A removal is refused when no split is valid, when a split edge exists already (it would
make the surface non-manifold), or when a new triangle's normal turns by more than
``max_normal_angle`` from the average plane's normal (or is degenerate).  The loop vertices
are then re-costed.

Everything runs in numba kernels over the editable half-edge state of
:mod:`meshforge.editing` (``remove_vertex`` leaves the hole as one polygon,
``insert_diagonal`` cuts it); a boundary vertex with a single triangle (an ear) is removed by
``collapse`` along its boundary edge, which is the same change.  ``docs/vertex_decimation.md``
has the details and the benchmark.

W. J. Schroeder, J. A. Zarge, W. E. Lorensen, "Decimation of triangle meshes", SIGGRAPH 92,
Computer Graphics 26(2), pp. 65–70.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ..editing import (
    DEGENERATE_AREA,
    LIVE_FACES,
    VERTEX_SLOTS,
    EditableMesh,
    collapse,
    find_halfedge,
    has_room,
    hole_start,
    insert_diagonal,
    is_collapse_ok,
    is_remove_vertex_ok,
    remove_vertex,
)
from ..mesh import Mesh
from ._engine import STOP_CHUNK, STOP_EXHAUSTED, STOP_MAX_ERROR, STOP_TARGET
from ._heap import entry_of, heap_build, heap_pop, heap_remove, heap_set, item_of
from ._targets import check_triangles, face_target, sharp_edges
from ..errors import ParameterError

if TYPE_CHECKING:
    from ..editing import EditState
    from . import DecimationResult

__all__ = ["MAX_LOOP", "VERTEX_CLASSES", "precompile_tour", "vertex_decimation"]

_inner = kernel(inner=True, refcount=False)
# Entry kernels (``meshforge precompile``'s tour reaches each of them).
_entry = kernel

# Vertex classes (Schroeder et al. 1992, Fig. 2).
SIMPLE = 0
BOUNDARY = 1
INTERIOR_EDGE = 2
CORNER = 3
COMPLEX = 4
VERTEX_CLASSES = {SIMPLE: "simple", BOUNDARY: "boundary", INTERIOR_EDGE: "interior edge", CORNER: "corner",
                  COMPLEX: "complex"}

MAX_LOOP = 64
"""A vertex with more neighbours is not removed (the loop splitting costs O(n³) per level; the
paper's implementation caps the degree too).  Counted as ``refused_valence``."""

FLAT_NORMAL = 1e-12
"""The average plane is undefined (the vertex is not removed) when |Σ Aᵢnᵢ| ≤ this × Σ Aᵢ."""

SPLIT_TOLERANCE = 1e-9
"""A loop vertex closer to the split plane than this × the split length counts as on it, which
makes the split invalid (its triangle would be degenerate in the average plane)."""

# Stop reasons.
# (the edge-collapse engine's codes, and one of its own)
STOP_NO_CAPACITY = 4
STOP_NAMES = {STOP_TARGET: "target reached", STOP_MAX_ERROR: "max_error reached",
              STOP_EXHAUSTED: "no valid removal left", STOP_CHUNK: "paused", STOP_NO_CAPACITY: "needs room"}

# Float parameters.
P_MIN_COS = 0
P_MAX_COST = 1
N_FLOAT_PARAMS = 2
# Integer parameters.
I_TARGET_FACES = 0
N_INT_PARAMS = 1
# Statistics (int64 out array).
S_STATUS = 0
S_REMOVED = 1
S_POPPED = 2
S_REFUSED_TOPOLOGY = 3
S_REFUSED_NORMAL = 4
S_REFUSED_SPLIT = 5
S_REFUSED_LOOP = 6
S_HEAP_SIZE = 7
N_STATS = 8

# Outcomes of planning a triangulation.
_PLANNED = 0
_NO_SPLIT = 1
_EDGE_EXISTS = 2
_FOLDS = 3

_ROOM = 1.75
"""Edge and face slots reserved per face to remove: an interior removal of a valence-n vertex takes
2 faces and adds n − 3 edges and faces (3 on average)."""
_GROWTH = 0.5
"""When the triangulations run out of edge or face slots, grow by this fraction of the capacity."""


def vertex_decimation(mesh: Mesh, *, target_faces: int | None = None, ratio: float | None = None,
                      max_error: float | None = None, keep_boundary: bool = False, feature_angle: float | None = None,
                      max_normal_angle: float = 90.0,
                      progress: Callable[[int], object] | None = None) -> tuple[Mesh, DecimationResult]:
    """Simplify a triangle mesh by vertex removal (Schroeder, Zarge & Lorensen 1992), cheapest first.

    A vertex's error is its distance to the average plane of its triangles, or, on the
    boundary and on a feature line, to the line through its two boundary or feature
    neighbours (see the module docstring).  The cheapest vertex is removed and its hole
    re-triangulated by recursive loop splitting; vertices never move, so the result is a
    subset of the input's vertices.

    Parameters
    ----------
    mesh : Mesh
        An oriented manifold triangle mesh (boundaries allowed); not changed.
    target_faces : int, optional
        Stop when at most this many faces are left (an interior removal takes two faces, a
        boundary one one).
    ratio : float, optional
        ``target_faces = round(ratio × faces)``, 0 < ratio ≤ 1 (give one of the two).
    max_error : float, optional
        Stop before the first removal whose error (length units) exceeds this.  The error is
        the paper's local distance to the current surface, not a bound on the distance to the
        input.  Alone, it decimates as far as the bound allows; with a target, whichever comes
        first.
    keep_boundary : bool, default False
        Never remove boundary vertices (the boundary stays exactly where it is).
    feature_angle : float, optional
        Degrees: edges whose faces meet at a larger angle are feature edges.  A vertex on two
        feature edges is an interior-edge vertex (measured to its feature line, which stays in
        the mesh through the new edge between its feature neighbours); a vertex on one, or on
        three or more, is a corner and stays.  None: no feature edges.
    max_normal_angle : float, default 90
        Degrees a new triangle's normal may deviate from the average plane's normal (90: no
        flipped faces); degenerate triangles are refused too.
    progress : callable, optional
        Called as ``progress(faces_now)`` about every 1 % of the work.

    Returns
    -------
    (Mesh, DecimationResult)
        The simplified mesh and what was done (``cost="vertex-removal"``; ``collapses`` counts
        the vertices removed; ``refused_topology``: the editing core's guard or an existing
        split edge; ``refused_normal_flip``: a new triangle turned or degenerate;
        ``refused_quality``: no valid split plane; ``refused_valence``: more than
        :data:`MAX_LOOP` neighbours; ``max_cost`` and ``max_error``: the largest error of a
        removal done).  Vertex attributes of the kept vertices are kept; a new triangle copies
        the face attributes of one of the triangles it replaces.

    Raises
    ------
    NotTriangleMeshError
        For polygon faces (triangulate first).
    NonManifoldError
        (and subclasses) when the faces are not an oriented manifold; run `meshforge repair`.
    ValueError
        For bad parameters.
    """
    from . import DecimationResult  # here: the package imports this module

    start = time.perf_counter()
    if not isinstance(mesh, Mesh):
        raise TypeError(f"vertex_decimation expects a meshforge Mesh, got {type(mesh).__name__}")
    if target_faces is not None and ratio is not None:
        raise ParameterError("give target_faces or ratio, not both")
    if target_faces is None and ratio is None and max_error is None:
        raise ParameterError("give target_faces, ratio or max_error")
    check_triangles(mesh, "vertex decimation")
    n_faces = mesh.n_faces
    target = face_target(n_faces, target_faces=target_faces, ratio=ratio, max_error=max_error,
                         max_normal_angle=max_normal_angle)
    if feature_angle is not None and not 0.0 <= float(feature_angle) <= 180.0:
        raise ParameterError(f"feature_angle must be in [0, 180] degrees, got {feature_angle}")

    room = int(_ROOM * max(n_faces - target, 0)) + 16
    em = EditableMesh.from_mesh(mesh, extra_faces=room, extra_edges=room)  # raises NonManifoldError
    if keep_boundary:
        em.lock_boundary()
    feature = np.zeros(len(em.state.edge_deleted), np.bool_)
    if feature_angle is not None and n_faces:
        feature[:em.edge_slots] = sharp_edges(em, mesh, float(feature_angle))

    n_v = em.vertex_slots
    cur = np.full(n_v, np.inf)
    heap = np.zeros(max(n_v, 1), np.uint64)
    pos = np.full(n_v, -1, np.int32)
    f32 = np.zeros(1, np.float32)
    u32 = f32.view(np.uint32)
    stats = np.zeros(N_STATS, np.int64)
    max_cost_done = np.zeros(1)
    fparams = np.zeros(N_FLOAT_PARAMS)
    fparams[P_MIN_COS] = math.cos(math.radians(float(max_normal_angle)))
    fparams[P_MAX_COST] = np.inf if max_error is None else float(max_error)
    iparams = np.zeros(N_INT_PARAMS, np.int64)
    iparams[I_TARGET_FACES] = target

    init_vertex_removal(em.state, feature, cur, heap, pos, f32, u32, stats)
    chunk = np.iinfo(np.int64).max if progress is None else max(1, (n_faces - target) // 200)
    while True:
        run_vertex_removal(em.state, fparams, iparams, feature, cur, heap, pos, f32, u32, stats, max_cost_done, chunk)
        status = int(stats[S_STATUS])
        if status == STOP_NO_CAPACITY:
            _, cap_e, cap_f = em.capacity
            em.reserve(0, max(MAX_LOOP, int(_GROWTH * cap_f)), max(MAX_LOOP, int(_GROWTH * cap_e)))
            grown = np.zeros(len(em.state.edge_deleted), np.bool_)
            grown[:len(feature)] = feature
            feature = grown
            continue
        if progress is not None:
            progress(em.n_faces)
        if status != STOP_CHUNK:
            break

    out, _, _ = em.compact()
    reached = status == STOP_TARGET or (status == STOP_MAX_ERROR and target_faces is None and ratio is None)
    worst = float(max_cost_done[0])
    result = DecimationResult(
        cost="vertex-removal",
        faces_before=n_faces, faces_after=out.n_faces,
        vertices_before=mesh.n_vertices, vertices_after=out.n_vertices,
        target_faces=target, reached=bool(reached), stop_reason=STOP_NAMES[status],
        collapses=int(stats[S_REMOVED]), candidates_popped=int(stats[S_POPPED]),
        refused_topology=int(stats[S_REFUSED_TOPOLOGY]), refused_normal_flip=int(stats[S_REFUSED_NORMAL]),
        refused_quality=int(stats[S_REFUSED_SPLIT]), refused_valence=int(stats[S_REFUSED_LOOP]),
        max_cost=worst, max_error=worst,
        seconds=time.perf_counter() - start,
    )
    return out, result


def precompile_tour() -> None:
    """Run the vertex-removal kernels once on tiny meshes (for ``meshforge precompile``)."""
    from ..shapes import grid, icosphere

    vertex_decimation(grid(4, 4), ratio=0.3, feature_angle=30.0)
    vertex_decimation(icosphere(1), target_faces=10, keep_boundary=True, progress=lambda faces: None)


# ---------------------------------------------------------------------- classification and error
@_inner
def _distance_to_line(points: NDArray[np.float64], v: int, a: int, b: int) -> float:
    """Distance from vertex v to the line through vertices a and b (inf when a and b coincide)."""
    dx, dy, dz = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
    wx, wy, wz = points[v, 0] - points[a, 0], points[v, 1] - points[a, 1], points[v, 2] - points[a, 2]
    length2 = dx * dx + dy * dy + dz * dz
    if not length2 > 0.0:
        return np.inf
    cx, cy, cz = dy * wz - dz * wy, dz * wx - dx * wz, dx * wy - dy * wx
    distance: float = np.sqrt((cx * cx + cy * cy + cz * cz) / length2)
    return distance


@_inner
def _classify(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_prev: NDArray[np.int32],
              he_face: NDArray[np.int32], vertex_he: NDArray[np.int32], points: NDArray[np.float64],
              locked_vertex: NDArray[np.bool_], locked_edge: NDArray[np.bool_], feature: NDArray[np.bool_],
              v: int) -> tuple[int, float, int, int, float, float, float]:
    """(class, error, a, b, nx, ny, nz) of vertex v (triangles around it).

    (a, b): the two boundary or feature neighbours whose line measures a boundary or
    interior-edge vertex (−1 otherwise); (nx, ny, nz): the unit normal of the average plane.
    A corner or complex vertex has error inf.
    """
    h0 = vertex_he[v]
    if h0 < 0 or locked_vertex[v]:
        return COMPLEX, np.inf, -1, -1, 0.0, 0.0, 0.0
    px, py, pz = points[v, 0], points[v, 1], points[v, 2]
    nx = ny = nz = 0.0
    cx = cy = cz = 0.0
    weight = 0.0
    n_feature = 0
    fa = -1
    fb = -1
    g = h0
    while True:
        e = g >> 1
        if locked_edge[e]:
            return COMPLEX, np.inf, -1, -1, 0.0, 0.0, 0.0
        if feature[e]:
            n_feature += 1
            if fa < 0:
                fa = he_to[g]
            else:
                fb = he_to[g]
        if he_face[g] >= 0:
            b = he_to[g]
            c = he_to[he_next[g]]
            ux, uy, uz = points[b, 0] - px, points[b, 1] - py, points[b, 2] - pz
            wx, wy, wz = points[c, 0] - px, points[c, 1] - py, points[c, 2] - pz
            tx, ty, tz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx  # 2 Aᵢ nᵢ
            nx += tx
            ny += ty
            nz += tz
            double_area = np.sqrt(tx * tx + ty * ty + tz * tz)
            weight += double_area
            cx += double_area * (px + points[b, 0] + points[c, 0])
            cy += double_area * (py + points[b, 1] + points[c, 1])
            cz += double_area * (pz + points[b, 2] + points[c, 2])
        g = he_next[g ^ 1]
        if g == h0:
            break
    length = np.sqrt(nx * nx + ny * ny + nz * nz)
    if not length > FLAT_NORMAL * weight:
        return COMPLEX, np.inf, -1, -1, 0.0, 0.0, 0.0
    nx, ny, nz = nx / length, ny / length, nz / length
    if he_face[h0] < 0:
        if n_feature > 0:
            return CORNER, np.inf, -1, -1, nx, ny, nz
        a = he_to[he_prev[h0] ^ 1]
        b = he_to[h0]
        return BOUNDARY, _distance_to_line(points, v, a, b), a, b, nx, ny, nz
    if n_feature == 0:
        third = 1.0 / 3.0
        d = nx * (px - third * cx / weight) + ny * (py - third * cy / weight) + nz * (pz - third * cz / weight)
        return SIMPLE, abs(d), -1, -1, nx, ny, nz
    if n_feature == 2:
        return INTERIOR_EDGE, _distance_to_line(points, v, fa, fb), fa, fb, nx, ny, nz
    return CORNER, np.inf, -1, -1, nx, ny, nz


@_inner
def _recost(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_prev: NDArray[np.int32],
            he_face: NDArray[np.int32], vertex_he: NDArray[np.int32], points: NDArray[np.float64],
            locked_vertex: NDArray[np.bool_], locked_edge: NDArray[np.bool_], feature: NDArray[np.bool_], v: int,
            cur: NDArray[np.float64], heap: NDArray[np.uint64], pos: NDArray[np.int32], size: int,
            f32: NDArray[np.float32], u32: NDArray[np.uint32]) -> int:
    """Re-classify vertex v and move (or insert, or remove) its heap entry; returns the new heap size."""
    _, error, _, _, _, _, _ = _classify(he_to, he_next, he_prev, he_face, vertex_he, points, locked_vertex,
                                        locked_edge, feature, v)
    if not error < np.inf:
        cur[v] = np.inf
        removed: int = heap_remove(heap, pos, size, v)
        return removed
    cur[v] = error
    new_size: int = heap_set(heap, pos, size, entry_of(error, v, f32, u32))
    return new_size


@_entry
def init_vertex_removal(state: EditState, feature: NDArray[np.bool_], cur: NDArray[np.float64],
                        heap: NDArray[np.uint64], pos: NDArray[np.int32], f32: NDArray[np.float32],
                        u32: NDArray[np.uint32], stats: NDArray[np.int64]) -> None:
    """Every vertex's class and error, and the heap of the removable ones."""
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, points = state.vertex_he, state.points
    locked_vertex, locked_edge = state.locked_vertex, state.locked_edge
    size = 0
    for v in range(state.counts[VERTEX_SLOTS]):
        cur[v] = np.inf
        if state.vertex_deleted[v]:
            continue
        _, error, _, _, _, _, _ = _classify(he_to, he_next, he_prev, he_face, vertex_he, points, locked_vertex,
                                            locked_edge, feature, v)
        if error < np.inf:
            cur[v] = error
            heap[size] = entry_of(error, v, f32, u32)
            size += 1
    heap_build(heap, pos, size)
    stats[S_HEAP_SIZE] = size


# ---------------------------------------------------------------------- recursive loop splitting
@_inner
def _split_aspect(points: NDArray[np.float64], ring: NDArray[np.int32], loop: NDArray[np.int32], o: int, m: int, i: int,
                  j: int, nx: float, ny: float, nz: float) -> float:
    """Aspect ratio of splitting the loop ``ring[loop[o:o + m]]`` between its corners i < j, or −1.

    The split plane holds corners i and j and the average-plane normal n: its normal is
    s = (x_j − x_i) × n.  The loop runs counter-clockwise around n, so the corners between i
    and j must lie on the positive side (s · (x − x_i) > 0) and the others on the negative
    side.  Returns min |s · (x − x_i)| / |x_j − x_i| over the other corners (the paper's
    aspect ratio), or −1 when a corner is on the wrong side or within ``SPLIT_TOLERANCE``.
    """
    a = ring[loop[o + i]]
    b = ring[loop[o + j]]
    ax, ay, az = points[a, 0], points[a, 1], points[a, 2]
    dx, dy, dz = points[b, 0] - ax, points[b, 1] - ay, points[b, 2] - az
    length = np.sqrt(dx * dx + dy * dy + dz * dz)
    sx, sy, sz = dy * nz - dz * ny, dz * nx - dx * nz, dx * ny - dy * nx
    s = np.sqrt(sx * sx + sy * sy + sz * sz)
    if not (length > 0.0 and s > 0.0):
        return -1.0
    tolerance = SPLIT_TOLERANCE * length
    nearest = np.inf
    for k in range(m):
        if k == i or k == j:
            continue
        w = ring[loop[o + k]]
        side = (sx * (points[w, 0] - ax) + sy * (points[w, 1] - ay) + sz * (points[w, 2] - az)) / s
        if i < k < j:
            if not side > tolerance:
                return -1.0
        elif not side < -tolerance:
            return -1.0
        nearest = min(nearest, abs(side))
    aspect: float = nearest / length
    return aspect


@_inner
def _triangle_folds(points: NDArray[np.float64], a: int, b: int, c: int, nx: float, ny: float, nz: float,
                    min_cos: float) -> bool:
    """Triangle (a, b, c) is degenerate or its normal deviates from n by more than acos(min_cos)."""
    ux, uy, uz = points[b, 0] - points[a, 0], points[b, 1] - points[a, 1], points[b, 2] - points[a, 2]
    wx, wy, wz = points[c, 0] - points[a, 0], points[c, 1] - points[a, 1], points[c, 2] - points[a, 2]
    tx, ty, tz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
    double_area = np.sqrt(tx * tx + ty * ty + tz * tz)
    ex, ey, ez = wx - ux, wy - uy, wz - uz
    longest = max(ux * ux + uy * uy + uz * uz, max(wx * wx + wy * wy + wz * wz, ex * ex + ey * ey + ez * ez))
    if double_area <= DEGENERATE_AREA * longest:
        return True
    folds: bool = tx * nx + ty * ny + tz * nz < min_cos * double_area
    return folds


@_inner
def _plan(state: EditState, ring: NDArray[np.int32], n: int, nx: float, ny: float, nz: float, forced_i: int,
          forced_j: int, min_cos: float, loop: NDArray[np.int32], offset: NDArray[np.int32], size: NDArray[np.int32],
          split_i: NDArray[np.int32], split_j: NDArray[np.int32]) -> tuple[int, int]:
    """Plan the triangulation of the hole ``ring[0:n]`` by recursive loop splitting; returns (outcome, loops).

    Loop k is ``ring[loop[offset[k]:offset[k] + size[k]]]``; a loop of more than three corners
    is split between its corners split_i[k] < split_j[k] into loops 2k' + 1 … (appended in
    order: the corners from split_i to split_j first, then the rest).  ``forced_i`` ≥ 0 forces
    the first split (an interior-edge vertex's feature line).  Nothing is changed in the mesh.
    """
    points = state.points
    for k in range(n):
        loop[k] = k
    offset[0] = 0
    size[0] = n
    n_loops = 1
    used = n
    k = 0
    while k < n_loops:
        m = size[k]
        o = offset[k]
        if m == 3:
            split_i[k] = -1
            if _triangle_folds(points, ring[loop[o]], ring[loop[o + 1]], ring[loop[o + 2]], nx, ny, nz, min_cos):
                return _FOLDS, n_loops
            k += 1
            continue
        best = 0.0
        bi = -1
        bj = -1
        blocked = False
        for i in range(m - 2):
            for j in range(i + 2, m):
                if i == 0 and j == m - 1:
                    continue  # neighbours along the loop
                if k == 0 and forced_i >= 0 and (i != forced_i or j != forced_j):
                    continue
                aspect = _split_aspect(points, ring, loop, o, m, i, j, nx, ny, nz)
                if aspect > best:
                    if find_halfedge(state, ring[loop[o + i]], ring[loop[o + j]]) >= 0:
                        blocked = True
                        continue
                    best = aspect
                    bi = i
                    bj = j
        if bi < 0:
            return (_EDGE_EXISTS if blocked else _NO_SPLIT), n_loops
        split_i[k] = bi
        split_j[k] = bj
        # The corners bi … bj, then bj … m − 1, 0 … bi.
        offset[n_loops] = used
        size[n_loops] = bj - bi + 1
        for t in range(bi, bj + 1):
            loop[used] = loop[o + t]
            used += 1
        offset[n_loops + 1] = used
        size[n_loops + 1] = m - (bj - bi) + 1
        for t in range(bj, m):
            loop[used] = loop[o + t]
            used += 1
        for t in range(bi + 1):
            loop[used] = loop[o + t]
            used += 1
        n_loops += 2
        k += 1
    return _PLANNED, n_loops


@_inner
def _apply(state: EditState, feature: NDArray[np.bool_], v: int, ring: NDArray[np.int32], n_loops: int,
           loop: NDArray[np.int32], offset: NDArray[np.int32], split_i: NDArray[np.int32], split_j: NDArray[np.int32],
           face_of: NDArray[np.int32], forced: bool) -> None:
    """Remove v and cut its hole along the planned splits (loops in plan order); the first split is a
    feature edge when ``forced``."""
    he_face = state.he_face
    face_of[0] = remove_vertex(state, v)
    child = 1
    for k in range(n_loops):
        if split_i[k] < 0:
            continue
        a = ring[loop[offset[k] + split_i[k]]]
        b = ring[loop[offset[k] + split_j[k]]]
        h = insert_diagonal(state, face_of[k], a, b)
        face_of[child] = he_face[h ^ 1]  # the corners from a on to b
        face_of[child + 1] = he_face[h]
        child += 2
        if k == 0 and forced:
            feature[h >> 1] = True


@_inner
def _gather(state: EditState, v: int, ring: NDArray[np.int32]) -> int:
    """The hole loop of v in order (``remove_vertex``'s corner order, triangles around v): its size, or −1
    when it exceeds ``len(ring)``."""
    he_to, he_prev, he_face = state.he_to, state.he_prev, state.he_face
    start = hole_start(state, v)
    g = start
    n = 0
    while True:
        if n >= len(ring):
            return -1
        ring[n] = he_to[g]
        n += 1
        g = he_prev[g] ^ 1
        if he_face[g] < 0 or g == start:
            break
    if he_face[g] < 0:
        if n >= len(ring):
            return -1
        ring[n] = he_to[g]
        n += 1
    return n


# ---------------------------------------------------------------------- the loop
@_entry
def run_vertex_removal(state: EditState, fparams: NDArray[np.float64], iparams: NDArray[np.int64],
                       feature: NDArray[np.bool_], cur: NDArray[np.float64], heap: NDArray[np.uint64],
                       pos: NDArray[np.int32], f32: NDArray[np.float32], u32: NDArray[np.uint32],
                       stats: NDArray[np.int64], max_cost_done: NDArray[np.float64], chunk: int) -> None:
    """Remove vertices until the target, the error bound, an empty heap, ``chunk`` removals (STOP_CHUNK) or a
    full state (STOP_NO_CAPACITY: the candidate goes back, grow and call again)."""
    he_to, he_next, he_prev, he_face = state.he_to, state.he_next, state.he_prev, state.he_face
    vertex_he, points, counts = state.vertex_he, state.points, state.counts
    locked_vertex, locked_edge = state.locked_vertex, state.locked_edge
    target = iparams[I_TARGET_FACES]
    min_cos = fparams[P_MIN_COS]
    max_cost = fparams[P_MAX_COST]
    ring = np.empty(MAX_LOOP, np.int32)
    loop = np.empty(MAX_LOOP * MAX_LOOP, np.int32)
    offset = np.empty(2 * MAX_LOOP, np.int32)
    size = np.empty(2 * MAX_LOOP, np.int32)
    split_i = np.empty(2 * MAX_LOOP, np.int32)
    split_j = np.empty(2 * MAX_LOOP, np.int32)
    face_of = np.empty(2 * MAX_LOOP, np.int32)
    heap_size = stats[S_HEAP_SIZE]
    done = 0
    status = STOP_EXHAUSTED
    while True:
        if counts[LIVE_FACES] <= target:
            status = STOP_TARGET
            break
        if done >= chunk:
            status = STOP_CHUNK
            break
        if heap_size == 0:
            status = STOP_EXHAUSTED
            break
        v = item_of(heap[0])
        c = cur[v]
        stats[S_POPPED] += 1
        if c > max_cost:
            status = STOP_MAX_ERROR  # left in the heap: a later call with a larger bound resumes
            break
        heap_size = heap_pop(heap, pos, heap_size)
        cur[v] = np.inf  # no entry until a removal next to it re-costs it
        kind, _, fa, fb, nx, ny, nz = _classify(he_to, he_next, he_prev, he_face, vertex_he, points, locked_vertex,
                                                locked_edge, feature, v)
        h0 = vertex_he[v]
        if kind == BOUNDARY and he_face[he_prev[h0] ^ 1] == he_face[h0 ^ 1]:
            # An ear (one triangle): collapsing its boundary edge v → a removes v and the triangle.
            g = hole_start(state, v)
            a = he_to[g]
            if not is_collapse_ok(state, g):
                stats[S_REFUSED_TOPOLOGY] += 1
                continue
            b = he_to[h0]
            collapse(state, g)
            ring[0] = a
            ring[1] = b
            n = 2
        else:
            if not is_remove_vertex_ok(state, v):
                stats[S_REFUSED_TOPOLOGY] += 1
                continue
            n = _gather(state, v, ring)
            if n < 0:
                stats[S_REFUSED_LOOP] += 1
                continue
            forced_i = -1
            forced_j = -1
            forced = False
            if kind == INTERIOR_EDGE:
                for t in range(n):
                    if ring[t] == fa or ring[t] == fb:
                        if forced_i < 0:
                            forced_i = t
                        else:
                            forced_j = t
                forced = forced_j - forced_i >= 2 and not (forced_i == 0 and forced_j == n - 1)
                if not forced:
                    forced_i = -1
                    forced_j = -1
            outcome, n_loops = _plan(state, ring, n, nx, ny, nz, forced_i, forced_j, min_cos, loop, offset, size,
                                     split_i, split_j)
            if outcome == _NO_SPLIT:
                stats[S_REFUSED_SPLIT] += 1
                continue
            if outcome == _EDGE_EXISTS:
                stats[S_REFUSED_TOPOLOGY] += 1
                continue
            if outcome == _FOLDS:
                stats[S_REFUSED_NORMAL] += 1
                continue
            if not has_room(state, 0, n - 3, n - 3):
                cur[v] = c  # put the candidate back and let Python grow the state
                heap_size = heap_set(heap, pos, heap_size, entry_of(c, v, f32, u32))
                status = STOP_NO_CAPACITY
                break
            _apply(state, feature, v, ring, n_loops, loop, offset, split_i, split_j, face_of, forced)
            if kind == INTERIOR_EDGE and not forced:
                # The feature neighbours were joined by a side of the hole: the feature line runs along it.
                feature[find_halfedge(state, fa, fb) >> 1] = True
        done += 1
        stats[S_REMOVED] += 1
        max_cost_done[0] = max(max_cost_done[0], c)
        for t in range(n):
            heap_size = _recost(he_to, he_next, he_prev, he_face, vertex_he, points, locked_vertex, locked_edge,
                                feature, ring[t], cur, heap, pos, heap_size, f32, u32)
    stats[S_HEAP_SIZE] = heap_size
    stats[S_STATUS] = status
