"""Bounding-volume hierarchy over the triangles of a mesh, with batched queries.

:class:`BVH` splits the triangles top-down with the binned surface-area heuristic (16 bins of the
triangles' box centres per axis, Wald 2007) into leaves of at most ``leaf_size`` triangles,
partitioning one index array in place, and fits the node boxes bottom-up: O(F log F).  Every node
covers a contiguous range of the reordered triangles, which the queries and the winding-number
moments use.  (A linear BVH, split at the highest differing Morton bit, built a little faster on
``skull.obj`` but answered closest-point queries ~12% slower; queries dominate.)

Queries take arrays and return arrays; each is one numba kernel:

- :meth:`BVH.closest_point` — exact point–triangle distance (Ericson's region method), nearest
  child first with box-distance pruning; queries are visited in Morton order and each starts
  from the previous query's nearest triangle, so the first bound is already tight;
- :meth:`BVH.ray_first_hit`, :meth:`BVH.ray_hit_count` — Möller–Trumbore ray–triangle tests;
- :meth:`BVH.winding_number`, :meth:`BVH.contains` — generalized winding number (Jacobson et
  al. 2013) with the far-field expansion of Barill et al. 2018;
- :meth:`BVH.overlapping_pairs` — triangle pairs that intersect (the BVH against itself or
  against another BVH).

Tolerances (there are no exact predicates here; everything is float64):

- closest point: exact up to rounding; degenerate triangles are handled (their closest point is
  on their segment or point);
- rays: a hit needs barycentric coordinates in [0, 1] and ``t >= 0`` computed in float64 without
  slack, and rays parallel to a triangle (|det| <= 1e-300) miss it.  A ray through a shared edge
  or vertex can therefore count 0, 1 or 2 hits: parity from :meth:`ray_hit_count` is reliable
  only for rays in general position; prefer :meth:`contains` for inside tests;
- winding numbers: exact mode sums the solid angles (error ~1e-15 per triangle); the default
  far-field mode (β = 2) differs from exact by ~1e-3 on average and at most 6–9e-3 (random
  points around an icosphere, a torus and the bunny), β = 3 by at most ~1e-3;
- overlapping pairs: two triangles are reported when their distance is at most
  ``tolerance × bbox diagonal`` (so touching counts); triangles of one mesh that share a vertex
  or an edge (by index) are reported only when they meet beyond the shared element, see
  :meth:`BVH.overlapping_pairs`.

References: I. Wald, "On fast construction of SAH-based bounding volume hierarchies", IEEE RT 2007;
C. Ericson, *Real-Time Collision Detection*, 2005, §5.1.5 and §5.1.9; T. Möller, B. Trumbore,
"Fast, minimum storage ray-triangle intersection", JGT 2(1), 1997; A. Van Oosterom,
J. Strackee, "The solid angle of a plane triangle", IEEE TBME 30(2), 1983; A. Jacobson,
L. Kavan, O. Sorkine-Hornung, "Robust inside-outside segmentation using generalized winding
numbers", SIGGRAPH 2013; G. Barill, N. Dickson, R. Schmidt, D. Levin, A. Jacobson, "Fast winding
numbers for soups and clouds", SIGGRAPH 2018.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from .._numba import kernel
from ..errors import MeshError, ParameterError
from ..mesh import Mesh

__all__ = ["BVH", "PARALLEL_THRESHOLD"]

PARALLEL_THRESHOLD = 200_000
"""Batches of at least this many queries are split over threads (the kernels release the GIL)."""

_STACK = 1024  # traversal stack depth: a deeper tree would need an adversarial, astronomically spread mesh
_PAIR_STACK = 4096
_OK, _STACK_OVERFLOW = 0, 1
_MORTON_BITS = 21
_BINS = 16  # SAH bins per axis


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

    def __init__(self, mesh: Mesh, *, leaf_size: int = 4):
        if leaf_size < 1:
            raise ParameterError("leaf_size must be at least 1")
        self.mesh = mesh
        triangles = mesh.triangles
        self.n_faces = len(triangles)
        corners = mesh.vertices[triangles]  # (F, 3, 3)
        self._bbox = (mesh.bounds if self.n_faces else np.zeros((2, 3))).copy()
        a, b, c = corners[:, 0], corners[:, 1], corners[:, 2]
        low, high = np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)  # 2x faster than axis=1
        centre = 0.5 * (low + high)
        # Starting from Morton order keeps the rows each node scans near each other in memory.
        order = np.argsort(_morton_codes(centre, self._bbox)).astype(np.int32)
        prims = np.concatenate([low, high, centre], axis=1)[order]
        capacity = max(2 * self.n_faces - 1, 1)
        left = np.full(capacity, -1, np.int32)
        right = np.full(capacity, -1, np.int32)
        start = np.zeros(capacity, np.int32)
        count = np.zeros(capacity, np.int32)
        n_nodes = 0
        if self.n_faces:
            n_nodes = _build_tree(prims, np.int32(leaf_size), np.int32(_BINS), order, left, right, start, count)
        if n_nodes < 0:
            raise MeshError("BVH build: internal stack overflow (please report this mesh)")
        self.triangle_order = order
        self._corners = np.ascontiguousarray(corners[order].reshape(-1, 9))
        self._indices = np.ascontiguousarray(triangles[order])
        self.node_left, self.node_right = left[:n_nodes], right[:n_nodes]
        self.node_start, self.node_count = start[:n_nodes], count[:n_nodes]
        self.node_box = np.zeros((n_nodes, 6))
        if n_nodes:
            _fit_boxes(self._corners, self.node_left, self.node_right, self.node_start, self.node_count,
                       self.node_box)
        self._moments = None
        for array in (self.triangle_order, self.node_left, self.node_right, self.node_start,
                      self.node_count, self.node_box, self._corners, self._indices):
            array.flags.writeable = False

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
    def closest_point(self, points, *, workers: int | None = None):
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
    def ray_first_hit(self, origins, directions, *, workers: int | None = None):
        """First intersection of each ray ``origin + t·direction`` (t >= 0) with the surface.

        Returns
        -------
        t : (R,) float64
            Ray parameter of the hit, in units of ``|direction|``; ``inf`` when there is none.
        face_ids : (R,) int32
            The triangle hit, −1 for none.
        barycentric : (R, 3) float64
            Weights of the corners of the hit triangle (NaN for none).
        """
        origins, directions, inverse = self._rays(origins, directions)
        n = len(origins)
        t = np.full(n, np.inf)
        face = np.full(n, -1, np.int32)
        bary = np.full((n, 3), np.nan)
        if n and self.n_faces:
            order = _query_order(origins)
            self._run(order, workers, lambda part: _first_hits(
                origins, directions, inverse, part, self._corners, self.node_box, self.node_left,
                self.node_right, self.node_start, self.node_count, t, face, bary))
            hit = face >= 0
            face[hit] = self.triangle_order[face[hit]]
        return t, face, bary

    def ray_hit_count(self, origins, directions, *, workers: int | None = None) -> np.ndarray:
        """Number of triangles each ray ``origin + t·direction`` (t >= 0) crosses, as (R,) int32.

        For a closed surface an odd count means the origin is inside, for rays in general
        position (see the module notes on tolerance).
        """
        origins, directions, inverse = self._rays(origins, directions)
        counts = np.zeros(len(origins), np.int32)
        if len(origins) and self.n_faces:
            order = _query_order(origins)
            self._run(order, workers, lambda part: _hit_counts(
                origins, directions, inverse, part, self._corners, self.node_box, self.node_left,
                self.node_right, self.node_start, self.node_count, counts))
        return counts

    # ------------------------------------------------------------------ winding numbers
    def winding_number(self, points, *, exact: bool = False, beta: float = 2.0,
                       workers: int | None = None) -> np.ndarray:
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

    def contains(self, points, *, exact: bool = False) -> np.ndarray:
        """(Q,) bool: winding number > 0.5 (inside a closed, outward-oriented surface)."""
        return self.winding_number(points, exact=exact) > 0.5

    def _winding_moments(self):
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
    def overlapping_pairs(self, other: "BVH | None" = None, *, tolerance: float = 1e-10) -> np.ndarray:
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
        other = self if same else other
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
    def _rays(self, origins, directions):
        origins = _as_points(origins)
        directions = _as_points(directions)
        if directions.shape != origins.shape:
            raise ParameterError(f"origins {origins.shape} and directions {directions.shape} differ in shape")
        # A zero component becomes a tiny one of the same sign: the slab test then needs no
        # special case for 0 * inf.
        safe = np.where(directions == 0, np.copysign(1e-300, directions), directions)
        return origins, directions, 1.0 / safe

    @staticmethod
    def _run(order: np.ndarray, workers: int | None, job) -> None:
        if workers is None:
            workers = (os.cpu_count() or 1) if len(order) >= PARALLEL_THRESHOLD else 1
        workers = max(1, min(int(workers), len(order)))
        parts = np.array_split(order, workers)
        if workers == 1:
            statuses = [job(parts[0])]
        else:
            with ThreadPoolExecutor(workers) as pool:
                statuses = list(pool.map(job, parts))
        if any(status != _OK for status in statuses):
            raise MeshError("BVH query: internal stack overflow (please report this mesh)")


def _as_points(points) -> np.ndarray:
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


def _spread_bits(x: np.ndarray) -> np.ndarray:
    """Insert two zero bits between each of the low 21 bits of ``x`` (uint64)."""
    x = x & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        x = (x | (x << np.uint64(shift))) & np.uint64(mask)
    return x


def _morton_codes(points: np.ndarray, box: np.ndarray) -> np.ndarray:
    """63-bit Morton codes of ``points`` quantised in ``box`` (2, 3)."""
    extent = box[1] - box[0]
    scale = np.where(extent > 0, ((1 << _MORTON_BITS) - 1) / np.where(extent > 0, extent, 1.0), 0.0)
    q = np.clip((points - box[0]) * scale, 0, (1 << _MORTON_BITS) - 1).astype(np.uint64)
    x, y, z = (_spread_bits(q[:, k]) for k in range(3))
    return x | (y << np.uint64(1)) | (z << np.uint64(2))


def _query_order(points: np.ndarray) -> np.ndarray:
    """Query indices in Morton order of the points: neighbours in the batch are neighbours in space."""
    if len(points) < 2:
        return np.arange(len(points), dtype=np.int32)
    box = np.stack([points.min(axis=0), points.max(axis=0)])
    return np.argsort(_morton_codes(points, box)).astype(np.int32)


# ====================================================================== kernels: build


@kernel
def _build_tree(prims, leaf_size, n_bins, order, left, right, start, count):
    """Top-down binned-SAH build over ``prims`` (F, 9) rows [box min, box max, box centre].

    Nodes come out in depth-first order (children after their parent) and each covers a
    contiguous range of ``order``; ``prims`` rows are swapped along with ``order`` so that every
    pass reads memory in sequence.  Each split minimises area(left)·n_left + area(right)·n_right
    over ``n_bins`` bins per axis of the box centres (Wald 2007); ranges whose centres coincide
    are halved.  Returns the number of nodes, −1 on overflow.
    """
    n = order.shape[0]
    stack = np.empty(_STACK, np.int32)
    bin_count = np.zeros((3, n_bins), np.int64)
    bin_box = np.empty((3, n_bins, 6))
    right_area = np.empty(n_bins)
    low = np.empty(3)
    high = np.empty(3)
    scale = np.empty(3)
    start[0] = 0
    count[0] = n
    stack[0] = 0
    top = 1
    n_nodes = 1
    while top > 0:
        top -= 1
        node = stack[top]
        s = start[node]
        c = count[node]
        if c <= leaf_size:
            continue
        for k in range(3):
            low[k] = np.inf
            high[k] = -np.inf
        for i in range(s, s + c):
            for k in range(3):
                low[k] = min(low[k], prims[i, 6 + k])
                high[k] = max(high[k], prims[i, 6 + k])
        for k in range(3):
            scale[k] = n_bins / (high[k] - low[k]) if high[k] > low[k] else 0.0
            for b in range(n_bins):
                bin_count[k, b] = 0
                for j in range(3):
                    bin_box[k, b, j] = np.inf
                    bin_box[k, b, 3 + j] = -np.inf
        for i in range(s, s + c):  # one pass bins all three axes
            for k in range(3):
                b = min(int((prims[i, 6 + k] - low[k]) * scale[k]), n_bins - 1)
                bin_count[k, b] += 1
                for j in range(3):
                    bin_box[k, b, j] = min(bin_box[k, b, j], prims[i, j])
                    bin_box[k, b, 3 + j] = max(bin_box[k, b, 3 + j], prims[i, 3 + j])
        best_cost = np.inf
        best_axis = -1
        best_bin = -1
        for k in range(3):
            if scale[k] == 0.0:
                continue
            _suffix_areas(bin_count[k], bin_box[k], right_area)
            n_left = 0
            lx, ly, lz, hx, hy, hz = np.inf, np.inf, np.inf, -np.inf, -np.inf, -np.inf
            for b in range(n_bins - 1):
                if bin_count[k, b] == 0:
                    continue
                n_left += bin_count[k, b]
                if n_left == c:
                    break
                lx, ly, lz = min(lx, bin_box[k, b, 0]), min(ly, bin_box[k, b, 1]), min(lz, bin_box[k, b, 2])
                hx, hy, hz = max(hx, bin_box[k, b, 3]), max(hy, bin_box[k, b, 4]), max(hz, bin_box[k, b, 5])
                dx, dy, dz = hx - lx, hy - ly, hz - lz
                cost = (dx * dy + dy * dz + dz * dx) * n_left + right_area[b + 1] * (c - n_left)
                if cost < best_cost:
                    best_cost = cost
                    best_axis = k
                    best_bin = b
        if best_axis < 0:
            split = s + c // 2
        else:
            k = best_axis
            i = s
            j = s + c - 1
            while i <= j:
                if min(int((prims[i, 6 + k] - low[k]) * scale[k]), n_bins - 1) <= best_bin:
                    i += 1
                else:
                    f = order[i]
                    order[i] = order[j]
                    order[j] = f
                    for m in range(9):
                        x = prims[i, m]
                        prims[i, m] = prims[j, m]
                        prims[j, m] = x
                    j -= 1
            split = i
        if top + 2 > _STACK:
            return -1
        a = n_nodes
        b = n_nodes + 1
        n_nodes += 2
        left[node] = a
        right[node] = b
        start[a] = s
        count[a] = split - s
        start[b] = split
        count[b] = s + c - split
        stack[top] = b
        stack[top + 1] = a
        top += 2
    return n_nodes


@kernel(inner=True)
def _suffix_areas(bin_count, bin_box, area):
    """area[b] = half the surface area of the union of the boxes of bins b, b+1, …"""
    lx, ly, lz, hx, hy, hz = np.inf, np.inf, np.inf, -np.inf, -np.inf, -np.inf
    for b in range(bin_count.shape[0] - 1, -1, -1):
        if bin_count[b]:
            lx, ly, lz = min(lx, bin_box[b, 0]), min(ly, bin_box[b, 1]), min(lz, bin_box[b, 2])
            hx, hy, hz = max(hx, bin_box[b, 3]), max(hy, bin_box[b, 4]), max(hz, bin_box[b, 5])
        dx, dy, dz = hx - lx, hy - ly, hz - lz
        area[b] = dx * dy + dy * dz + dz * dx if dx >= 0.0 else 0.0


@kernel
def _fit_boxes(corners, left, right, start, count, box):
    for node in range(left.shape[0] - 1, -1, -1):
        if left[node] < 0:
            for k in range(3):
                box[node, k] = np.inf
                box[node, 3 + k] = -np.inf
            for slot in range(start[node], start[node] + count[node]):
                for corner in range(3):
                    for k in range(3):
                        x = corners[slot, 3 * corner + k]
                        if x < box[node, k]:
                            box[node, k] = x
                        if x > box[node, 3 + k]:
                            box[node, 3 + k] = x
        else:
            a = left[node]
            b = right[node]
            for k in range(3):
                box[node, k] = min(box[a, k], box[b, k])
                box[node, 3 + k] = max(box[a, 3 + k], box[b, 3 + k])


@kernel
def _fit_moments(corners, origin, left, right, start, count, normal, center, radius, first, second):
    """Far-field data of every node (Barill et al. 2018, expansion up to second order).

    N = Σ A_f n_f; p̃ the area-weighted centroid; radius the farthest corner from p̃;
    ``first`` = Σ A_f n_f ⊗ (c_f − p̃) (3×3 row-major); ``second``[i, jk] =
    Σ_f n_{f,i} ∫_f (x − p̃)_j (x − p̃)_k dA for the six jk in (xx, xy, xz, yy, yz, zz).
    Sums are taken relative to ``origin`` (the box centre) to keep far-away meshes accurate.
    """
    n_nodes = left.shape[0]
    area = np.zeros(n_nodes)
    weighted = np.zeros((n_nodes, 3))  # Σ A_f c_f
    plain = np.zeros((n_nodes, 3))  # Σ c_f (the centre of zero-area nodes)
    outer = np.zeros((n_nodes, 9))  # Σ N_f ⊗ c_f
    raw = np.zeros((n_nodes, 18))  # Σ N_f,i (1/A_f) ∫ x_j x_k dA = Σ N_f,i (Σ_v v_j v_k + 9 c_j c_k) / 12
    v = np.empty((3, 3))
    c = np.empty(3)
    for node in range(n_nodes - 1, -1, -1):
        if left[node] < 0:
            for slot in range(start[node], start[node] + count[node]):
                for corner in range(3):
                    for k in range(3):
                        v[corner, k] = corners[slot, 3 * corner + k] - origin[k]
                for k in range(3):
                    c[k] = (v[0, k] + v[1, k] + v[2, k]) / 3.0
                ux, uy, uz = v[1, 0] - v[0, 0], v[1, 1] - v[0, 1], v[1, 2] - v[0, 2]
                wx, wy, wz = v[2, 0] - v[0, 0], v[2, 1] - v[0, 1], v[2, 2] - v[0, 2]
                n = (0.5 * (uy * wz - uz * wy), 0.5 * (uz * wx - ux * wz), 0.5 * (ux * wy - uy * wx))
                a = math.sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2])
                area[node] += a
                for i in range(3):
                    normal[node, i] += n[i]
                    weighted[node, i] += a * c[i]
                    plain[node, i] += c[i]
                    for j in range(3):
                        outer[node, 3 * i + j] += n[i] * c[j]
                    jk = 0
                    for j in range(3):
                        for k in range(j, 3):
                            x2 = (v[0, j] * v[0, k] + v[1, j] * v[1, k] + v[2, j] * v[2, k]
                                  + 9.0 * c[j] * c[k]) / 12.0
                            raw[node, 6 * i + jk] += n[i] * x2
                            jk += 1
        else:
            for child in (left[node], right[node]):
                area[node] += area[child]
                for k in range(3):
                    normal[node, k] += normal[child, k]
                    weighted[node, k] += weighted[child, k]
                    plain[node, k] += plain[child, k]
                for k in range(9):
                    outer[node, k] += outer[child, k]
                for k in range(18):
                    raw[node, k] += raw[child, k]
    for node in range(n_nodes):
        for k in range(3):
            c[k] = weighted[node, k] / area[node] if area[node] > 0 else plain[node, k] / count[node]
        for i in range(3):
            for j in range(3):
                first[node, 3 * i + j] = outer[node, 3 * i + j] - normal[node, i] * c[j]
            jk = 0
            for j in range(3):
                for k in range(j, 3):
                    second[node, 6 * i + jk] = (raw[node, 6 * i + jk] - c[j] * outer[node, 3 * i + k]
                                                - outer[node, 3 * i + j] * c[k] + normal[node, i] * c[j] * c[k])
                    jk += 1
        r2 = 0.0
        for slot in range(start[node], start[node] + count[node]):
            for corner in range(3):
                dx = corners[slot, 3 * corner] - origin[0] - c[0]
                dy = corners[slot, 3 * corner + 1] - origin[1] - c[1]
                dz = corners[slot, 3 * corner + 2] - origin[2] - c[2]
                d2 = dx * dx + dy * dy + dz * dz
                if d2 > r2:
                    r2 = d2
        radius[node] = math.sqrt(r2)
        for k in range(3):
            center[node, k] = c[k] + origin[k]


# ====================================================================== kernels: closest point


@kernel(inner=True)
def _point_triangle(px, py, pz, t, slot, out):
    """Ericson's region method: closest point of triangle ``slot`` to p.

    Writes (x, y, z, weight a, weight b, weight c) into ``out``; returns the squared distance.
    Degenerate triangles are handled: every division is guarded and the interior branch is
    reached only with positive weights.
    """
    ax, ay, az = t[slot, 0], t[slot, 1], t[slot, 2]
    abx, aby, abz = t[slot, 3] - ax, t[slot, 4] - ay, t[slot, 5] - az
    acx, acy, acz = t[slot, 6] - ax, t[slot, 7] - ay, t[slot, 8] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    u = 1.0
    v = 0.0
    w = 0.0
    if d1 <= 0.0 and d2 <= 0.0:
        pass
    else:
        bpx, bpy, bpz = px - t[slot, 3], py - t[slot, 4], pz - t[slot, 5]
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        cpx, cpy, cpz = px - t[slot, 6], py - t[slot, 7], pz - t[slot, 8]
        d5 = abx * cpx + aby * cpy + abz * cpz
        d6 = acx * cpx + acy * cpy + acz * cpz
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            u, v, w = 0.0, 1.0, 0.0
        elif d6 >= 0.0 and d5 <= d6:
            u, v, w = 0.0, 0.0, 1.0
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            den = d1 - d3
            s = d1 / den if den > 0.0 else 0.0
            u, v, w = 1.0 - s, s, 0.0
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            den = d2 - d6
            s = d2 / den if den > 0.0 else 0.0
            u, v, w = 1.0 - s, 0.0, s
        elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
            den = (d4 - d3) + (d5 - d6)
            s = (d4 - d3) / den if den > 0.0 else 0.0
            u, v, w = 0.0, 1.0 - s, s
        else:
            den = va + vb + vc
            v = vb / den
            w = vc / den
            u = 1.0 - v - w
    qx = ax + v * abx + w * acx
    qy = ay + v * aby + w * acy
    qz = az + v * abz + w * acz
    out[0] = qx
    out[1] = qy
    out[2] = qz
    out[3] = u
    out[4] = v
    out[5] = w
    dx, dy, dz = px - qx, py - qy, pz - qz
    return dx * dx + dy * dy + dz * dz


@kernel(inner=True)
def _box_distance2(box, node, px, py, pz):
    d2 = 0.0
    for k, p in ((0, px), (1, py), (2, pz)):
        if p < box[node, k]:
            d = box[node, k] - p
            d2 += d * d
        elif p > box[node, 3 + k]:
            d = p - box[node, 3 + k]
            d2 += d * d
    return d2


@kernel(inner=True)
def _push_nearer_last(stack, key, top, a, key_a, b, key_b, bound):
    """Push the children whose key is below ``bound``, the farther first so that the nearer one is
    popped (visited) first; returns the new stack top."""
    if key_a > key_b:
        a, key_a, b, key_b = b, key_b, a, key_a
    if key_b < bound:
        stack[top] = b
        key[top] = key_b
        top += 1
    if key_a < bound:
        stack[top] = a
        key[top] = key_a
        top += 1
    return top


@kernel
def _closest_points(points, order, corners, box, left, right, start, count, dist2, face, closest, bary):
    stack = np.empty(_STACK, np.int32)
    stack_d = np.empty(_STACK)
    best_out = np.empty(6)
    tmp = np.empty(6)
    previous = 0  # warm start: the previous query's nearest triangle
    for i in range(order.shape[0]):
        q = order[i]
        px, py, pz = points[q, 0], points[q, 1], points[q, 2]
        best = _point_triangle(px, py, pz, corners, previous, best_out)
        best_slot = previous
        stack[0] = 0
        stack_d[0] = _box_distance2(box, 0, px, py, pz)
        top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            if stack_d[top] >= best:
                continue
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    d2 = _point_triangle(px, py, pz, corners, slot, tmp)
                    if d2 < best:
                        best = d2
                        best_slot = slot
                        for k in range(6):
                            best_out[k] = tmp[k]
                continue
            b = right[node]
            da = _box_distance2(box, a, px, py, pz)
            db = _box_distance2(box, b, px, py, pz)
            if top + 2 > _STACK:
                return _STACK_OVERFLOW
            top = _push_nearer_last(stack, stack_d, top, a, da, b, db, best)
        previous = best_slot
        dist2[q] = best
        face[q] = best_slot
        for k in range(3):
            closest[q, k] = best_out[k]
            bary[q, k] = best_out[3 + k]
    return _OK


# ====================================================================== kernels: rays


@kernel(inner=True)
def _ray_triangle(ox, oy, oz, dx, dy, dz, t, slot, out):
    """Möller–Trumbore: ray parameter of the hit (inf for none); writes (u, v) into ``out``."""
    ax, ay, az = t[slot, 0], t[slot, 1], t[slot, 2]
    e1x, e1y, e1z = t[slot, 3] - ax, t[slot, 4] - ay, t[slot, 5] - az
    e2x, e2y, e2z = t[slot, 6] - ax, t[slot, 7] - ay, t[slot, 8] - az
    px = dy * e2z - dz * e2y
    py = dz * e2x - dx * e2z
    pz = dx * e2y - dy * e2x
    det = e1x * px + e1y * py + e1z * pz
    if abs(det) <= 1e-300:
        return np.inf
    inv = 1.0 / det
    sx, sy, sz = ox - ax, oy - ay, oz - az
    u = (sx * px + sy * py + sz * pz) * inv
    if u < 0.0 or u > 1.0:
        return np.inf
    qx = sy * e1z - sz * e1y
    qy = sz * e1x - sx * e1z
    qz = sx * e1y - sy * e1x
    v = (dx * qx + dy * qy + dz * qz) * inv
    if v < 0.0 or u + v > 1.0:
        return np.inf
    hit = (e2x * qx + e2y * qy + e2z * qz) * inv
    if hit < 0.0:
        return np.inf
    out[0] = u
    out[1] = v
    return hit


@kernel(inner=True)
def _ray_box(box, node, ox, oy, oz, ix, iy, iz, t_max):
    """Entry parameter of the ray into the node box (slab test), inf when it misses before t_max."""
    t0 = 0.0
    t1 = t_max
    for k, o, inv in ((0, ox, ix), (1, oy, iy), (2, oz, iz)):
        a = (box[node, k] - o) * inv
        b = (box[node, 3 + k] - o) * inv
        if a > b:
            a, b = b, a
        if a > t0:
            t0 = a
        if b < t1:
            t1 = b
        if t0 > t1:
            return np.inf
    return t0


@kernel
def _first_hits(origins, directions, inverse, order, corners, box, left, right, start, count, t, face, bary):
    stack = np.empty(_STACK, np.int32)
    stack_t = np.empty(_STACK)
    uv = np.empty(2)
    for i in range(order.shape[0]):
        r = order[i]
        ox, oy, oz = origins[r, 0], origins[r, 1], origins[r, 2]
        dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
        ix, iy, iz = inverse[r, 0], inverse[r, 1], inverse[r, 2]
        best = np.inf
        best_slot = -1
        bu = 0.0
        bv = 0.0
        t_root = _ray_box(box, 0, ox, oy, oz, ix, iy, iz, np.inf)
        top = 0
        if t_root < np.inf:
            stack[0] = 0
            stack_t[0] = t_root
            top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            if stack_t[top] > best:
                continue
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    hit = _ray_triangle(ox, oy, oz, dx, dy, dz, corners, slot, uv)
                    if hit < best:
                        best = hit
                        best_slot = slot
                        bu = uv[0]
                        bv = uv[1]
                continue
            b = right[node]
            ta = _ray_box(box, a, ox, oy, oz, ix, iy, iz, best)
            tb = _ray_box(box, b, ox, oy, oz, ix, iy, iz, best)
            if top + 2 > _STACK:
                return _STACK_OVERFLOW
            top = _push_nearer_last(stack, stack_t, top, a, ta, b, tb, np.inf)
        if best_slot >= 0:
            t[r] = best
            face[r] = best_slot
            bary[r, 0] = 1.0 - bu - bv
            bary[r, 1] = bu
            bary[r, 2] = bv
    return _OK


@kernel
def _hit_counts(origins, directions, inverse, order, corners, box, left, right, start, count, counts):
    stack = np.empty(_STACK, np.int32)
    uv = np.empty(2)
    for i in range(order.shape[0]):
        r = order[i]
        ox, oy, oz = origins[r, 0], origins[r, 1], origins[r, 2]
        dx, dy, dz = directions[r, 0], directions[r, 1], directions[r, 2]
        ix, iy, iz = inverse[r, 0], inverse[r, 1], inverse[r, 2]
        hits = 0
        top = 0
        if _ray_box(box, 0, ox, oy, oz, ix, iy, iz, np.inf) < np.inf:
            stack[0] = 0
            top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    if _ray_triangle(ox, oy, oz, dx, dy, dz, corners, slot, uv) < np.inf:
                        hits += 1
                continue
            if top + 2 > _STACK:
                return _STACK_OVERFLOW
            for child in (a, right[node]):
                if _ray_box(box, child, ox, oy, oz, ix, iy, iz, np.inf) < np.inf:
                    stack[top] = child
                    top += 1
        counts[r] = hits
    return _OK


# ====================================================================== kernels: winding numbers


@kernel(inner=True)
def _solid_angle(px, py, pz, t, slot):
    """Signed solid angle of triangle ``slot`` seen from p (Van Oosterom–Strackee)."""
    ax, ay, az = t[slot, 0] - px, t[slot, 1] - py, t[slot, 2] - pz
    bx, by, bz = t[slot, 3] - px, t[slot, 4] - py, t[slot, 5] - pz
    cx, cy, cz = t[slot, 6] - px, t[slot, 7] - py, t[slot, 8] - pz
    la = math.sqrt(ax * ax + ay * ay + az * az)
    lb = math.sqrt(bx * bx + by * by + bz * bz)
    lc = math.sqrt(cx * cx + cy * cy + cz * cz)
    det = ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    den = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la
           + (cx * ax + cy * ay + cz * az) * lb)
    return 2.0 * math.atan2(det, den)


@kernel
def _winding_numbers(points, order, corners, left, right, start, count, normal, center, radius, first, second,
                     beta, winding):
    stack = np.empty(_STACK, np.int32)
    inv4pi = 1.0 / (4.0 * math.pi)
    for i in range(order.shape[0]):
        q = order[i]
        px, py, pz = points[q, 0], points[q, 1], points[q, 2]
        total = 0.0
        stack[0] = 0
        top = 1
        while top > 0:
            top -= 1
            node = stack[top]
            r = (center[node, 0] - px, center[node, 1] - py, center[node, 2] - pz)
            r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
            if r2 > (beta * radius[node]) ** 2:
                total += _far_field(normal, first, second, node, r, r2) * inv4pi
                continue
            a = left[node]
            if a < 0:
                for slot in range(start[node], start[node] + count[node]):
                    total += _solid_angle(px, py, pz, corners, slot) * inv4pi
                continue
            if top + 2 > _STACK:
                return _STACK_OVERFLOW
            stack[top] = a
            stack[top + 1] = right[node]
            top += 2
        winding[q] = total
    return _OK


@kernel(inner=True)
def _far_field(normal, first, second, node, r, r2):
    """Σ_f ∫ n·(x − q)/|x − q|³ dA of a node, Taylor-expanded about its centroid (r = p̃ − q).

    With K(r) = r/|r|³ and d = x − p̃: K(r + d) ≈ K + ∂_j K d_j + ½ ∂_j∂_k K d_j d_k, where
    ∂_j K_i = δ_ij/r³ − 3 r_i r_j/r⁵ and
    ∂_k∂_j K_i = −3(δ_ij r_k + δ_ik r_j + δ_jk r_i)/r⁵ + 15 r_i r_j r_k/r⁷.
    """
    d = math.sqrt(r2)
    inv3 = 1.0 / (r2 * d)
    inv5 = inv3 / r2
    total = (normal[node, 0] * r[0] + normal[node, 1] * r[1] + normal[node, 2] * r[2]) * inv3
    trace = 0.0
    rmr = 0.0
    for i in range(3):
        trace += first[node, 4 * i]
        for j in range(3):
            rmr += r[i] * first[node, 3 * i + j] * r[j]
    total += trace * inv3 - 3.0 * rmr * inv5
    # second order: T_ijk symmetric in jk, stored as (xx, xy, xz, yy, yz, zz)
    t_iik = 0.0  # Σ_ik T_iik r_k
    t_ijj = 0.0  # Σ_i r_i Σ_j T_ijj
    t_rrr = 0.0  # Σ T_ijk r_i r_j r_k
    for i in range(3):
        jk = 0
        for j in range(3):
            for k in range(j, 3):
                value = second[node, 6 * i + jk]
                jk += 1
                weight = 1.0 if j == k else 2.0
                t_rrr += weight * value * r[i] * r[j] * r[k]
                if j == k:
                    t_ijj += r[i] * value
                if j == i:
                    t_iik += value * r[k]
                elif k == i:
                    t_iik += value * r[j]
    total += 0.5 * (-3.0 * (2.0 * t_iik + t_ijj) * inv5 + 15.0 * t_rrr * inv5 / r2)
    return total


# ====================================================================== kernels: triangle pairs


@kernel(inner=True)
def _segment_segment2(px, py, pz, qx, qy, qz, ax, ay, az, bx, by, bz):
    """Squared distance between segments pq and ab (Ericson §5.1.9, degenerate cases guarded)."""
    d1x, d1y, d1z = qx - px, qy - py, qz - pz
    d2x, d2y, d2z = bx - ax, by - ay, bz - az
    rx, ry, rz = px - ax, py - ay, pz - az
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    if a <= 0.0 and e <= 0.0:
        s = 0.0
        t = 0.0
    elif a <= 0.0:
        s = 0.0
        t = min(max(f / e, 0.0), 1.0)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= 0.0:
            t = 0.0
            s = min(max(-c / a, 0.0), 1.0)
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            den = a * e - b * b
            s = min(max((b * f - c * e) / den, 0.0), 1.0) if den > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = min(max(-c / a, 0.0), 1.0)
            elif t > 1.0:
                t = 1.0
                s = min(max((b - c) / a, 0.0), 1.0)
    dx = px + d1x * s - (ax + d2x * t)
    dy = py + d1y * s - (ay + d2y * t)
    dz = pz + d1z * s - (az + d2z * t)
    return dx * dx + dy * dy + dz * dz


@kernel(inner=True)
def _edge_meets_triangle(t1, i, c0, c1, t2, j, eps, tmp):
    """Whether the edge from corner c0 to corner c1 of triangle i comes within ``eps`` of triangle j.

    The segment–triangle distance is 0 when the segment crosses the plane inside the triangle,
    else the least of its end points' distances to the triangle and its distances to the edges.
    """
    eps2 = eps * eps
    px, py, pz = t1[i, 3 * c0], t1[i, 3 * c0 + 1], t1[i, 3 * c0 + 2]
    qx, qy, qz = t1[i, 3 * c1], t1[i, 3 * c1 + 1], t1[i, 3 * c1 + 2]
    ax, ay, az = t2[j, 0], t2[j, 1], t2[j, 2]
    bx, by, bz = t2[j, 3], t2[j, 4], t2[j, 5]
    cx, cy, cz = t2[j, 6], t2[j, 7], t2[j, 8]
    ux, uy, uz = bx - ax, by - ay, bz - az
    vx, vy, vz = cx - ax, cy - ay, cz - az
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    dp = nx * (px - ax) + ny * (py - ay) + nz * (pz - az)
    dq = nx * (qx - ax) + ny * (qy - ay) + nz * (qz - az)
    if (dp < 0.0 < dq) or (dq < 0.0 < dp):
        s = dp / (dp - dq)
        if _point_triangle(px + s * (qx - px), py + s * (qy - py), pz + s * (qz - pz), t2, j, tmp) <= eps2:
            return True
    if _point_triangle(px, py, pz, t2, j, tmp) <= eps2 or _point_triangle(qx, qy, qz, t2, j, tmp) <= eps2:
        return True
    return (_segment_segment2(px, py, pz, qx, qy, qz, ax, ay, az, bx, by, bz) <= eps2
            or _segment_segment2(px, py, pz, qx, qy, qz, bx, by, bz, cx, cy, cz) <= eps2
            or _segment_segment2(px, py, pz, qx, qy, qz, cx, cy, cz, ax, ay, az) <= eps2)


@kernel(inner=True)
def _separated_by_plane(t1, i, t2, j, eps, skip):
    """The corners of triangle j (except those whose bit is set in ``skip``) all lie farther than
    ``eps`` on one side of the plane of triangle i."""
    ux, uy, uz = t1[i, 3] - t1[i, 0], t1[i, 4] - t1[i, 1], t1[i, 5] - t1[i, 2]
    vx, vy, vz = t1[i, 6] - t1[i, 0], t1[i, 7] - t1[i, 1], t1[i, 8] - t1[i, 2]
    nx, ny, nz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    if length == 0.0:
        return False
    above = 0
    below = 0
    tested = 0
    for corner in range(3):
        if skip & (1 << corner):
            continue
        tested += 1
        d = (nx * (t2[j, 3 * corner] - t1[i, 0]) + ny * (t2[j, 3 * corner + 1] - t1[i, 1])
             + nz * (t2[j, 3 * corner + 2] - t1[i, 2])) / length
        if d > eps:
            above += 1
        elif d < -eps:
            below += 1
    return tested > 0 and (above == tested or below == tested)


@kernel(inner=True)
def _triangles_meet(t1, i, idx1, t2, j, idx2, check_shared, eps, tmp):
    """Whether triangles i (of t1) and j (of t2) intersect, judged beyond shared vertices when
    ``check_shared`` (see :meth:`BVH.overlapping_pairs`)."""
    shared = 0
    a = -1
    b = -1
    mask1 = 0
    mask2 = 0
    if check_shared:
        for ci in range(3):
            for cj in range(3):
                if idx1[i, ci] == idx2[j, cj]:
                    shared += 1
                    a = ci
                    b = cj
                    mask1 |= 1 << ci
                    mask2 |= 1 << cj
    # the shared corners lie on both planes; the others decide whether a triangle stays on one
    # side of the other's plane (then the two meet at most in what they share)
    if _separated_by_plane(t1, i, t2, j, eps, mask2) or _separated_by_plane(t2, j, t1, i, eps, mask1):
        return False
    if shared == 0:
        for k in range(3):
            if (_edge_meets_triangle(t1, i, k, (k + 1) % 3, t2, j, eps, tmp)
                    or _edge_meets_triangle(t2, j, k, (k + 1) % 3, t1, i, eps, tmp)):
                return True
        return False
    if shared == 1:
        # only the edges opposite the shared vertex can reach beyond it
        return (_edge_meets_triangle(t1, i, (a + 1) % 3, (a + 2) % 3, t2, j, eps, tmp)
                or _edge_meets_triangle(t2, j, (b + 1) % 3, (b + 2) % 3, t1, i, eps, tmp))
    if shared == 2:
        return _folded(t1, i, _free_corner(mask1), t2, j, _free_corner(mask2), eps)
    return True  # the same three vertices: coincident triangles


@kernel(inner=True)
def _free_corner(mask):
    """The corner (0, 1, 2) whose bit is not set in a mask with two bits set."""
    if not mask & 1:
        return 0
    return 1 if not mask & 2 else 2


@kernel(inner=True)
def _folded(t1, i, free1, t2, j, free2, eps):
    """Triangles sharing an edge overlap when coplanar within ``eps`` with their free corners
    (``free1`` of i, ``free2`` of j) on the same side of the edge."""
    e0 = (free1 + 1) % 3
    e1 = (free1 + 2) % 3
    ex = t1[i, 3 * e1] - t1[i, 3 * e0]
    ey = t1[i, 3 * e1 + 1] - t1[i, 3 * e0 + 1]
    ez = t1[i, 3 * e1 + 2] - t1[i, 3 * e0 + 2]
    fx = t1[i, 3 * free1] - t1[i, 3 * e0]
    fy = t1[i, 3 * free1 + 1] - t1[i, 3 * e0 + 1]
    fz = t1[i, 3 * free1 + 2] - t1[i, 3 * e0 + 2]
    gx = t2[j, 3 * free2] - t1[i, 3 * e0]
    gy = t2[j, 3 * free2 + 1] - t1[i, 3 * e0 + 1]
    gz = t2[j, 3 * free2 + 2] - t1[i, 3 * e0 + 2]
    nx, ny, nz = ey * fz - ez * fy, ez * fx - ex * fz, ex * fy - ey * fx
    length = math.sqrt(nx * nx + ny * ny + nz * nz)
    if length == 0.0 or abs(nx * gx + ny * gy + nz * gz) / length > eps:
        return False
    # same side: the components of f and g along the in-plane edge normal e × n agree in sign
    sx, sy, sz = ey * nz - ez * ny, ez * nx - ex * nz, ex * ny - ey * nx
    return (sx * fx + sy * fy + sz * fz) * (sx * gx + sy * gy + sz * gz) > 0.0


@kernel(inner=True)
def _boxes_overlap(box1, a, box2, b, eps):
    for k in range(3):
        if box1[a, k] > box2[b, 3 + k] + eps or box2[b, k] > box1[a, 3 + k] + eps:
            return False
    return True


@kernel
def _overlapping_pairs(t1, idx1, box1, left1, right1, start1, count1,
                       t2, box2, left2, right2, start2, count2, same, eps, pairs):
    """Box-overlap traversal of two trees (or one tree against itself when ``same``).

    Writes up to ``len(pairs)`` (slot in tree 1, slot in tree 2) rows and returns how many pairs
    there are (so the caller can retry with a larger buffer), or −1 when the stack overflows.
    """
    stack = np.empty((_PAIR_STACK, 2), np.int32)
    tmp = np.empty(6)
    found = 0
    stack[0, 0] = 0
    stack[0, 1] = 0
    top = 1
    while top > 0:
        top -= 1
        a = stack[top, 0]
        b = stack[top, 1]
        if same and a == b:
            if left1[a] < 0:
                for i in range(start1[a], start1[a] + count1[a]):
                    for j in range(i + 1, start1[a] + count1[a]):
                        if _triangles_meet(t1, i, idx1, t1, j, idx1, True, eps, tmp):
                            found = _record(pairs, found, i, j)
                continue
            if top + 3 > _PAIR_STACK:
                return -1
            la, ra = left1[a], right1[a]
            stack[top, 0], stack[top, 1] = la, la
            stack[top + 1, 0], stack[top + 1, 1] = ra, ra
            stack[top + 2, 0], stack[top + 2, 1] = la, ra
            top += 3
            continue
        if not _boxes_overlap(box1, a, box2, b, eps):
            continue
        leaf_a = left1[a] < 0
        leaf_b = left2[b] < 0
        if leaf_a and leaf_b:
            for i in range(start1[a], start1[a] + count1[a]):
                for j in range(start2[b], start2[b] + count2[b]):
                    # vertex indices are compared only within one mesh (``same``)
                    if _triangles_meet(t1, i, idx1, t2, j, idx1, same, eps, tmp):
                        found = _record(pairs, found, i, j)
            continue
        if top + 2 > _PAIR_STACK:
            return -1
        if leaf_b or (not leaf_a and count1[a] >= count2[b]):
            stack[top, 0], stack[top, 1] = left1[a], b
            stack[top + 1, 0], stack[top + 1, 1] = right1[a], b
        else:
            stack[top, 0], stack[top, 1] = a, left2[b]
            stack[top + 1, 0], stack[top + 1, 1] = a, right2[b]
        top += 2
    return found


@kernel(inner=True)
def _record(pairs, found, i, j):
    """Store pair (i, j) as row ``found`` if there is room; the count goes on regardless."""
    if found < pairs.shape[0]:
        pairs[found, 0] = i
        pairs[found, 1] = j
    return found + 1
