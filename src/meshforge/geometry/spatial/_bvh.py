"""The :class:`BVH` object: a bounding-volume hierarchy over a mesh's triangles and its batched queries."""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..._kernels import morton_codes
from ...errors import MeshError, ParameterError
from ...mesh import Mesh
from ._build import BINS, OK, _build_tree, _gather_corners, _gather_prims, _pack_nodes
from ._closest import _closest_points
from ._occupancy import INSIDE, MARK_BUDGET, NEAR, OUTSIDE, _components, _face_cells, _grid_contains, _mark_cells, _stops, grid_shape
from ._overlaps import _overlapping_pairs
from ._rays import _axis_crossings, _crossings, _first_hits
from ._wide import ROW, _collapse_wide
from ._winding import _fit_moments, _winding_numbers

__all__ = ["BVH", "PARALLEL_THRESHOLD", "RAY_PARALLEL_THRESHOLD"]

PARALLEL_THRESHOLD = 200_000
"""Batches of at least this many queries are split over threads (the kernels release the GIL)."""

PARALLEL_BUILD = 50_000
"""Meshes of at least this many triangles build their two top subtrees on two threads."""

RAY_PARALLEL_THRESHOLD = 10_000
"""The same for rays and ``contains`` (cheaper per query than a closest point, so threads pay sooner)."""

GRID_QUERIES = 10_000
"""``contains`` on a closed mesh makes its occupancy grid once this many points were asked about
(in one call or several): below, the plain axis rays cost less than making the grid."""

BOX_PAD = 1e-7
"""Ray-layout boxes are widened by this fraction of the mesh's bounding-box diagonal before they are
rounded outwards to float32: the sheared ray frame moves vertices by rounding, never by that much."""

_T = TypeVar("_T", bound=tuple[NDArray[Any], ...])

_Grid = tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.uint8], NDArray[np.int32], NDArray[np.int32],
              NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]
"""The occupancy grid of ``contains`` (``BVH._occupancy``)."""

_Moments = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
"""The far-field data of every node (``_winding._fit_moments``): normal, center, radius, first, second."""


class BVH:
    """A bounding-volume hierarchy over the triangles of ``mesh``.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh (``NotTriangleMeshError`` otherwise: call ``mesh.triangulate()``).
    leaf_size : int, default 4
        Most triangles in one leaf.

    Notes
    -----
    Use :meth:`BVH.of` to build the hierarchy once per mesh (it is cached on the mesh).
    Arrays (read-only): ``triangle_order`` (F,) maps sorted slots to face ids; ``node_box``
    (N, 6) is [min xyz, max xyz]; ``node_left`` / ``node_right`` (N,) are the children (−1 in
    leaves); ``node_start`` / ``node_count`` (N,) are the range of sorted slots of each node.
    """

    def __init__(self, mesh: Mesh, *, leaf_size: int = 4) -> None:
        if leaf_size < 1:
            raise ParameterError("leaf_size must be at least 1")
        self.mesh = mesh
        triangles = mesh.triangles
        self.n_faces = len(triangles)
        self._bbox = (mesh.bounds if self.n_faces else np.zeros((2, 3))).copy()
        vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float64)
        triangles = np.ascontiguousarray(triangles, dtype=np.int32)
        # The build starts from the input order: a Morton pre-sort of the triangles (for locality
        # of the rows each node scans) cost more than it saved, up to 1.3M triangles even shuffled.
        order = np.arange(self.n_faces, dtype=np.int32)
        prims = np.empty((self.n_faces, 6))
        _gather_prims(vertices, triangles, order, prims)
        self._corners = np.empty((self.n_faces, 9))
        self._indices = np.empty((self.n_faces, 3), np.int32)

        def gather(first: int, end: int) -> None:  # the corners of the sorted slots first, …, end − 1
            _gather_corners(vertices, triangles, order[first:end], self._corners[first:end], self._indices[first:end])

        self.node_left, self.node_right, self.node_start, self.node_count, self.node_box = _build(
            prims, order, leaf_size, gather)
        self.triangle_order = order
        self._moments: _Moments | None = None
        self._closed: bool | None = None
        self._wide: tuple[NDArray[np.float32], NDArray[np.int32]] | None = None
        self._packed: tuple[NDArray[np.int32], NDArray[np.float32]] | None = None
        self._grid: _Grid | tuple[()] | None = None
        self._contains_queries = 0
        for array in (self.triangle_order, self.node_left, self.node_right, self.node_start,
                      self.node_count, self.node_box, self._corners, self._indices):
            array.flags.writeable = False

    # The ray layouts are made on the first query that reads them (closest points, winding
    # numbers and triangle pairs read the binary node arrays only).
    @property
    def _wide_rows(self) -> NDArray[np.float32]:
        return self._wide_layout()[0]

    @property
    def _wide_refs(self) -> NDArray[np.int32]:
        return self._wide_layout()[1]

    @property
    def _child_ref(self) -> NDArray[np.int32]:
        return self._packed_layout()[0]

    @property
    def _child_box(self) -> NDArray[np.float32]:
        return self._packed_layout()[1]

    def _wide_layout(self) -> tuple[NDArray[np.float32], NDArray[np.int32]]:
        if self._wide is None:
            self._wide = _read_only(_wide_layout(self.node_left, self.node_right, self.node_start, self.node_count,
                                                 self.node_box))
        return self._wide

    def _packed_layout(self) -> tuple[NDArray[np.int32], NDArray[np.float32]]:
        if self._packed is None:
            self._packed = _read_only(_packed_layout(self.node_left, self.node_right, self.node_start,
                                                     self.node_count, self.node_box))
        return self._packed

    @classmethod
    def of(cls, mesh: Mesh) -> "BVH":
        """The BVH of ``mesh`` with default settings, built once and cached on the mesh."""
        return mesh._cached("bvh", lambda: cls(mesh))

    @property
    def n_nodes(self) -> int:
        return len(self.node_box)

    def __repr__(self) -> str:
        leaves = int(np.count_nonzero(self.node_left < 0))
        return f"<BVH {self.n_faces} triangles, {self.n_nodes} nodes, {leaves} leaves>"

    # ------------------------------------------------------------------ closest point
    def closest_point(self, points: ArrayLike, *, workers: int | None = None
                      ) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.float64], NDArray[np.float64]]:
        """Closest point on the surface to each query point.

        Parameters
        ----------
        points : (Q, 3) array_like
        workers : int, optional
            Threads to use; default 1 below :data:`PARALLEL_THRESHOLD` queries, else the CPU count.

        Returns
        -------
        distances : (Q,) float64
            Euclidean distance to the surface (``inf`` for a mesh without faces).
        face_ids : (Q,) int32
            The triangle holding the closest point (−1 without faces).  Ties go to any one.
        closest_points : (Q, 3) float64
        barycentric : (Q, 3) float64
            Weights of the triangle's corners ``mesh.triangles[face]``; they sum to 1.
        """
        points = _as_points(points)
        n = len(points)
        dist2 = np.full(n, np.inf)
        face = np.full(n, -1, np.int32)
        closest = np.full((n, 3), np.nan)
        bary = np.full((n, 3), np.nan)
        if n and self.n_faces:
            order = _query_order(points)
            self._run(order, workers, lambda part: _closest_points(
                points, part, self._corners, self.node_box, self.node_left, self.node_right,
                self.node_start, self.node_count, dist2, face, closest, bary))
            face = self.triangle_order[face]
        return np.sqrt(dist2), face, closest, bary

    # ------------------------------------------------------------------ rays
    def ray_first_hit(self, origins: ArrayLike, directions: ArrayLike, *, workers: int | None = None
                      ) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.float64]]:
        """First intersection of each ray ``origin + t·direction`` (t >= 0) with the surface.

        The ray–triangle test is watertight (Woop et al. 2013, with exact edge signs): a ray
        through an edge or a vertex shared by triangles hits one of them, it never slips
        between them.

        Returns
        -------
        t : (R,) float64
            Ray parameter of the hit, in units of ``|direction|``; ``inf`` when there is none
            (and for a zero direction).
        face_ids : (R,) int32
            The triangle hit, −1 for none.
        barycentric : (R, 3) float64
            Weights of the corners of the hit triangle (NaN for none).
        """
        origins, directions = self._rays(origins, directions)
        n = len(origins)
        t = np.full(n, np.inf)
        face = np.full(n, -1, np.int32)
        bary = np.full((n, 3), np.nan)
        if n and self.n_faces:
            order = np.arange(n, dtype=np.int32)  # (Morton order did not pay for incoherent rays)
            rows, refs = self._wide_layout()  # made here, not by each thread
            self._run(order, workers, lambda part: _first_hits(
                origins, directions, part, self._corners, rows, refs, t, face, bary),
                threshold=RAY_PARALLEL_THRESHOLD)
            hit = face >= 0
            face[hit] = self.triangle_order[face[hit]]
        return t, face, bary

    def ray_hit_count(self, origins: ArrayLike, directions: ArrayLike, *, signed: bool = False,
                      workers: int | None = None) -> NDArray[np.int32]:
        """Number of triangles each ray ``origin + t·direction`` (t >= 0) crosses, as (R,) int32.

        With ``signed``, each crossing counts +1 where the ray leaves through the side the
        triangle's normal points to and −1 where it enters: on a closed surface that is the
        winding number of the origin.  Crossings are counted by the watertight test with exact
        edge signs (module notes of ``_rays``): a ray through a shared edge or vertex counts the
        surface there exactly once, so the parity of the count tells inside from outside for
        any ray, up to origins within rounding distance of the surface.
        """
        origins, directions = self._rays(origins, directions)
        counts = np.zeros(len(origins), np.int32)
        if len(origins) and self.n_faces:
            order = np.arange(len(origins), dtype=np.int32)
            rows, refs = self._wide_layout()
            self._run(order, workers, lambda part: _crossings(
                origins, directions, part, self._corners, rows, refs, bool(signed), counts),
                threshold=RAY_PARALLEL_THRESHOLD)
        return counts

    # ------------------------------------------------------------------ winding numbers
    def winding_number(self, points: ArrayLike, *, exact: bool = False, beta: float = 2.0,
                       workers: int | None = None) -> NDArray[np.float64]:
        """Generalized winding number w(q) = Σ_f Ω_f(q) / 4π of each query point.

        Ω_f is the signed solid angle of triangle f seen from q (Van Oosterom–Strackee):
        tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (b·c)|a| + (c·a)|b|), with a, b, c the
        corners relative to q.  w is 1 inside and 0 outside a closed outward-oriented surface,
        and varies smoothly for open surfaces and soups (Jacobson et al. 2013).

        Unless ``exact``, a node whose centre is farther than ``beta`` × its radius from q
        contributes its far-field expansion (Barill et al. 2018) about its area-weighted
        centroid p̃: the dipole term N·(p̃ − q)/(4π|p̃ − q|³) with N = Σ A_f n_f, plus the first-
        and second-order corrections from the moments Σ A_f n_f ⊗ (c_f − p̃) and
        Σ_f n_f ⊗ ∫_f (x − p̃)(x − p̃)ᵀ dA.  ``beta`` trades speed for accuracy (docs/spatial.md).

        Returns (Q,) float64.
        """
        points = _as_points(points)
        winding = np.zeros(len(points))
        if len(points) and self.n_faces:
            if not beta > 0:
                raise ParameterError("beta must be positive")
            normal, center, radius, first, second = self._winding_moments()
            order = _query_order(points)
            threshold = np.inf if exact else float(beta)
            self._run(order, workers, lambda part: _winding_numbers(
                points, part, self._corners, self.node_left, self.node_right, self.node_start,
                self.node_count, normal, center, radius, first, second, threshold, winding))
        return winding

    def contains(self, points: ArrayLike, *, exact: bool = False, workers: int | None = None) -> NDArray[np.bool_]:
        """(Q,) bool: the winding number of each point is above 0.5 (inside a closed, outward-oriented surface).

        On a closed surface (every edge used as often in one direction as in the other: a
        watertight, consistently oriented mesh, self-intersecting or not) the winding number is
        the signed count of crossings along one ray, counted with the watertight test and exact
        edge signs (``ray_hit_count(signed=True)``): exact for points not within rounding
        distance of the surface.  An occupancy grid (made on the first call, about two cells per
        triangle) answers the points in cells that no triangle's box reaches from the winding
        number of their connected region of such cells (one axis ray each); a point near the
        surface counts the crossings of its axis ray up to the nearest such cell along one of
        the six axis directions, and adds that cell's winding number.  The grid is made once
        :data:`GRID_QUERIES` points were asked about.  Without a grid (fewer points, a flat
        box, or triangles whose boxes would fill it many times over), the axis ray towards the
        nearest side of the bounding box.  On any other mesh (holes, soups) it is the
        generalized winding number (:meth:`winding_number`, fast far-field unless ``exact``).
        """
        points = _as_points(points)
        if not len(points) or not self.n_faces:
            return np.zeros(len(points), bool)
        if exact or not self.is_closed:
            return self.winding_number(points, exact=exact, workers=workers) > 0.5
        low, high = self._bbox
        self._contains_queries += len(points)
        # the grid is made once enough points were asked about for it to pay (it costs tens of rays per cell row)
        grid = self._occupancy() if self._grid is not None or self._contains_queries >= GRID_QUERIES else None
        if grid is None:
            inside = np.all((points >= low) & (points <= high), axis=1)
            candidates = np.flatnonzero(inside).astype(np.int32)
            result = np.zeros(len(points), bool)
            if len(candidates):
                result[candidates] = self._axis_winding(np.ascontiguousarray(points[candidates]), workers) > 0
            return result
        # The grid answers every point away from the surface; the others walk a few cells.
        scale, dims, state, axis, stop, base, cell_start, cell_faces, ranges = grid
        result = np.empty(len(points), bool)
        self._run(np.arange(len(points), dtype=np.int32), workers, lambda part: _grid_contains(
            points, part, self._corners, ranges, cell_start, cell_faces, low, high, scale, dims, state, axis, stop, base,
            result), threshold=RAY_PARALLEL_THRESHOLD)
        return result

    def _axis_winding(self, query: NDArray[np.float64], workers: int | None) -> NDArray[np.int32]:
        """The exact winding numbers (closed mesh) of points inside the bounding box, each by the
        signed crossings of the axis ray towards the nearest side of the box."""
        low, high = self._bbox
        gaps = np.concatenate([high - query, query - low], axis=1)  # +x, +y, +z, −x, −y, −z
        side = np.argmin(gaps, axis=1)
        axes = (2 * (side % 3) + side // 3).astype(np.int32)
        winding = np.zeros(len(query), np.int32)
        child_ref, child_box = self._packed_layout()
        self._run(np.arange(len(query), dtype=np.int32), workers, lambda part: _axis_crossings(
            query, axes, part, self._corners, child_ref, child_box, winding),
            threshold=RAY_PARALLEL_THRESHOLD)
        return winding

    def _occupancy(self) -> _Grid | None:
        """The occupancy grid of ``contains`` on a closed mesh (``_occupancy``), made on first use:
        (scale, cells per axis, then per cell: state, ray axis, stop cell, base winding, and the
        cells' triangle lists), or None where the mesh gets none."""
        if self._grid is None:
            self._grid = self._make_occupancy() or ()
        return self._grid or None

    def _make_occupancy(self) -> _Grid | None:
        low, high = self._bbox
        shape = grid_shape(low, high, self.n_faces)
        if shape is None:
            return None
        dims, scale = shape
        n_cells = int(np.prod(dims.astype(np.int64)))
        ranges = np.empty((self.n_faces, 6), np.int32)
        _face_cells(self._corners, low, scale, dims, ranges)
        marks = int(np.prod((ranges[:, 3:] - ranges[:, :3] + 1).astype(np.int64), axis=1).sum())
        if marks > MARK_BUDGET * max(n_cells, self.n_faces):
            return None
        cell_start = np.empty(n_cells + 1, np.int32)
        cell_faces = np.empty(marks, np.int32)
        _mark_cells(ranges, dims, cell_faces, cell_start)
        labels = np.empty(n_cells, np.int32)
        points = np.empty((n_cells, 3))
        found = np.empty(n_cells, bool)
        n_labels = int(_components(cell_start, dims, low, scale, labels, points, found))
        points, found = points[:n_labels], found[:n_labels]
        answer = np.full(n_labels + 1, NEAR, np.uint8)
        component_winding = np.zeros(n_labels + 1, np.int32)
        if n_labels:
            component_winding[1:] = self._axis_winding(points, 1)
            answer[1:] = np.where(~found, NEAR, np.where(component_winding[1:] > 0, INSIDE, OUTSIDE))
        state = answer[labels]
        winding = component_winding[labels]
        axis = np.zeros(n_cells, np.int32)
        stop = np.full(n_cells, -1, np.int32)
        base = np.zeros(n_cells, np.int32)
        _stops(state, winding, dims, axis, stop, base)
        return _read_only((scale, dims, state, axis, stop, base, cell_start, cell_faces, ranges))

    @property
    def is_closed(self) -> bool:
        """Every edge is used as often from a to b as from b to a: the faces form a closed, oriented surface."""
        if self._closed is None:
            mesh = self.mesh
            forward = mesh.face_indices < mesh.face_indices[mesh.corner_next]
            balance = np.bincount(mesh.corner_edges, weights=np.where(forward, 1.0, -1.0),
                                  minlength=len(mesh.edges))
            self._closed = bool(self.n_faces) and not np.any(balance)
        return self._closed

    def _winding_moments(self) -> _Moments:
        if self._moments is None:
            n = self.n_nodes
            moments = (np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros((n, 9)), np.zeros((n, 18)))
            origin = 0.5 * (self._bbox[0] + self._bbox[1])
            _fit_moments(self._corners, origin, self.node_left, self.node_right, self.node_start,
                         self.node_count, *moments)
            for array in moments:
                array.flags.writeable = False
            self._moments = moments
        return self._moments

    # ------------------------------------------------------------------ triangle pairs
    def overlapping_pairs(self, other: BVH | None = None, *, tolerance: float = 1e-10) -> NDArray[np.int32]:
        """Pairs of intersecting triangles, as a (P, 2) int32 array of face ids sorted by row.

        Parameters
        ----------
        other : BVH, optional
            Pairs (face of this mesh, face of ``other``'s mesh).  Without it, the self-
            intersections of this mesh, each pair once with the smaller face id first.
        tolerance : float, default 1e-10
            Triangles at distance <= ``tolerance`` × the bounding-box diagonal (of both meshes)
            intersect: touching counts.

        Notes
        -----
        Two triangles intersect when one of the six edges comes within the tolerance of the
        other triangle (for non-coplanar triangles the segment of intersection ends on such an
        edge; for coplanar ones an edge crosses or one triangle contains the other's edges).
        For self-intersections, triangles that share vertices (by index) are judged beyond the
        shared element: sharing one vertex, they intersect when the edge opposite it in one
        triangle meets the other; sharing an edge, when they are coplanar within the tolerance
        and lie on the same side of the edge (a fold).  Triangles that merely touch along their
        shared element are never reported; coincident vertices with different indices are not
        shared.
        """
        same = other is None
        other = self if other is None else other
        if not self.n_faces or not other.n_faces:
            return np.zeros((0, 2), np.int32)
        low = np.minimum(self._bbox[0], other._bbox[0])
        high = np.maximum(self._bbox[1], other._bbox[1])
        eps = float(tolerance) * float(np.linalg.norm(high - low))
        capacity = 1024
        while True:
            pairs = np.zeros((capacity, 2), np.int32)
            found = _overlapping_pairs(
                self._corners, self._indices, self.node_box, self.node_left, self.node_right,
                self.node_start, self.node_count, other._corners, other.node_box, other.node_left,
                other.node_right, other.node_start, other.node_count, same, eps, pairs)
            if found < 0:
                raise MeshError("overlapping_pairs: internal stack overflow (please report this mesh)")
            if found <= capacity:
                break
            capacity = found
        pairs = pairs[:found]
        pairs = np.stack([self.triangle_order[pairs[:, 0]], other.triangle_order[pairs[:, 1]]], axis=1)
        if same:
            pairs.sort(axis=1)
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
        return pairs.astype(np.int32)

    # ------------------------------------------------------------------ helpers
    def _rays(self, origins: ArrayLike, directions: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        origins = _as_points(origins)
        directions = _as_points(directions)
        if directions.shape != origins.shape:
            raise ParameterError(f"origins {origins.shape} and directions {directions.shape} differ in shape")
        return origins, directions

    @staticmethod
    def _run(order: NDArray[np.int32], workers: int | None, job: Callable[[NDArray[np.int32]], int], *,
             threshold: int = PARALLEL_THRESHOLD) -> None:
        if workers is None:
            workers = (os.cpu_count() or 1) if len(order) >= threshold else 1
        workers = max(1, min(int(workers), len(order)))
        parts = np.array_split(order, workers)
        if workers == 1:
            statuses = [job(parts[0])]
        else:
            with ThreadPoolExecutor(workers) as pool:
                statuses = list(pool.map(job, parts))
        if any(status != OK for status in statuses):
            raise MeshError("BVH query: internal stack overflow (please report this mesh)")


def _build(prims: NDArray[np.float64], order: NDArray[np.int32], leaf_size: int, gather: Callable[[int, int], None]
           ) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.float64]]:
    """The node arrays (left, right, start, count, box) of the binned-SAH tree over ``prims``;
    ``gather(first, end)`` is then called on sorted slot ranges covering all triangles.

    From ``PARALLEL_BUILD`` triangles on, with two or more CPUs, the root is split first and its
    two subtrees are built on two threads into separate blocks of node numbers, each thread
    gathering its subtree's slots after it; the gap between the blocks is then closed (the
    numbers of the second block shift down, which keeps every child after its parent)."""
    n = len(order)
    capacity = max(2 * n - 1, 1)
    # Up to 2n − 1 nodes, about 2n / leaf_size used: left empty, the kernel writes only what it uses.
    left = np.empty(capacity, np.int32)
    right = np.empty(capacity, np.int32)
    start = np.empty(capacity, np.int32)
    count = np.empty(capacity, np.int32)
    box = np.empty((capacity, 6))
    if not n:
        return left[:0], right[:0], start[:0], count[:0], box[:0]
    left[0] = right[0] = -1
    start[0] = 0
    count[0] = n
    box[0, :3] = prims[:, :3].min(axis=0)
    box[0, 3:] = prims[:, 3:6].max(axis=0)

    def split(root: int, first_free: int, max_splits: int) -> int:
        return int(_build_tree(prims, int(leaf_size), BINS, order, left, right, start, count, box, root, first_free,
                               max_splits))

    two = n >= PARALLEL_BUILD and (os.cpu_count() or 1) > 1
    end = split(0, 1, 1 if two else -1)
    if two and end == 3:  # the root was split: one subtree per thread
        base_b = 3 + max(2 * int(count[1]) - 2, 0)

        def subtree(root: int, first_free: int) -> int:
            end = split(root, first_free, -1)
            gather(int(start[root]), int(start[root] + count[root]))
            return end

        with ThreadPoolExecutor(2) as pool:
            end_a, end_b = pool.map(subtree, (1, 2), (3, base_b))
        if min(end_a, end_b) < 0:
            raise MeshError("BVH build: internal stack overflow (please report this mesh)")
        keep = np.concatenate([np.arange(end_a), np.arange(base_b, end_b)])
        gap = np.int32(base_b - end_a)
        left, right, start, count, box = left[keep], right[keep], start[keep], count[keep], box[keep]
        for child in (left, right):
            child[child >= base_b] -= gap
        return left, right, start, count, box
    if end < 0:
        raise MeshError("BVH build: internal stack overflow (please report this mesh)")
    gather(0, n)
    return left[:end], right[:end], start[:end], count[:end], box[:end]


def _read_only(arrays: _T) -> _T:
    for array in arrays:
        array.flags.writeable = False
    return arrays


def _aligned_rows(n_rows: int, width: int) -> NDArray[np.float32]:
    """A zeroed (n_rows, width) float32 array whose rows start on 64-byte cache-line boundaries
    (``width`` a multiple of 16)."""
    raw = np.zeros(n_rows * width + 16, np.float32)
    skip = (-raw.ctypes.data % 64) // 4
    return raw[skip:skip + n_rows * width].reshape(n_rows, width)


def _packed_layout(left: NDArray[np.int32], right: NDArray[np.int32], start: NDArray[np.int32], count: NDArray[np.int32],
                   box: NDArray[np.float64]) -> tuple[NDArray[np.int32], NDArray[np.float32]]:
    """The rows the ray kernels read (``_build._pack_nodes``): both child boxes (float32, widened
    by ``BOX_PAD`` and rounded outwards) and the two child references (int32) of a node share one
    64-byte row, aligned to a cache line; returns the two views of it."""
    n = len(left)
    capacity = max(n // 2, 1)
    rows_buffer = _aligned_rows(capacity, 16)
    child_box = rows_buffer[:, :12]
    child_ref = rows_buffer.view(np.int32)[:, 12:]
    rows = _pack_nodes(left, right, start, count, box, _root_pad(box), child_ref, child_box) if n else 0
    _check_rows(rows)
    return child_ref[:rows], child_box[:rows]


def _wide_layout(left: NDArray[np.int32], right: NDArray[np.int32], start: NDArray[np.int32], count: NDArray[np.int32],
                 box: NDArray[np.float64]) -> tuple[NDArray[np.float32], NDArray[np.int32]]:
    """The 4-wide rows the ray kernels read (``_wide``): 128 bytes each, aligned to a cache
    line, as a float32 (R, 32) array and its int32 view."""
    n = len(left)
    capacity = max(n // 2, 1)
    rows = _aligned_rows(capacity, ROW)
    refs = rows.view(np.int32)
    used = _collapse_wide(left, right, start, count, box, _root_pad(box), rows, refs) if n else 0
    _check_rows(used)
    return rows[:used], refs[:used]


def _root_pad(box: NDArray[np.float64]) -> float:
    """How far the float32 child boxes are widened: ``BOX_PAD`` times the root box's diagonal."""
    return BOX_PAD * float(np.linalg.norm(box[0, 3:] - box[0, :3]))


def _check_rows(used: int) -> None:
    """A layout kernel's row count, −1 when its traversal stack overflowed."""
    if used < 0:
        raise MeshError("BVH build: internal stack overflow (please report this mesh)")


def _as_points(points: ArrayLike) -> NDArray[np.float64]:
    points = np.ascontiguousarray(points, dtype=np.float64)
    if points.ndim == 1 and points.shape == (3,):
        points = points.reshape(1, 3)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ParameterError(f"expected (N, 3) points, got shape {points.shape}")
    bad = ~np.isfinite(points).all(axis=1)
    if bad.any():
        first = int(np.flatnonzero(bad)[0])
        raise ParameterError(f"{int(bad.sum())} query rows are NaN or infinite (first: row {first} = "
                         f"{points[first].tolist()})")
    return points


def _query_order(points: NDArray[np.float64]) -> NDArray[np.int32]:
    """Query indices in Morton order of the points: neighbours in the batch are neighbours in space."""
    if len(points) < 2:
        return np.arange(len(points), dtype=np.int32)
    box = np.stack([points.min(axis=0), points.max(axis=0)])
    return np.argsort(morton_codes(points, box)).astype(np.int32)
