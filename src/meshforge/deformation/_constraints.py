"""Which vertices a deformation moves: handles, anchors, the region of interest, and their checks."""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..mesh import Mesh

__all__ = ["region_of_interest", "handle_arrays", "vertex_ids", "Constraints"]


def region_of_interest(mesh: Mesh, vertices: ArrayLike, *, rings: int | None = None,
                       distance: float | None = None) -> NDArray[np.bool_]:
    """(V,) bool mask of the vertices within ``rings`` edges or a ``distance`` of ``vertices``.

    ``rings=k``: the k-ring neighbourhood (breadth-first over the edges).  ``distance=r``: the
    vertices whose shortest path along the edges to one of them is at most r (Dijkstra over edge
    lengths: an upper bound of the geodesic distance, a few percent above it on a regular
    triangulation).  Give exactly one of the two.  The given vertices are always inside.

    Parameters
    ----------
    mesh : Mesh
    vertices : vertex indices
        Where the region grows from: typically the handle vertices.
    rings : int, optional
        Number of edge rings (>= 0).
    distance : float, optional
        Radius in mesh units (>= 0).
    """
    from scipy.sparse.csgraph import dijkstra

    start = vertex_ids(mesh, vertices, "vertices")
    if (rings is None) == (distance is None):
        raise ParameterError("region_of_interest: give exactly one of rings= or distance=")
    if rings is not None:
        if int(rings) != rings or rings < 0:
            raise ParameterError(f"rings must be a non-negative integer, got {rings!r}")
        lengths, limit = np.ones(len(mesh.edges)), float(rings) + 0.5
    else:
        from ..errors import check_real

        assert distance is not None  # exactly one of rings= and distance= is given (checked above)
        limit = check_real("distance", distance, minimum=0.0)
        lengths = np.maximum(mesh.edge_lengths, np.finfo(float).tiny)   # csgraph drops explicit zeros
    mask = np.zeros(mesh.n_vertices, dtype=bool)
    if len(start) == 0:
        return mask
    edges = mesh.edges
    graph = sp.csr_array((lengths, (edges[:, 0], edges[:, 1])), shape=(mesh.n_vertices,) * 2)
    reach = dijkstra(graph, directed=False, indices=start, min_only=True, limit=limit)
    mask[np.isfinite(reach) & (reach <= limit)] = True
    mask[start] = True
    return mask


def vertex_ids(mesh: Mesh, values: ArrayLike | None, what: str) -> NDArray[np.int64]:
    """``values`` (indices or a (V,) bool mask) as sorted unique int64 vertex indices, checked."""
    if values is None:
        return np.zeros(0, dtype=np.int64)
    array = np.asarray(values)
    if array.dtype == bool:
        if array.shape != (mesh.n_vertices,):
            raise ParameterError(f"{what}: a bool mask needs one entry per vertex ({mesh.n_vertices}), "
                                 f"got shape {array.shape}")
        return np.flatnonzero(array)
    if array.size == 0:
        return np.zeros(0, dtype=np.int64)
    if array.ndim > 1 or not (np.issubdtype(array.dtype, np.integer)
                              or (np.issubdtype(array.dtype, np.floating) and np.all(array == np.round(array)))):
        raise ParameterError(f"{what} must be vertex indices or a bool mask, got {values!r:.80}")
    ids = array.astype(np.int64).ravel()
    bad = ids[(ids < 0) | (ids >= mesh.n_vertices)]
    if len(bad):
        raise ParameterError(f"{what}: vertex {int(bad[0])} does not exist (the mesh has {mesh.n_vertices} "
                             "vertices, 0 .. {})".format(mesh.n_vertices - 1))
    return np.unique(ids)


def handle_arrays(mesh: Mesh, handles: Any) -> tuple[NDArray[np.int64], NDArray[np.float64] | None]:
    """``handles`` as (ids (H,) int64, positions (H, 3) or None).

    Accepts a mapping {vertex: position} or a sequence of vertex ids (positions given later).
    """
    if isinstance(handles, dict):
        keys = list(handles)
        positions = [handles[k] for k in keys]
    else:
        keys, positions = (list(np.asarray(handles).ravel()) if handles is not None else []), None
    ids = np.empty(len(keys), dtype=np.int64)
    for n, key in enumerate(keys):
        try:
            vertex = int(key)
        except (TypeError, ValueError):
            raise ParameterError(f"handles: {key!r} is not a vertex index") from None
        if vertex != key and not (isinstance(key, (np.integer, np.floating, float)) and float(key) == vertex):
            raise ParameterError(f"handles: {key!r} is not a vertex index")
        if not 0 <= vertex < mesh.n_vertices:
            raise ParameterError(f"handles: vertex {vertex} does not exist (the mesh has {mesh.n_vertices} "
                                 f"vertices, 0 .. {mesh.n_vertices - 1})")
        ids[n] = vertex
    if len(np.unique(ids)) != len(ids):
        values, counts = np.unique(ids, return_counts=True)
        raise ParameterError(f"handles: vertex {int(values[counts > 1][0])} is given twice")
    if positions is None:
        return ids, None
    return ids, handle_positions(positions, ids)


def handle_positions(positions: Any, ids: NDArray[np.int64]) -> NDArray[np.float64]:
    """(H, 3) finite float64 positions for the handle ``ids``, or a ParameterError naming the bad entry."""
    if isinstance(positions, dict):
        missing = [int(v) for v in ids if int(v) not in {int(k) for k in positions}]
        if missing or len(positions) != len(ids):
            raise ParameterError(f"positions: give one position for each handle vertex {ids.tolist()}, "
                                 f"got keys {sorted(int(k) for k in positions)}")
        lookup = {int(k): value for k, value in positions.items()}
        positions = [lookup[int(v)] for v in ids]
    if isinstance(positions, np.ndarray) and positions.shape == (len(ids), 3) and positions.dtype.kind in "fiu":
        fast = positions.astype(np.float64)           # the per-frame call of an interactive drag: no loop
        if np.all(np.isfinite(fast)):
            return fast
    out = np.empty((len(ids), 3))
    if not isinstance(positions, np.ndarray) and len(positions) != len(ids):
        raise ParameterError(f"positions: {len(ids)} handles but {len(positions)} positions")
    for n, value in enumerate(positions):
        try:
            point = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            point = None
        if point is None or point.shape != (3,) or not np.all(np.isfinite(point)):
            raise ParameterError(f"handles: the position of vertex {int(ids[n])} must be three finite numbers "
                                 f"[x, y, z], got {value!r:.80}")
        out[n] = point
    return out


class Constraints:
    """The vertex roles of one deformation problem.

    ``unknown``: vertices solved for (in the region, not hard-constrained, not isolated);
    ``known``: every other vertex, held at ``known_positions(handle_positions)``; ``soft``:
    the handle and anchor vertices pulled to their targets with weight ω (soft constraints
    only; then they are unknowns too).
    """

    def __init__(self, mesh: Mesh, handles: NDArray[np.int64], anchors: ArrayLike | None, region: ArrayLike | None, *,
                 constraint: str, degree: NDArray[np.float64]) -> None:
        n = mesh.n_vertices
        self.n = n
        self.handles = handles
        self.anchors = vertex_ids(mesh, anchors, "anchors")
        both = np.intersect1d(self.handles, self.anchors)
        if len(both):
            raise ParameterError(f"vertex {int(both[0])} is both a handle and an anchor")
        in_region = np.ones(n, dtype=bool)
        if region is not None:
            in_region = np.zeros(n, dtype=bool)
            in_region[vertex_ids(mesh, region, "region")] = True
            in_region[handles] = True
        in_region &= degree > 0          # isolated vertices have no equation: they stay
        constrained = np.zeros(n, dtype=bool)
        constrained[handles] = True
        constrained[self.anchors] = True
        if constraint == "hard":
            unknown = in_region & ~constrained
            self.soft = np.zeros(0, dtype=np.int64)
        else:
            unknown = in_region
            self.soft = np.flatnonzero(constrained & in_region)
        self.unknown = np.flatnonzero(unknown)
        self.known = np.flatnonzero(~unknown)
        self.rest = np.asarray(mesh.vertices, dtype=np.float64)
        self._known_handle = _positions_in(self.known, handles)   # -1 where the known vertex is no handle
        self._soft_handle = _positions_in(self.soft, handles)     # -1 where the soft vertex is an anchor

    def known_positions(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """(K, 3) positions of the known vertices with the handles at ``positions``."""
        return _with_handles(self.rest[self.known], self._known_handle, positions)

    def soft_targets(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """(S, 3) target positions of the soft-constrained vertices."""
        return _with_handles(self.rest[self.soft], self._soft_handle, positions)

    def check_determined(self, mesh: Mesh, *, similarity: bool, what: str) -> None:
        """Every connected part with unknowns must hold a constraint (three non-collinear ones for
        the similarity-invariant editor, whose energy a global similarity leaves unchanged)."""
        from scipy.sparse.csgraph import connected_components

        if not len(self.unknown):
            return
        edges = mesh.edges
        graph = sp.coo_array((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(self.n, self.n))
        _, labels = connected_components(graph, directed=False)
        held = np.zeros(self.n, dtype=bool)
        held[self.known] = True
        held[self.soft] = True
        for part in np.unique(labels[self.unknown]):
            points = self.rest[(labels == part) & held]
            if not similarity:
                ok = len(points) > 0
            else:
                centred = points - points.mean(axis=0) if len(points) else points
                scale = np.abs(centred).max() if len(points) else 0.0
                ok = len(points) >= 3 and scale > 0 and np.linalg.matrix_rank(centred / scale, tol=1e-9) >= 2
            if not ok:
                vertex = int(self.unknown[labels[self.unknown] == part][0])
                need = "three constrained vertices not on one line" if similarity else "a constrained vertex"
                raise ParameterError(
                    f"{what}: the connected part holding vertex {vertex} has {len(points)} constrained vertices "
                    f"(handles, anchors or vertices outside the region) but needs {need}; add anchors")


def _positions_in(values: NDArray[np.int64], table: NDArray[np.int64]) -> NDArray[np.int64]:
    """For each of ``values``, its index in ``table`` (-1 where absent)."""
    out = np.full(len(values), -1, dtype=np.int64)
    if len(table) == 0 or len(values) == 0:
        return out
    order = np.argsort(table, kind="stable")
    where = np.minimum(np.searchsorted(table, values, sorter=order), len(table) - 1)
    hit = table[order[where]] == values
    out[hit] = order[where[hit]]
    return out


def _with_handles(points: NDArray[np.float64], handle_index: NDArray[np.int64], positions: NDArray[np.float64]) -> NDArray[np.float64]:
    points = points.copy()
    is_handle = handle_index >= 0
    points[is_handle] = positions[handle_index[is_handle]]
    return points
