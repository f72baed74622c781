"""Half-edge connectivity (:class:`HalfEdges`) built from a polygon face list, and its topological queries.

The layout is PMP's ``SurfaceMesh``: half-edges are allocated in pairs, so the twin of ``h`` is
``h ^ 1`` and its edge is ``h >> 1``; edge ``e`` owns half-edges ``2e`` (from its smaller vertex
to its larger) and ``2e + 1``.  Half-edges without a face (``he_face == -1``) are boundary
half-edges, linked into loops through ``he_next`` / ``he_prev`` like interior ones, so a
traversal never needs a special case.  Edge ``e`` is row ``e`` of :attr:`Mesh.edges
<meshforge.Mesh.edges>` (both are the unique vertex pairs in sorted order).

Building checks that the faces describe an oriented 2-manifold (with boundary) and otherwise
raises, most fundamental problem first:

1. :class:`DegenerateFaceError` — a face repeats a vertex;
2. :class:`~meshforge.errors.NonManifoldEdgeError` — an edge has more than two faces;
3. :class:`~meshforge.errors.InconsistentOrientationError` — two faces run along their shared
   edge in the same direction;
4. :class:`~meshforge.errors.NonManifoldVertexError` — the faces around a vertex form more than
   one fan (a bow-tie).

Each error lists every offending element (``error.elements``, ``error.count``).
:func:`meshforge.analysis.analyze` reports the same problems on any face list without raising.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._cache import Cached
from ._cache import readonly as _readonly
from ._kernels import sort_range, union_find
from ._numba import kernel
from .errors import (
    DegenerateFaceError,
    InconsistentOrientationError,
    InvalidMeshError,
    NonManifoldEdgeError,
    NonManifoldError,
    NonManifoldVertexError,
    NotTriangleMeshError,
)

if TYPE_CHECKING:
    from .mesh import Mesh

__all__ = ["HalfEdges", "Components", "degenerate_face_flags"]

_INDEX = np.int32
# Half-edge ids go up to 2 * (number of corners): they must stay below the int32 limit.
_MAX_CORNERS = (np.iinfo(_INDEX).max - 1) // 2


class Components(NamedTuple):
    """Connected components of a :class:`HalfEdges` mesh (faces connected through edges).

    ``count`` components; ``face_labels`` (F,) and ``vertex_labels`` (V,) in ``0..count-1``,
    numbered in the order of their smallest face; isolated vertices have label −1.
    """

    count: int  # type: ignore[assignment]  # the field shadows tuple.count, a public name
    face_labels: NDArray[np.int32]
    vertex_labels: NDArray[np.int32]


def _readonly_view(array: ArrayLike) -> NDArray[np.int32]:
    """A read-only int32 view (Mesh arrays are read-only: kernels then compile one signature)."""
    view = np.ascontiguousarray(array, dtype=_INDEX).view()
    view.flags.writeable = False
    return view


def _edge_pairs(he_to: NDArray[np.int32], edges: NDArray[np.int32]) -> NDArray[np.int32]:
    """(k, 2) (smaller, larger) vertex pairs of ``edges`` (half-edge 2e runs from smaller to larger)."""
    return np.stack([he_to[2 * edges + 1], he_to[2 * edges]], axis=1)


def degenerate_face_flags(face_indices: ArrayLike, face_offsets: ArrayLike | None,
                          n_vertices: int) -> NDArray[np.bool_]:
    """(F,) True for the faces that use a vertex more than once.

    ``face_offsets=None`` means triangles (three corners a face).  Faces of one degree k are
    compared as the rows of an (F, k) array (sorted unless k = 3); mixed degrees as one sorted
    array of (face, vertex) keys, where a repeated key is a repeated vertex.
    """
    face_indices = np.asarray(face_indices)
    if face_offsets is None:
        rows = face_indices.reshape(-1, 3)
        return cast("NDArray[np.bool_]",  # ndarray.__eq__ is typed as returning Any
                    (rows[:, 0] == rows[:, 1]) | (rows[:, 1] == rows[:, 2]) | (rows[:, 0] == rows[:, 2]))
    degrees = np.diff(np.asarray(face_offsets))
    n_faces = len(degrees)
    if n_faces == 0:
        return np.zeros(0, bool)
    if np.all(degrees == degrees[0]):
        rows = face_indices.reshape(n_faces, int(degrees[0]))
        if rows.shape[1] == 3:
            return degenerate_face_flags(face_indices, None, n_vertices)
        rows = np.sort(rows, axis=1)
        return cast("NDArray[np.bool_]", (rows[:, 1:] == rows[:, :-1]).any(axis=1))  # __eq__: Any
    n = np.int64(max(int(n_vertices), 1))
    keys = np.repeat(np.arange(n_faces, dtype=np.int64), degrees) * n + face_indices
    keys.sort()
    flags = np.zeros(n_faces, bool)
    flags[keys[1:][keys[1:] == keys[:-1]] // n] = True
    return flags


def _all_triangles(face_offsets: NDArray[np.int32]) -> bool:
    """True when every face has three corners (the build then passes ``face_offsets=None``)."""
    return bool(np.all(np.diff(face_offsets) == 3))


def _connect(face_indices: NDArray[np.int32], face_offsets: NDArray[np.int32] | None, n_vertices: int) -> dict[str, NDArray[np.int32]]:
    """The half-edge arrays of checked CSR faces (``face_offsets=None``: all triangles), as
    keyword arguments of :class:`HalfEdges`; raises the errors of the module docstring in order."""
    degenerate = np.flatnonzero(degenerate_face_flags(face_indices, face_offsets, n_vertices))
    if len(degenerate):
        raise DegenerateFaceError(degenerate.astype(_INDEX))

    bucket_start, keys, n_edges = _sorted_sides(face_indices, face_offsets, n_vertices)
    he_to, corner_he, valence, vertex_he, crowded, clashing, boundary = _number_halfedges(
        bucket_start, keys, n_edges)
    del bucket_start, keys  # 12 bytes a corner, not needed any more
    if len(crowded):
        raise NonManifoldEdgeError(_edge_pairs(he_to, crowded))
    if len(clashing):
        raise InconsistentOrientationError(_edge_pairs(he_to, clashing))

    he_next, he_prev, he_face, face_he = _link_faces(face_offsets, corner_he, len(he_to))
    status, pinched = _link_boundary(he_to, he_next, he_prev, vertex_he, boundary)
    if status != 0:  # cannot happen after the checks above; a guard, not a code path
        raise NonManifoldError(np.zeros(0, _INDEX), f"internal error {status} while linking the boundary")
    _mark_pinched_fans(he_prev, vertex_he, valence, pinched)
    pinched_vertices = np.flatnonzero(pinched)
    if len(pinched_vertices):
        raise NonManifoldVertexError(pinched_vertices.astype(_INDEX))
    return dict(he_to_vertex=he_to, he_next=he_next, he_prev=he_prev, he_face=he_face, vertex_he=vertex_he,
                face_he=face_he, corner_halfedge=corner_he, valence=valence)


class HalfEdges(Cached):
    """Immutable half-edge connectivity of a polygon mesh (any face degrees, with boundary).

    Build it with :meth:`from_mesh` (or ``mesh.halfedges``, cached) or :meth:`from_faces`.

    Arrays (int32, read-only; H = 2E half-edges)
    ----------------------------------------------
    ``he_to_vertex`` (H,), ``he_from_vertex`` (H,), ``he_next`` (H,), ``he_prev`` (H,),
    ``he_face`` (H,) (−1 on the boundary), ``he_twin`` (H,) (= ``h ^ 1``), ``vertex_he`` (V,)
    (an outgoing half-edge, the boundary one for a boundary vertex, −1 for an isolated vertex),
    ``face_he`` (F,) (the half-edge leaving the face's first corner), ``corner_halfedge`` (C,)
    (the half-edge from corner c to the next corner of its face), ``edges`` (E, 2).

    Invariants: ``he_twin[he_twin] == arange(H)``; ``he_next`` and ``he_prev`` are inverse
    permutations; the ``he_next`` cycle of a face's half-edge has the face's degree and one
    ``he_face``; boundary half-edges form closed ``he_next`` cycles of boundary half-edges;
    ``he_to_vertex[he_prev[h]] == he_from_vertex[h]``.
    """

    __slots__ = ("_he_to", "_he_next", "_he_prev", "_he_face", "_vertex_he", "_face_he",
                 "_corner_he", "_face_offsets", "_valence", "_n_vertices", "_cache")

    def __init__(self, *, he_to_vertex: NDArray[np.int32], he_next: NDArray[np.int32], he_prev: NDArray[np.int32], he_face: NDArray[np.int32],
                 vertex_he: NDArray[np.int32], face_he: NDArray[np.int32], corner_halfedge: NDArray[np.int32], face_offsets: NDArray[np.int32],
                 valence: NDArray[np.int32]) -> None:
        """Wrap arrays that already satisfy the invariants; use :meth:`from_faces` to build them."""
        self._he_to = _readonly(he_to_vertex)
        self._he_next = _readonly(he_next)
        self._he_prev = _readonly(he_prev)
        self._he_face = _readonly(he_face)
        self._vertex_he = _readonly(vertex_he)
        self._face_he = _readonly(face_he)
        self._corner_he = _readonly(corner_halfedge)
        self._face_offsets = face_offsets if not face_offsets.flags.writeable else _readonly(face_offsets.copy())
        self._valence = _readonly(valence)
        self._n_vertices = len(vertex_he)
        self._cache: dict[str, object] = {}

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mesh(cls, mesh: Mesh) -> HalfEdges:
        """The half-edges of a :class:`~meshforge.Mesh` (prefer the cached ``mesh.halfedges``)."""
        return cls._build(mesh.face_indices, mesh.face_offsets, mesh.n_vertices)

    @classmethod
    def from_faces(cls, face_indices: ArrayLike, face_offsets: ArrayLike, n_vertices: int) -> HalfEdges:
        """Build from CSR faces: face ``f`` is ``face_indices[face_offsets[f]:face_offsets[f+1]]``.

        Raises
        ------
        InvalidMeshError
            The arrays are not a face list (offsets not increasing, a face with fewer than 3
            corners, an index outside ``0..n_vertices-1``).
        DegenerateFaceError, NonManifoldEdgeError, InconsistentOrientationError, NonManifoldVertexError
            The faces are not an oriented manifold (see the module docstring).
        """
        indices = np.ascontiguousarray(np.asarray(face_indices).ravel(), dtype=np.int64)
        offsets = np.ascontiguousarray(np.asarray(face_offsets).ravel(), dtype=np.int64)
        n_vertices = int(n_vertices)
        if n_vertices < 0 or n_vertices > np.iinfo(_INDEX).max:
            raise InvalidMeshError(f"n_vertices must be in 0..{np.iinfo(_INDEX).max}, got {n_vertices}")
        if len(offsets) == 0 or offsets[0] != 0 or offsets[-1] != len(indices):
            raise InvalidMeshError(
                f"face_offsets must start at 0 and end at the number of face indices ({len(indices)})")
        degrees = np.diff(offsets)
        short = np.flatnonzero(degrees < 3)
        if len(short):
            raise InvalidMeshError(
                f"{len(short)} faces have fewer than 3 corners (first: face {int(short[0])} has "
                f"{int(degrees[short[0]])}); a face needs at least 3")
        bad = np.flatnonzero((indices < 0) | (indices >= n_vertices))
        if len(bad):
            raise InvalidMeshError(
                f"{len(bad)} face corners refer to missing vertices (first: corner {int(bad[0])} refers to "
                f"vertex {int(indices[bad[0]])}, but there are {n_vertices} vertices)")
        return cls._build(indices.astype(_INDEX), offsets.astype(_INDEX), n_vertices)

    @classmethod
    def _build(cls, face_indices: NDArray[np.int32], face_offsets: NDArray[np.int32], n_vertices: int) -> HalfEdges:
        face_indices = _readonly_view(face_indices)
        face_offsets = _readonly_view(face_offsets)
        if len(face_indices) > _MAX_CORNERS:
            raise InvalidMeshError(
                f"{len(face_indices)} face corners: half-edge ids would exceed the int32 limit "
                f"(at most {_MAX_CORNERS} corners)")
        spans = None if _all_triangles(face_offsets) else face_offsets
        return cls(face_offsets=face_offsets, **_connect(face_indices, spans, n_vertices))

    # ------------------------------------------------------------------ arrays and counts
    @property
    def he_to_vertex(self) -> NDArray[np.int32]:
        """(H,) the vertex each half-edge points to."""
        return self._he_to

    @property
    def he_from_vertex(self) -> NDArray[np.int32]:
        """(H,) the vertex each half-edge starts at (= ``he_to_vertex[h ^ 1]``)."""
        return self._cached("he_from", lambda: self._he_to[self.he_twin])

    @property
    def he_twin(self) -> NDArray[np.int32]:
        """(H,) the opposite half-edge, ``h ^ 1``."""
        return self._cached("he_twin", lambda: np.arange(self.n_halfedges, dtype=_INDEX) ^ 1)

    @property
    def he_next(self) -> NDArray[np.int32]:
        """(H,) the next half-edge in the same face (or boundary loop)."""
        return self._he_next

    @property
    def he_prev(self) -> NDArray[np.int32]:
        """(H,) the previous half-edge in the same face (or boundary loop)."""
        return self._he_prev

    @property
    def he_face(self) -> NDArray[np.int32]:
        """(H,) the face on the left of each half-edge; −1 for boundary half-edges."""
        return self._he_face

    @property
    def he_edge(self) -> NDArray[np.int32]:
        """(H,) the edge of each half-edge, ``h >> 1``."""
        return self._cached("he_edge", lambda: np.arange(self.n_halfedges, dtype=_INDEX) >> 1)

    @property
    def vertex_he(self) -> NDArray[np.int32]:
        """(V,) an outgoing half-edge; the outgoing boundary half-edge of a boundary vertex; −1 if isolated."""
        return self._vertex_he

    @property
    def face_he(self) -> NDArray[np.int32]:
        """(F,) the half-edge from each face's first corner to its second."""
        return self._face_he

    @property
    def corner_halfedge(self) -> NDArray[np.int32]:
        """(C,) the half-edge from corner c to the next corner of its face (maps corner data to half-edges)."""
        return self._corner_he

    @property
    def face_offsets(self) -> NDArray[np.int32]:
        """(F+1,) CSR offsets of the faces the half-edges were built from."""
        return self._face_offsets

    @property
    def n_vertices(self) -> int:
        return self._n_vertices

    @property
    def n_faces(self) -> int:
        return len(self._face_he)

    @property
    def n_halfedges(self) -> int:
        return len(self._he_to)

    @property
    def n_edges(self) -> int:
        return len(self._he_to) // 2

    @property
    def edges(self) -> NDArray[np.int32]:
        """(E, 2) int32 vertex pairs (smaller, larger), sorted: the same rows as ``Mesh.edges``."""
        return self._cached("edges", lambda: np.ascontiguousarray(self._he_to.reshape(-1, 2)[:, ::-1]))

    # ------------------------------------------------------------------ per-element queries
    @property
    def valence(self) -> NDArray[np.int32]:
        """(V,) number of edges at each vertex (0 for isolated vertices)."""
        return self._valence

    @property
    def is_boundary_halfedge(self) -> NDArray[np.bool_]:
        """(H,) True for half-edges without a face."""
        return self._cached("is_boundary_halfedge", lambda: self._he_face < 0)

    @property
    def is_boundary_edge(self) -> NDArray[np.bool_]:
        """(E,) True for edges with one face."""
        return self._cached("is_boundary_edge", lambda: cast(  # numpy types any(axis=...) as maybe a scalar
            "NDArray[np.bool_]", self.is_boundary_halfedge.reshape(-1, 2).any(axis=1)))

    @property
    def is_boundary_vertex(self) -> NDArray[np.bool_]:
        """(V,) True for vertices on a boundary edge (isolated vertices are not)."""

        def compute() -> NDArray[np.bool_]:
            h = self._vertex_he
            flags = np.zeros(self.n_vertices, bool)
            used = h >= 0
            flags[used] = self._he_face[h[used]] < 0
            return flags

        return self._cached("is_boundary_vertex", compute)

    @property
    def edge_faces(self) -> NDArray[np.int32]:
        """(E, 2) the faces left of half-edges 2e and 2e+1 (−1 where there is none)."""
        return self._cached("edge_faces", lambda: np.ascontiguousarray(self._he_face.reshape(-1, 2)))

    @property
    def corner_neighbor_faces(self) -> NDArray[np.int32]:
        """(C,) the face across the edge from corner c to the next corner (−1 on the boundary)."""
        return self._cached("corner_neighbor_faces",  # fancy indexing is typed as returning Any
                            lambda: cast("NDArray[np.int32]", self._he_face[self._corner_he ^ 1]))

    @property
    def face_adjacency(self) -> NDArray[np.int32]:
        """(F, 3) for triangle meshes: the face across edge (i, i+1) of each triangle, −1 on the boundary."""
        degrees = np.diff(self._face_offsets)
        if self.n_faces and not np.all(degrees == 3):
            raise NotTriangleMeshError(
                f"face_adjacency needs a triangle mesh, but faces have degrees "
                f"{', '.join(map(str, np.unique(degrees)))}; use corner_neighbor_faces or face_neighbors(f), "
                "or triangulate the mesh")
        return self._cached("face_adjacency", lambda: self.corner_neighbor_faces.reshape(-1, 3))

    def face_halfedges(self, f: int) -> NDArray[np.int32]:
        """The half-edges of face ``f`` in corner order (half-edge i runs from corner i to corner i+1)."""
        f = self._check_index(f, self.n_faces, "face")
        return self._corner_he[self._face_offsets[f]:self._face_offsets[f + 1]]

    def face_neighbors(self, f: int) -> NDArray[np.int32]:
        """The faces across each edge of face ``f`` in corner order (−1 on the boundary)."""
        f = self._check_index(f, self.n_faces, "face")
        return self.corner_neighbor_faces[self._face_offsets[f]:self._face_offsets[f + 1]]

    def vertex_halfedges(self, v: int) -> NDArray[np.int32]:
        """Outgoing half-edges of ``v`` counter-clockwise, ending at ``vertex_he[v]``.

        For a boundary vertex the first half-edge has the boundary on its clockwise side and the
        last is the boundary half-edge, so faces run unbroken from first to last.
        """
        v = self._check_index(v, self.n_vertices, "vertex")
        offsets, halfedges = self.vertex_ring_halfedges()
        return halfedges[offsets[v]:offsets[v + 1]]

    def vertex_ring(self, v: int) -> NDArray[np.int32]:
        """The neighbours of ``v`` counter-clockwise; for a boundary vertex from one boundary neighbour to the other."""
        return self._he_to[self.vertex_halfedges(v)]

    def vertex_faces(self, v: int) -> NDArray[np.int32]:
        """The faces around ``v`` counter-clockwise (face i lies between ring vertices i and i+1)."""
        faces = self._he_face[self.vertex_halfedges(v)]
        return faces[faces >= 0]

    # ------------------------------------------------------------------ all-vertex rings (CSR)
    def vertex_ring_halfedges(self) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
        """CSR ``(offsets, halfedges)``: the outgoing half-edges of every vertex in ring order."""
        def compute() -> tuple[NDArray[np.int32], NDArray[np.int32]]:
            offsets, halfedges = _ring_halfedges(self._vertex_he, self._he_prev, self._valence)
            return _readonly(offsets), _readonly(halfedges)

        return self._cached("ring_halfedges", compute)

    def vertex_rings(self) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
        """CSR ``(offsets, neighbours)``: every vertex's ordered 1-ring, as :meth:`vertex_ring`."""

        def compute() -> tuple[NDArray[np.int32], NDArray[np.int32]]:
            offsets, halfedges = self.vertex_ring_halfedges()
            return offsets, _readonly(self._he_to[halfedges])

        return self._cached("rings", compute)

    def vertex_face_rings(self) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
        """CSR ``(offsets, faces)``: every vertex's ordered faces, as :meth:`vertex_faces`."""

        def compute() -> tuple[NDArray[np.int32], NDArray[np.int32]]:
            offsets, halfedges = self.vertex_ring_halfedges()
            faces = self._he_face[halfedges]
            keep = faces >= 0
            owner = np.repeat(np.arange(self.n_vertices, dtype=_INDEX), self._valence)
            counts = np.bincount(owner[keep], minlength=self.n_vertices)
            new_offsets = np.zeros(self.n_vertices + 1, _INDEX)
            np.cumsum(counts, out=new_offsets[1:])
            return _readonly(new_offsets), _readonly(faces[keep])

        return self._cached("face_rings", compute)

    # ------------------------------------------------------------------ global topology
    def boundary_loops(self) -> list[NDArray[np.int32]]:
        """The boundary cycles as int32 vertex arrays, in the order of their boundary half-edges.

        Boundary half-edges run against the faces beside them: seen with the faces'
        counter-clockwise side up, a disc's rim is listed clockwise.  Loops are ordered by their
        smallest boundary half-edge, which each loop starts from.
        """

        def compute() -> list[NDArray[np.int32]]:
            offsets, halfedges = _boundary_loop_halfedges(self._he_next, self._he_face)
            starts = self.he_from_vertex[halfedges]
            return [_readonly(loop) for loop in np.split(starts, offsets[1:-1])] if len(halfedges) else []

        return list(self._cached("boundary_loops", compute))

    @property
    def n_boundary_loops(self) -> int:
        return len(self.boundary_loops())

    def components(self) -> Components:
        """Connected components of faces through shared edges, with face and vertex labels."""

        def compute() -> Components:
            pairs = self.edge_faces[(self.edge_faces >= 0).all(axis=1)]
            count, face_labels = union_find(self.n_faces, pairs[:, 0].copy(), pairs[:, 1].copy())
            vertex_labels = np.full(self.n_vertices, -1, _INDEX)
            used = self._vertex_he >= 0
            h = self._vertex_he[used]
            # The face of an outgoing half-edge, or of the twin when it is the boundary half-edge.
            faces = np.where(self._he_face[h] >= 0, self._he_face[h], self._he_face[h ^ 1])
            vertex_labels[used] = face_labels[faces]
            return Components(int(count), _readonly(face_labels), _readonly(vertex_labels))

        return self._cached("components", compute)

    @property
    def n_referenced_vertices(self) -> int:
        """Vertices used by at least one face (isolated vertices are not part of the surface)."""
        return int(np.count_nonzero(self._vertex_he >= 0))

    @property
    def euler_characteristic(self) -> int:
        """V − E + F, counting only vertices used by a face (isolated vertices would add 1 each)."""
        return self.n_referenced_vertices - self.n_edges + self.n_faces

    @property
    def genus(self) -> NDArray[np.int32]:
        """(components,) genus of each component: χ = 2 − 2g − b with b its boundary loops."""

        def compute() -> NDArray[np.int32]:
            count, face_labels, vertex_labels = self.components()
            v = np.bincount(vertex_labels[vertex_labels >= 0], minlength=count)
            f = np.bincount(face_labels, minlength=count)
            edge_face = np.where(self.edge_faces[:, 0] >= 0, self.edge_faces[:, 0], self.edge_faces[:, 1])
            e = np.bincount(face_labels[edge_face], minlength=count)
            loops = self.boundary_loops()
            loop_vertices = np.array([loop[0] for loop in loops], dtype=_INDEX)
            b = np.bincount(vertex_labels[loop_vertices], minlength=count)
            chi = v - e + f
            return ((2 - b - chi) // 2).astype(_INDEX)

        return self._cached("genus", compute)

    @property
    def is_closed(self) -> bool:
        """No boundary edges."""
        return not bool(self.is_boundary_halfedge.any())

    @property
    def is_manifold(self) -> bool:
        """Always True: a face list that is not an oriented manifold raises instead of building."""
        return True

    def __repr__(self) -> str:
        loops = self.n_boundary_loops
        return (f"<HalfEdges {self.n_vertices} vertices, {self.n_edges} edges, {self.n_faces} faces, "
                f"{self.components().count} components, "
                f"{'closed' if loops == 0 else f'{loops} boundary loops'}, χ={self.euler_characteristic}>")

    @staticmethod
    def _check_index(i: int, n: int, what: str) -> int:
        i = int(i)
        if not 0 <= i < n:
            raise IndexError(f"{what} {i} out of range 0..{n - 1}")
        return i


# ---------------------------------------------------------------------- kernels
# The build kernels take ``face_offsets=None`` for a mesh of triangles only: numba then compiles
# a variant without the CSR look-ups, whose face loops have a fixed length of three.

_SIDE = (1 << 32) - 1
"""Mask of a side key's low half: ``2 * corner + downhill`` (see :func:`_sorted_sides`)."""


@kernel(inner=True)
def _n_faces(face_indices: NDArray[np.int32], face_offsets: NDArray[np.int32] | None) -> int:
    """The number of faces (``face_indices`` has three corners a face when ``face_offsets`` is None)."""
    if face_offsets is None:
        n_triangles: int = face_indices.shape[0] // 3
        return n_triangles
    n_faces: int = face_offsets.shape[0] - 1
    return n_faces


@kernel(inner=True)
def _face_span(face_offsets: NDArray[np.int32] | None, f: int) -> tuple[int, int]:
    """The corners ``start..end-1`` of face ``f`` (``3f..3f+2`` for triangles)."""
    if face_offsets is None:
        return 3 * f, 3 * f + 3
    return face_offsets[f], face_offsets[f + 1]


@kernel
def _sorted_sides(face_indices: NDArray[np.int32], face_offsets: NDArray[np.int32] | None,
                  n_vertices: int) -> tuple[NDArray[np.int32], NDArray[np.int64], int]:
    """The face sides (corner c → next corner) sorted by undirected edge, with the number of edges.

    A side from ``a`` to ``b`` is the key ``max(a, b) << 32 | 2c + (a > b)``, in the bucket of
    ``min(a, b)``: a counting sort by the smaller vertex, then each bucket sorted, orders the
    sides by (smaller, larger) vertex, as ``np.unique`` of the edges would, and a side's key also
    says which way it runs.  Returns ``bucket_start`` (V+1,), ``keys`` (C,) and the edge count.
    """
    n_faces = _n_faces(face_indices, face_offsets)
    bucket_start = np.zeros(n_vertices + 1, np.int32)
    for f in range(n_faces):
        start, end = _face_span(face_offsets, f)
        a = face_indices[end - 1]
        for c in range(start, end):
            b = face_indices[c]
            bucket_start[min(a, b) + 1] += 1
            a = b
    for v in range(n_vertices):
        bucket_start[v + 1] += bucket_start[v]
    fill = bucket_start[:-1].copy()
    keys = np.empty(face_indices.shape[0], np.int64)
    for f in range(n_faces):
        start, end = _face_span(face_offsets, f)
        corner, a = end - 1, face_indices[end - 1]
        for c in range(start, end):
            b = face_indices[c]
            lo = min(a, b)
            keys[fill[lo]] = (np.int64(max(a, b)) << 32) | (2 * corner + (a > b))
            fill[lo] += 1
            corner, a = c, b
    n_edges = 0
    for v in range(n_vertices):
        start, end = bucket_start[v], bucket_start[v + 1]
        sort_range(keys, start, end)
        n_edges += end > start
        for p in range(start + 1, end):
            n_edges += (keys[p] >> 32) != (keys[p - 1] >> 32)
    return bucket_start, keys, n_edges


@kernel(inner=True)
def _file_odd_edge(e: int, sides: int, downhill: int, odd: NDArray[np.int32], n_odd: NDArray[np.int64]) -> None:
    """File edge ``e`` unless two faces run along it in opposite directions, as most do.

    Rows of ``odd`` (counts in ``n_odd``): 0 crowded edges (more than two faces), 1 clashing
    edges (two faces the same way), 2 the free half-edge of each boundary edge (one face).
    """
    if sides > 2:
        row = 0
    elif sides == 2:
        if downhill == 1:
            return
        row = 1
    else:
        row, e = 2, 2 * e + 1 - downhill
    odd[row, n_odd[row]] = e
    n_odd[row] += 1


@kernel
def _number_halfedges(bucket_start: NDArray[np.int32], keys: NDArray[np.int64], n_edges: int) -> tuple[
        NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """Number the edges and half-edges from the sorted sides of :func:`_sorted_sides`.

    Edge ``e`` is the e-th distinct (smaller, larger) pair; a side running downhill (larger to
    smaller vertex) is half-edge ``2e + 1``, else ``2e``.  Returns ``he_to`` (H,),
    ``corner_he`` (C,), ``valence`` (V,), ``vertex_he`` (V,: the smallest outgoing half-edge,
    −1 for an isolated vertex), and the crowded edges, clashing edges and boundary half-edges
    (each in increasing order; see :func:`_file_odd_edge`).
    """
    n_vertices = bucket_start.shape[0] - 1
    he_to = np.empty(2 * n_edges, np.int32)
    corner_he = np.empty(keys.shape[0], np.int32)
    valence = np.zeros(n_vertices, np.int32)
    vertex_he = np.full(n_vertices, -1, np.int32)
    odd = np.empty((3, n_edges), np.int32)
    n_odd = np.zeros(3, np.int64)
    e = -1
    sides = downhill = 0
    for v in range(n_vertices):
        start, end = bucket_start[v], bucket_start[v + 1]
        for p in range(start, end):
            hi = keys[p] >> 32
            if p == start or hi != keys[p - 1] >> 32:
                e += 1
                sides = downhill = 0
                he_to[2 * e] = hi
                he_to[2 * e + 1] = v
                valence[v] += 1
                valence[hi] += 1
                if vertex_he[v] < 0:
                    vertex_he[v] = 2 * e
                if vertex_he[hi] < 0:
                    vertex_he[hi] = 2 * e + 1
            side = keys[p] & _SIDE
            sides += 1
            downhill += side & 1
            corner_he[side >> 1] = 2 * e + (side & 1)
            if (p + 1 == end or hi != keys[p + 1] >> 32) and (sides != 2 or downhill != 1):
                _file_odd_edge(e, sides, downhill, odd, n_odd)
    crowded, clashing, boundary = odd[0, :n_odd[0]], odd[1, :n_odd[1]], odd[2, :n_odd[2]]
    return he_to, corner_he, valence, vertex_he, crowded.copy(), clashing.copy(), boundary.copy()


@kernel
def _link_faces(face_offsets: NDArray[np.int32] | None, corner_he: NDArray[np.int32], n_he: int) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """``he_next``, ``he_prev``, ``he_face`` of the face half-edges (boundary ones: face −1, links
    left for :func:`_link_boundary`) and ``face_he``."""
    n_faces = _n_faces(corner_he, face_offsets)
    he_next = np.empty(n_he, np.int32)
    he_prev = np.empty(n_he, np.int32)
    he_face = np.full(n_he, -1, np.int32)
    face_he = np.empty(n_faces, np.int32)
    for f in range(n_faces):
        start, end = _face_span(face_offsets, f)
        face_he[f] = corner_he[start]
        h = corner_he[end - 1]
        for c in range(start, end):
            g = corner_he[c]
            he_face[h] = f
            he_next[h] = g
            he_prev[g] = h
            h = g
    return he_next, he_prev, he_face, face_he


@kernel
def _link_boundary(he_to: NDArray[np.int32], he_next: NDArray[np.int32], he_prev: NDArray[np.int32], vertex_he: NDArray[np.int32],
                   boundary: NDArray[np.int32]) -> tuple[int, NDArray[np.bool_]]:
    """Link the boundary half-edges (increasing) into loops; ``vertex_he`` of a boundary vertex
    becomes its smallest outgoing boundary half-edge.

    Returns ``status`` (0, or −1 if a boundary half-edge found no successor) and ``pinched``
    (V,): vertices with more than one outgoing boundary half-edge, a bow-tie.  Each boundary
    half-edge into a vertex is followed by the vertex's first outgoing one, so the links are a
    permutation only where no vertex is pinched; otherwise the build raises anyway.
    """
    n_vertices = vertex_he.shape[0]
    first_out = np.full(n_vertices, -1, np.int32)
    pinched = np.zeros(n_vertices, np.bool_)
    for h in boundary:
        v = he_to[h ^ 1]
        if first_out[v] >= 0:
            pinched[v] = True
        else:
            first_out[v] = h
            vertex_he[v] = h
    for h in boundary:
        g = first_out[he_to[h]]
        if g < 0:
            return -1, pinched
        he_next[h] = g
        he_prev[g] = h
    return 0, pinched


@kernel
def _mark_pinched_fans(he_prev: NDArray[np.int32], vertex_he: NDArray[np.int32], valence: NDArray[np.int32], pinched: NDArray[np.bool_]) -> None:
    """Mark in ``pinched`` the vertices whose faces form more than one fan.

    A vertex with k outgoing boundary half-edges also has k incoming ones (each face corner at
    it adds one of each); k > 1 is already marked.  Otherwise the rotation h → twin(prev(h))
    from ``vertex_he`` is a permutation cycle, which must reach all ``valence`` outgoing
    half-edges.
    """
    for v in range(vertex_he.shape[0]):
        h0 = vertex_he[v]
        if pinched[v] or h0 < 0:
            continue
        h = h0
        steps = 0
        while True:  # returns to h0 within valence steps
            h = he_prev[h] ^ 1
            steps += 1
            if h == h0 or steps > valence[v]:
                break
        if steps != valence[v]:
            pinched[v] = True


@kernel
def _ring_halfedges(vertex_he: NDArray[np.int32], he_prev: NDArray[np.int32], valence: NDArray[np.int32]) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """CSR of every vertex's outgoing half-edges, counter-clockwise, starting after vertex_he."""
    n_vertices = vertex_he.shape[0]
    offsets = np.zeros(n_vertices + 1, np.int32)
    for v in range(n_vertices):
        offsets[v + 1] = offsets[v] + valence[v]
    out = np.empty(offsets[n_vertices], np.int32)
    for v in range(n_vertices):
        h0 = vertex_he[v]
        if h0 < 0:
            continue
        h = he_prev[h0] ^ 1
        for i in range(offsets[v], offsets[v + 1]):
            out[i] = h
            h = he_prev[h] ^ 1
    return offsets, out


@kernel
def _boundary_loop_halfedges(he_next: NDArray[np.int32], he_face: NDArray[np.int32]) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """CSR ``(offsets, halfedges)`` of the boundary cycles, each from its smallest half-edge."""
    n_he = he_next.shape[0]
    n_boundary = 0
    for h in range(n_he):
        if he_face[h] < 0:
            n_boundary += 1
    visited = np.zeros(n_he, np.bool_)
    out = np.empty(n_boundary, np.int32)
    offsets = np.zeros(n_boundary + 1, np.int32)
    n_loops = 0
    p = 0
    for h in range(n_he):
        if he_face[h] >= 0 or visited[h]:
            continue
        g = h
        while not visited[g] and p < n_boundary:
            visited[g] = True
            out[p] = g
            p += 1
            g = he_next[g]
        n_loops += 1
        offsets[n_loops] = p
    return offsets[:n_loops + 1].copy(), out
