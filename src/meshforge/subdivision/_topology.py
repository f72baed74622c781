"""Connectivity bookkeeping shared by all schemes: edges, edge-corner maps, fans, refinements.

:class:`Topology` is the flat-array view of one subdivision level: corners (the face list in
CSR order), the unique undirected edges, the edge of every corner (corner → next corner) and
what is derived from them (faces per edge, the corners of each edge, vertex fans, boundary
neighbours).  Level 0 reuses the edges cached on the input :class:`~meshforge.Mesh`; the
levels after it are built *analytically* by :func:`split_triangles` (1-to-4) and
:func:`split_polygons` (the Catmull-Clark split), which know which child edge comes from which
parent edge or face, so no level after the first sorts anything.

Conventions of the refinements (all schemes that use them share the numbering):

* child vertices: old vertices first (``0..V-1``), then one per edge (``V + e``), then — for
  the polygon split — one per face (``V + E + f``);
* child edges: edge ``e = (p, q)`` becomes ``2e = (p, V+e)`` and ``2e+1 = (q, V+e)``; new
  edges inside faces follow (``2E + 3f + k`` for triangles, ``2E + c`` per corner for polygons);
* every child face keeps the orientation of its parent.
"""

from __future__ import annotations

from functools import cached_property

from collections.abc import Callable
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import InconsistentOrientationError, NonManifoldEdgeError, NonManifoldVertexError, ParameterError
from ._stencil import Stencil

if TYPE_CHECKING:
    from ..mesh import Mesh

__all__ = ["Topology", "split_triangles", "split_polygons"]

INDEX = np.int32  # as Mesh stores indices; the refinements check that counts fit
_LIMIT = np.iinfo(INDEX).max


class Topology:
    """Faces, edges and corner-edge incidence of one level (arrays only, no Python objects)."""

    edges: NDArray[np.int32]  # set in __init__, or on first use from the edge source
    corner_edges: NDArray[np.int32]

    def __init__(self, n_vertices: int, corner_vertex: ArrayLike, face_offsets: ArrayLike,
                 edges: ArrayLike | Callable[[], tuple[ArrayLike, ArrayLike]], corner_edges: ArrayLike | None = None,
                 degree: int | None = None) -> None:
        """``edges`` may be a callable returning ``(edges, corner_edges)``: a refinement's last
        level then never pays for an edge table nobody reads."""
        self.n_vertices = int(n_vertices)
        self.corner_vertex = np.asarray(corner_vertex, dtype=INDEX)
        self.face_offsets = np.asarray(face_offsets, dtype=INDEX)
        if callable(edges):
            self._edge_source = edges
        else:
            self.edges = np.asarray(edges, dtype=INDEX)
            self.corner_edges = np.asarray(corner_edges, dtype=INDEX)
        if degree is None:
            d = np.diff(self.face_offsets)
            degree = int(d[0]) if len(d) and np.all(d == d[0]) else None
        self.degree = degree

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mesh(cls, mesh: Mesh) -> Topology:
        """Level 0: the mesh's own (cached) ``edges`` and ``corner_edges``; raises on edges in
        more than two faces."""
        topo = cls(mesh.n_vertices, mesh.face_indices, mesh.face_offsets, mesh.edges, mesh.corner_edges,
                   mesh.uniform_degree)
        topo.check_manifold_edges()
        return topo

    @classmethod
    def from_faces(cls, n_vertices: int, corner_vertex: ArrayLike, face_offsets: ArrayLike) -> Topology:
        """Edges from scratch (one sort): unique ``(min, max)`` pairs sorted like ``Mesh.edges``."""
        corner_vertex = np.asarray(corner_vertex, dtype=INDEX)
        face_offsets = np.asarray(face_offsets, dtype=INDEX)
        nxt = _corner_next(face_offsets, len(corner_vertex))
        a, b = corner_vertex.astype(np.int64), corner_vertex[nxt].astype(np.int64)
        n = max(n_vertices, 1)
        keys = np.minimum(a, b) * n + np.maximum(a, b)
        unique, inverse = np.unique(keys, return_inverse=True)
        edges = np.stack([unique // n, unique % n], axis=1)
        return cls(n_vertices, corner_vertex, face_offsets, edges, inverse.ravel())

    def __getattr__(self, name: str) -> NDArray[np.int32]:
        if name in ("edges", "corner_edges") and "_edge_source" in self.__dict__:
            edges, corner_edges = self.__dict__.pop("_edge_source")()
            self.edges = np.asarray(edges, dtype=INDEX)
            self.corner_edges = np.asarray(corner_edges, dtype=INDEX)
            return cast("NDArray[np.int32]", self.__dict__[name])  # one of the two just set
        raise AttributeError(name)

    # ------------------------------------------------------------------ sizes
    @property
    def n_faces(self) -> int:
        return len(self.face_offsets) - 1

    @property
    def n_corners(self) -> int:
        return len(self.corner_vertex)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    # ------------------------------------------------------------------ per-corner arrays
    @cached_property
    def face_degrees(self) -> np.ndarray:
        return np.diff(self.face_offsets)

    @cached_property
    def corner_face(self) -> np.ndarray:
        if self.degree is not None:
            return np.arange(self.n_corners, dtype=INDEX) // self.degree
        return np.repeat(np.arange(self.n_faces, dtype=INDEX), self.face_degrees)

    @cached_property
    def corner_next(self) -> np.ndarray:
        return _corner_next(self.face_offsets, self.n_corners)

    @cached_property
    def corner_prev(self) -> np.ndarray:
        prev = np.arange(-1, self.n_corners - 1, dtype=INDEX)
        prev[self.face_offsets[:-1]] = self.face_offsets[1:] - 1
        return prev

    @cached_property
    def corner_side(self) -> np.ndarray:
        """(C,) 0 when the corner's vertex is ``edges[e, 0]`` of its outgoing edge e, else 1."""
        side: NDArray[np.int32] = (self.edges[self.corner_edges, 1] == self.corner_vertex).astype(INDEX)
        return side

    # ------------------------------------------------------------------ edges
    @cached_property
    def edge_face_count(self) -> np.ndarray:
        return np.bincount(self.corner_edges, minlength=self.n_edges)

    @cached_property
    def boundary_edge(self) -> NDArray[np.bool_]:
        return cast("NDArray[np.bool_]", self.edge_face_count == 1)  # ndarray.__eq__ is typed Any

    @cached_property
    def edge_corners(self) -> np.ndarray:
        """(E, 2) the corners whose outgoing edge is e (second is -1 on boundary edges).

        O(C) without sorting: scatter every corner into its edge slot (one of them survives,
        it does not matter which), then scatter the corners that did not survive into the
        second slot.
        """
        idx = np.arange(self.n_corners, dtype=INDEX)
        first = np.full(self.n_edges, -1, dtype=INDEX)
        first[self.corner_edges] = idx
        rest = idx[first[self.corner_edges] != idx]
        second = np.full(self.n_edges, -1, dtype=INDEX)
        second[self.corner_edges[rest]] = rest
        return np.stack([first, second], axis=1)

    @cached_property
    def corner_other(self) -> np.ndarray:
        """(C,) the corner of the neighbouring face on the same edge (-1 across the boundary)."""
        ec = self.edge_corners[self.corner_edges]
        me = np.arange(self.n_corners, dtype=INDEX)
        return np.where(ec[:, 0] == me, ec[:, 1], ec[:, 0])

    def check_manifold_edges(self) -> None:
        bad = np.flatnonzero(self.edge_face_count > 2)
        if len(bad):
            raise NonManifoldEdgeError(
                self.edges[bad],
                "subdivision needs every edge in at most two faces; run `meshforge repair` to split them",
            )

    # ------------------------------------------------------------------ vertices
    @cached_property
    def valence(self) -> np.ndarray:
        """(V,) number of incident edges."""
        return np.bincount(self.edges.ravel(), minlength=self.n_vertices)

    @cached_property
    def vertex_face_count(self) -> np.ndarray:
        return np.bincount(self.corner_vertex, minlength=self.n_vertices)

    @cached_property
    def boundary_vertex(self) -> np.ndarray:
        mask = np.zeros(self.n_vertices, dtype=bool)
        mask[self.edges[self.boundary_edge].ravel()] = True
        return mask

    @cached_property
    def edge_ends(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(rows, cols, edge) of both directed ends of every edge: row i gets neighbour j."""
        e0, e1 = self.edges[:, 0], self.edges[:, 1]
        edge = np.arange(self.n_edges, dtype=INDEX)
        return np.concatenate([e0, e1]), np.concatenate([e1, e0]), np.concatenate([edge, edge])

    def boundary_neighbours(self) -> np.ndarray:
        """(V, 2) the two boundary neighbours of each boundary vertex; -1 unless exactly two."""
        be = np.flatnonzero(self.boundary_edge)
        ends = np.concatenate([self.edges[be, 0], self.edges[be, 1]])
        others = np.concatenate([self.edges[be, 1], self.edges[be, 0]])
        slot = np.arange(len(ends))
        first = np.full(self.n_vertices, -1, dtype=INDEX)
        first[ends] = slot
        rest = slot[first[ends] != slot]
        second = np.full(self.n_vertices, -1, dtype=INDEX)
        second[ends[rest]] = rest
        count = np.bincount(ends, minlength=self.n_vertices)
        ok = count == 2
        out = np.full((self.n_vertices, 2), -1, dtype=INDEX)
        out[ok, 0] = others[first[ok]]
        out[ok, 1] = others[second[ok]]
        return out

    # ------------------------------------------------------------------ fans
    @cached_property
    def fans(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Corners around every vertex in rotational order.

        Returns ``(order, offsets, open)``: the corners of vertex v are
        ``order[offsets[v]:offsets[v+1]]``, each followed by the corner across its incoming
        edge (``other(prev(c))``); ``open[v]`` is true for boundary fans, which start at the
        corner whose outgoing edge is a boundary edge.  The walk advances all vertices at once,
        one corner per pass, so the number of passes is the largest valence.

        Raises :class:`NonManifoldVertexError` when the corners of a vertex form more than one
        fan and :class:`InconsistentOrientationError` when neighbouring faces disagree.
        """
        self._check_orientation()
        C, V = self.n_corners, self.n_vertices
        succ = self.corner_other[self.corner_prev]
        count = self.vertex_face_count
        offsets = np.zeros(V + 1, dtype=INDEX)
        np.cumsum(count, out=offsets[1:])
        start = np.full(V, -1, dtype=INDEX)
        start[self.corner_vertex] = np.arange(C, dtype=INDEX)
        opening = np.flatnonzero(self.corner_other == -1)  # outgoing edge on the boundary
        start[self.corner_vertex[opening]] = opening
        is_open = np.zeros(V, dtype=bool)
        is_open[self.corner_vertex[opening]] = True
        n_open = np.bincount(self.corner_vertex[opening], minlength=V)

        order = np.full(C, -1, dtype=INDEX)
        walked = np.zeros(V, dtype=INDEX)
        vertex = np.flatnonzero(count > 0)
        cur = start[vertex]
        step = 0
        while len(vertex):
            order[offsets[vertex] + step] = cur
            walked[vertex] += 1
            nxt = succ[cur]
            keep = (nxt >= 0) & (nxt != start[vertex]) & (step + 1 < count[vertex])
            vertex, cur = vertex[keep], nxt[keep]
            step += 1
        bad = np.flatnonzero((walked != count) | (n_open > 1))
        if len(bad):
            raise NonManifoldVertexError(bad, "subdivision needs one fan of faces per vertex; run `meshforge repair`")
        return order, offsets, is_open

    def _check_orientation(self) -> None:
        ec = self.edge_corners
        interior = np.flatnonzero(ec[:, 1] >= 0)
        k1, k2 = ec[interior, 0], ec[interior, 1]
        bad = interior[self.corner_vertex[k1] == self.corner_vertex[k2]]
        if len(bad):
            raise InconsistentOrientationError(self.edges[bad])

    # ------------------------------------------------------------------ output
    def face_arrays(self) -> tuple[NDArray[np.int32], NDArray[np.int32] | None]:
        """(faces, face_offsets) for :class:`~meshforge.Mesh`: dense (F, k) when uniform."""
        if self.degree is not None:
            return self.corner_vertex.reshape(-1, self.degree), None
        return self.corner_vertex, self.face_offsets


def _check_size(*counts: int) -> None:
    if max(counts) > _LIMIT:
        raise ParameterError(f"the subdivided mesh would need {max(counts)} indices, above the int32 limit {_LIMIT}")


def _corner_next(face_offsets: np.ndarray, n_corners: int) -> np.ndarray:
    nxt = np.arange(1, n_corners + 1, dtype=INDEX)
    nxt[face_offsets[1:] - 1] = face_offsets[:-1]
    return nxt


# ---------------------------------------------------------------------- refinements
# columns of (a, b, c, m0, m1, m2) for the four child faces, and of (near0..2, far0..2, I0..2)
# for their corner edges: (a, m0, m2) -> (near0, I0, far2), (m0, b, m1) -> (far0, near1, I1),
# (m2, m1, c) -> (I2, far1, near2), (m0, m1, m2) -> (I1, I2, I0)
_TRI_FACES = np.array([0, 3, 5, 3, 1, 4, 5, 4, 2, 3, 4, 5])
_TRI_CORNER_EDGES = np.array([0, 6, 5, 3, 1, 7, 8, 4, 2, 7, 8, 6])


def split_triangles(topo: Topology) -> tuple[Topology, Callable[[], NDArray[np.int32]], Callable[[], Stencil]]:
    """1-to-4 split of a triangle mesh at the edge midpoints (Loop, butterfly, midpoint).

    Face ``(a, b, c)`` with edge vertices ``m0 = ab, m1 = bc, m2 = ca`` becomes
    ``4f+0 = (a, m0, m2)``, ``4f+1 = (m0, b, m1)``, ``4f+2 = (m2, m1, c)``,
    ``4f+3 = (m0, m1, m2)``.  Returns the child topology and two callables (built only when
    attributes need them): the parent face of each child face, and the corner stencil (child
    corner values as averages of parent corners of the same face: corner attributes keep their
    seams).
    """
    V, E, F = topo.n_vertices, topo.n_edges, topo.n_faces
    _check_size(12 * F, 2 * E + 3 * F)
    ce = topo.corner_edges.reshape(F, 3)
    # per face: a, b, c, m0 = ab, m1 = bc, m2 = ca (m: the edge vertex after each corner)
    base = np.concatenate([topo.corner_vertex.reshape(F, 3), V + ce], axis=1)
    faces = np.take(base, _TRI_FACES, axis=1).ravel()

    def edge_tables() -> tuple[NDArray[np.int32], NDArray[np.int32]]:
        side = topo.corner_side.reshape(F, 3)
        near = 2 * ce + side        # half of the outgoing edge at the corner's own vertex
        far = 2 * ce + 1 - side     # half at the next vertex
        inner = 2 * E + 3 * np.arange(F, dtype=INDEX)[:, None] + np.arange(3, dtype=INDEX)  # I0, I1, I2
        corner_edges = np.take(np.concatenate([near, far, inner], axis=1), _TRI_CORNER_EDGES, axis=1).ravel()
        edges = np.empty((2 * E + 3 * F, 2), dtype=INDEX)
        mid = V + np.arange(E, dtype=INDEX)
        edges[0:2 * E:2, 0], edges[0:2 * E:2, 1] = topo.edges[:, 0], mid
        edges[1:2 * E:2, 0], edges[1:2 * E:2, 1] = topo.edges[:, 1], mid
        edges[2 * E:, 0] = np.take(base, [5, 3, 4], axis=1).ravel()  # I0 = (m2, m0), I1 = (m0, m1), I2 = (m1, m2)
        edges[2 * E:, 1] = np.take(base, [3, 4, 5], axis=1).ravel()
        return edges, corner_edges

    child = Topology(V + E, faces, np.arange(0, 12 * F + 1, 3, dtype=INDEX), edge_tables, degree=3)
    return child, lambda: np.repeat(np.arange(F, dtype=INDEX), 4), lambda: _triangle_corner_stencil(F)


def _triangle_corner_stencil(F: int) -> Stencil:
    c0 = 3 * np.arange(F, dtype=INDEX)
    c1, c2 = c0 + 1, c0 + 2
    pairs = np.stack([
        c0, c0, c0, c1, c2, c0,
        c0, c1, c1, c1, c1, c2,
        c2, c0, c1, c2, c2, c2,
        c0, c1, c1, c2, c2, c0,
    ], axis=1).reshape(-1, 2)
    return Stencil(12 * F, 3 * F).dense(np.arange(12 * F), pairs, (0.5, 0.5))


def split_polygons(topo: Topology) -> tuple[Topology, Callable[[], NDArray[np.int32]], Callable[[], Stencil]]:
    """Catmull-Clark split: an n-gon becomes n quads around its face point.

    Corner c of face f at vertex v becomes the quad ``(v, E(out), F(f), E(in))`` with
    ``E(e) = V + e`` and ``F(f) = V + E + f``; child face ``c`` comes from corner ``c``.
    Returns the child topology and callables for the parent face of each quad and the corner
    stencil (bilinear: corner, edge-midpoint and face-mean values inside the parent face).
    """
    V, E, F, C = topo.n_vertices, topo.n_edges, topo.n_faces, topo.n_corners
    _check_size(4 * C, 2 * E + C)
    cv, ce, prev, cf = topo.corner_vertex, topo.corner_edges, topo.corner_prev, topo.corner_face
    faces = np.stack([cv, V + ce, V + E + cf, V + ce[prev]], axis=1).reshape(-1)

    def edge_tables() -> tuple[NDArray[np.int32], NDArray[np.int32]]:
        side = topo.corner_side
        near = 2 * ce + side
        far = 2 * ce + 1 - side
        spoke = 2 * E + np.arange(C, dtype=INDEX)  # edge (E(out of c), F(face of c))
        corner_edges = np.stack([near, spoke, spoke[prev], far[prev]], axis=1).reshape(-1)
        edges = np.empty((2 * E + C, 2), dtype=INDEX)
        mid = V + np.arange(E, dtype=INDEX)
        edges[0:2 * E:2, 0], edges[0:2 * E:2, 1] = topo.edges[:, 0], mid
        edges[1:2 * E:2, 0], edges[1:2 * E:2, 1] = topo.edges[:, 1], mid
        edges[2 * E:, 0] = V + ce
        edges[2 * E:, 1] = V + E + cf
        return edges, corner_edges

    child = Topology(V + E + F, faces, np.arange(0, 4 * C + 1, 4, dtype=INDEX), edge_tables, degree=4)
    return child, lambda: cf, lambda: _polygon_corner_stencil(topo)


def _polygon_corner_stencil(topo: Topology) -> Stencil:
    C = topo.n_corners
    idx = np.arange(C, dtype=INDEX)
    corners = Stencil(4 * C, C)
    corners.dense(4 * idx, idx, 1.0)
    corners.dense(4 * idx + 1, np.stack([idx, topo.corner_next], axis=1), (0.5, 0.5))
    corners.dense(4 * idx + 3, np.stack([topo.corner_prev, idx], axis=1), (0.5, 0.5))
    deg = topo.face_degrees[topo.corner_face]
    rows, cols = face_mean_entries(topo)
    corners.scattered(4 * rows + 2, cols, 1.0 / deg[rows])
    return corners


def face_mean_entries(topo: Topology) -> tuple[np.ndarray, np.ndarray]:
    """(corner c, corner c') for every pair of corners of the same face (Σ_f deg² entries)."""
    deg = topo.face_degrees[topo.corner_face]
    rows = np.repeat(np.arange(topo.n_corners, dtype=INDEX), deg)
    start = topo.face_offsets[topo.corner_face]
    local = np.arange(len(rows), dtype=INDEX) - np.repeat(np.cumsum(deg) - deg, deg)
    cols = np.repeat(start, deg) + local
    return rows, cols
