"""The immutable :class:`Mesh`: vertices, polygon faces, named attributes and cached derived data.

Faces are stored as CSR arrays — ``face_indices`` (all corners, face after face) and
``face_offsets`` (F+1 start positions) — so triangles, quads and mixed polygons share one
layout.  When every face has the same degree k, :attr:`Mesh.faces` is the dense (F, k) view
of the same memory.  Arrays are read-only; an algorithm builds a new mesh with
:meth:`Mesh.copy_with` instead of editing one, and derived data (normals, edges, half-edges,
bounding box) are computed once and cached on the instance.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from types import MappingProxyType
from enum import Enum
from typing import TYPE_CHECKING, Any, Final, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._cache import Cached
from ._cache import readonly as _readonly
from .errors import InvalidMeshError, NotTriangleMeshError

if TYPE_CHECKING:
    from .halfedge import HalfEdges

__all__ = ["Mesh", "INDEX_DTYPE"]

INDEX_DTYPE = np.int32
_INDEX_LIMIT = np.iinfo(INDEX_DTYPE).max

class _Keep(Enum):
    """The default of :meth:`Mesh.copy_with`'s attribute arguments: keep them where they still fit."""

    KEEP = "keep"


_KEEP: Final = _Keep.KEEP
_Attributes = Mapping[str, ArrayLike]
_Vertices = NDArray[Any] | Sequence[Sequence[float]]
NORMAL_ATTRIBUTES = ("normal", "normals")
"""Vertex and corner attributes holding normals: :meth:`Mesh.moved` drops them."""


def _as_index_array(values: ArrayLike, what: str) -> NDArray[np.int32]:
    array = np.asarray(values)
    if array.size == 0:
        return np.zeros(array.shape, dtype=INDEX_DTYPE)
    if array.dtype.kind not in "iu":
        if array.dtype.kind == "f" and np.all(np.isfinite(array)) and np.all(array == np.round(array)):
            array = array.astype(np.int64)
        else:
            raise InvalidMeshError(f"{what} must be integers, got dtype {array.dtype}")
    if array.max(initial=0) > _INDEX_LIMIT:
        raise InvalidMeshError(f"{what} holds an index above {_INDEX_LIMIT}, the int32 limit")
    return np.ascontiguousarray(array, dtype=INDEX_DTYPE)


def _ragged_to_csr(faces: Sequence[Sequence[int]]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    degrees = np.fromiter((len(f) for f in faces), dtype=np.int64, count=len(faces))
    offsets = np.zeros(len(faces) + 1, dtype=np.int64)
    np.cumsum(degrees, out=offsets[1:])
    flat = np.fromiter((i for f in faces for i in f), dtype=np.int64, count=int(offsets[-1]))
    return flat, offsets


class Mesh(Cached):
    """A polygon mesh: vertices, faces and named per-vertex / per-face / per-corner attributes.

    Parameters
    ----------
    vertices : (V, 3) array_like of float
        Vertex positions; stored as float64.
    faces : (F, k) array_like of int, a sequence of index sequences, or a flat index array
        Dense faces of one degree, ragged polygons (lists of different lengths), or — with
        ``face_offsets`` — the flat corner array of a CSR layout.  ``None`` means no faces.
    face_offsets : (F+1,) array_like of int, optional
        CSR start offsets: face ``f`` is ``faces[face_offsets[f]:face_offsets[f+1]]``.
    vertex_attributes, face_attributes, corner_attributes : mapping of name to array
        Arrays whose first axis has length V, F or C (the number of corners), e.g.
        ``{"color": (V, 3) float}``, ``{"label": (F,) int}``, ``{"uv": (C, 2) float}``.
    allow_degenerate_faces : bool, default False
        Accept faces that repeat a vertex (found in real files; loaders pass ``True`` and
        ``meshforge info`` counts them).  Every other check still applies.

    Raises
    ------
    InvalidMeshError
        Wrong shapes, non-finite coordinates, negative or out-of-range indices, faces with
        fewer than three corners, repeated vertices in a face (unless allowed), or an
        attribute of the wrong length.
    """

    def __init__(
        self,
        vertices: ArrayLike,
        faces: ArrayLike | Sequence[Sequence[int]] | None = None,
        *,
        face_offsets: ArrayLike | None = None,
        vertex_attributes: Mapping[str, ArrayLike] | None = None,
        face_attributes: Mapping[str, ArrayLike] | None = None,
        corner_attributes: Mapping[str, ArrayLike] | None = None,
        allow_degenerate_faces: bool = False,
    ) -> None:
        self._cache: dict[str, object] = {}
        self._vertices = _readonly(self._check_vertices(vertices))
        indices, offsets = self._faces_to_csr(faces, face_offsets)
        self._face_indices = _readonly(indices)
        self._face_offsets = _readonly(offsets)
        self._check_faces(allow_degenerate_faces)
        self._vertex_attributes = self._check_attributes(vertex_attributes, self.n_vertices, "vertex")
        self._face_attributes = self._check_attributes(face_attributes, self.n_faces, "face")
        self._corner_attributes = self._check_attributes(corner_attributes, self.n_corners, "corner")

    # ------------------------------------------------------------------ construction checks
    @staticmethod
    def _check_vertices(vertices: ArrayLike) -> NDArray[np.float64]:
        try:
            array = np.array(vertices, dtype=np.float64, copy=True)
        except (TypeError, ValueError) as error:
            raise InvalidMeshError(f"vertices must be numbers: {error}") from None
        if array.size == 0:
            array = array.reshape(0, 3)
        if array.ndim != 2 or array.shape[1] != 3:
            raise InvalidMeshError(f"vertices must have shape (V, 3), got {array.shape}")
        bad = ~np.isfinite(array).all(axis=1)
        if bad.any():
            first = int(np.flatnonzero(bad)[0])
            raise InvalidMeshError(
                f"{int(bad.sum())} vertices have NaN or infinite coordinates "
                f"(first: vertex {first} = {array[first].tolist()})"
            )
        return array

    def _faces_to_csr(self, faces: ArrayLike | Sequence[Sequence[int]] | None,
                      face_offsets: ArrayLike | None) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
        if face_offsets is not None:
            indices = _as_index_array(faces if faces is not None else [], "face indices").ravel()
            offsets = np.asarray(face_offsets)
            if offsets.ndim != 1 or len(offsets) == 0 or offsets[0] != 0 or offsets[-1] != len(indices):
                raise InvalidMeshError(
                    "face_offsets must be 1-D, start at 0 and end at the number of face indices "
                    f"({len(indices)})"
                )
            if np.any(np.diff(offsets) < 0):
                raise InvalidMeshError("face_offsets must be non-decreasing")
            return indices, _as_index_array(offsets, "face offsets")
        if faces is None:
            return np.zeros(0, INDEX_DTYPE), np.zeros(1, INDEX_DTYPE)
        dense: NDArray[Any] | None
        if isinstance(faces, np.ndarray) or (
            isinstance(faces, Sequence) and len(faces) > 0 and not isinstance(faces[0], (Sequence, np.ndarray))
        ):
            dense = np.asarray(faces)
        else:
            try:
                dense = np.asarray(faces)
            except ValueError:  # ragged nested lists
                dense = None
            if dense is not None and dense.dtype == object:
                dense = None
            if dense is None:
                flat, offsets = _ragged_to_csr(faces)  # type: ignore[arg-type]  # a ragged sequence of sequences
                return _as_index_array(flat, "face indices"), _as_index_array(offsets, "face offsets")
        if dense.size == 0:
            return np.zeros(0, INDEX_DTYPE), np.zeros(1, INDEX_DTYPE)
        if dense.ndim != 2:
            raise InvalidMeshError(
                f"faces must be an (F, k) array or a sequence of index sequences, got shape {dense.shape}"
            )
        n_faces, degree = dense.shape
        indices = _as_index_array(dense, "face indices").ravel()
        offsets = np.arange(0, (n_faces + 1) * degree, degree, dtype=np.int64)
        return indices, _as_index_array(offsets, "face offsets")

    def _check_faces(self, allow_degenerate_faces: bool) -> None:
        degrees = self.face_degrees
        short = np.flatnonzero(degrees < 3)
        if len(short):
            f = int(short[0])
            raise InvalidMeshError(
                f"{len(short)} faces have fewer than 3 vertices (first: face {f} has {int(degrees[f])}); "
                "a face needs at least 3"
            )
        idx = self._face_indices
        if len(idx) == 0:
            return
        n_vertices = self.n_vertices
        out = np.flatnonzero((idx < 0) | (idx >= n_vertices))
        if len(out):
            corner = int(out[0])
            face = int(np.searchsorted(self._face_offsets, corner, side="right") - 1)
            raise InvalidMeshError(
                f"{len(out)} face corners refer to missing vertices (first: face {face} refers to vertex "
                f"{int(idx[corner])}, but the mesh has {n_vertices} vertices; indices are 0-based)"
            )
        if not allow_degenerate_faces:
            repeated = self.degenerate_faces()
            if len(repeated):
                f = int(repeated[0])
                raise InvalidMeshError(
                    f"{len(repeated)} faces repeat a vertex (first: face {f} = {self.face(f).tolist()}); "
                    "remove them or pass allow_degenerate_faces=True"
                )

    @staticmethod
    def _check_attributes(attributes: Mapping[str, ArrayLike] | None, count: int,
                          kind: str) -> Mapping[str, NDArray[Any]]:
        checked: dict[str, NDArray[Any]] = {}
        for name, values in (attributes or {}).items():
            array = np.array(values, copy=True)
            if array.ndim == 0 or array.shape[0] != count:
                raise InvalidMeshError(
                    f"{kind} attribute {name!r} has {0 if array.ndim == 0 else array.shape[0]} rows, "
                    f"expected one per {kind} ({count})"
                )
            checked[str(name)] = _readonly(array)
        return MappingProxyType(checked)

    # ------------------------------------------------------------------ basic arrays
    @property
    def vertices(self) -> NDArray[np.float64]:
        """(V, 3) float64 vertex positions (read-only)."""
        return self._vertices

    @property
    def face_indices(self) -> NDArray[np.int32]:
        """(C,) int32: the corners of all faces, face after face (read-only)."""
        return self._face_indices

    @property
    def face_offsets(self) -> NDArray[np.int32]:
        """(F+1,) int32: face ``f`` owns corners ``face_offsets[f]:face_offsets[f+1]``."""
        return self._face_offsets

    @property
    def n_vertices(self) -> int:
        return len(self._vertices)

    @property
    def n_faces(self) -> int:
        return len(self._face_offsets) - 1

    @property
    def n_corners(self) -> int:
        return len(self._face_indices)

    @property
    def vertex_attributes(self) -> Mapping[str, NDArray[Any]]:
        return self._vertex_attributes

    @property
    def face_attributes(self) -> Mapping[str, NDArray[Any]]:
        return self._face_attributes

    @property
    def corner_attributes(self) -> Mapping[str, NDArray[Any]]:
        return self._corner_attributes

    @property
    def face_degrees(self) -> NDArray[np.int32]:
        """(F,) number of corners of each face."""
        return self._cached("face_degrees", lambda: np.diff(self._face_offsets).astype(INDEX_DTYPE))

    @property
    def uniform_degree(self) -> int | None:
        """k when every face has k corners, else ``None`` (also ``None`` without faces)."""

        def compute() -> int | None:
            d = self.face_degrees
            return int(d[0]) if len(d) and np.all(d == d[0]) else None

        return self._cached("uniform_degree", compute)

    @property
    def is_triangle_mesh(self) -> bool:
        return self.uniform_degree == 3

    @property
    def is_quad_mesh(self) -> bool:
        return self.uniform_degree == 4

    @property
    def faces(self) -> NDArray[np.int32]:
        """Dense (F, k) int32 view of the faces when all have degree k.

        Raises ``InvalidMeshError`` for mixed polygons: use ``face_indices``/``face_offsets``,
        :meth:`polygons` or :meth:`triangulate` then.
        """
        k = self.uniform_degree
        if k is None:
            if self.n_faces == 0:
                return np.zeros((0, 3), INDEX_DTYPE)
            raise InvalidMeshError(
                "faces have mixed degrees "
                f"({', '.join(map(str, np.unique(self.face_degrees)))}): use face_indices/face_offsets, "
                "polygons() or triangulate()"
            )
        return self._face_indices.reshape(-1, k)

    @property
    def triangles(self) -> NDArray[np.int32]:
        """(F, 3) int32 faces; raises :class:`NotTriangleMeshError` for polygon meshes."""
        if not self.is_triangle_mesh and self.n_faces:
            raise NotTriangleMeshError(
                f"this operation needs a triangle mesh, but faces have degrees "
                f"{', '.join(map(str, np.unique(self.face_degrees)))}; call mesh.triangulate() "
                "or run `meshforge convert --triangulate`"
            )
        return self.faces

    def face(self, f: int) -> NDArray[np.int32]:
        """Vertex indices of face ``f``."""
        return self._face_indices[self._face_offsets[f] : self._face_offsets[f + 1]]

    def polygons(self) -> list[NDArray[np.int32]]:
        """The faces as a list of index arrays (a Python object per face: for small meshes)."""
        return np.split(self._face_indices, self._face_offsets[1:-1])

    @property
    def corner_faces(self) -> NDArray[np.int32]:
        """(C,) the face that owns each corner."""
        return self._cached(
            "corner_faces", lambda: np.repeat(np.arange(self.n_faces, dtype=INDEX_DTYPE), self.face_degrees)
        )

    @property
    def corner_next(self) -> NDArray[np.int32]:
        """(C,) the next corner of the same face (cyclically)."""

        def compute() -> NDArray[np.int32]:
            nxt = np.arange(1, self.n_corners + 1, dtype=INDEX_DTYPE)
            ends = self._face_offsets[1:] - 1
            nxt[ends] = self._face_offsets[:-1]
            return nxt

        return self._cached("corner_next", compute)

    def degenerate_faces(self) -> NDArray[np.intp] | NDArray[np.int32]:
        """Indices of faces that use a vertex more than once (int64; int32 for mixed degrees)."""
        from .halfedge import degenerate_face_flags

        spans = None if self.uniform_degree == 3 else self._face_offsets
        faces = np.flatnonzero(degenerate_face_flags(self._face_indices, spans, self.n_vertices))
        return faces if self.uniform_degree is not None else faces.astype(INDEX_DTYPE)

    def duplicate_faces(self) -> NDArray[np.int32]:
        """Indices (int32, increasing) of the faces with the same vertices as an earlier face.

        Faces are compared as vertex multisets (any rotation or orientation); the first of
        each set of equal faces is not listed.  An exact hash of each face's sorted corners.
        """
        from ._kernels import repeated_rows

        degrees = self.face_degrees
        found: list[NDArray[np.intp]] = []
        for degree in np.flatnonzero(np.bincount(degrees)):
            faces = np.flatnonzero(degrees == degree)
            if len(faces) < 2:
                continue
            rows = np.sort(self._face_indices[self._face_offsets[faces][:, None] + np.arange(degree)], axis=1)
            found.append(faces[repeated_rows(rows)])
        return np.sort(np.concatenate(found)).astype(INDEX_DTYPE) if found else np.zeros(0, INDEX_DTYPE)

    # ------------------------------------------------------------------ derived geometry
    @property
    def face_vector_areas(self) -> NDArray[np.float64]:
        """(F, 3) vector areas ½ Σ p_i × p_{i+1}: normal direction times area, exact for any polygon."""

        def compute() -> NDArray[np.float64]:
            if self.n_faces == 0:
                return np.zeros((0, 3))
            if self.uniform_degree == 3:  # the same sums: the first corner's two cross products are zero
                t = self._face_indices.reshape(-1, 3)
                a = self._vertices[t[:, 0]]
                return 0.5 * np.cross(self._vertices[t[:, 1]] - a, self._vertices[t[:, 2]] - a)
            p = self._vertices[self._face_indices]
            # Relative to the first corner of each face: smaller round-off for far-away meshes.
            p = p - np.repeat(p[self._face_offsets[:-1]], self.face_degrees, axis=0)
            cross = np.cross(p, p[self.corner_next])
            return 0.5 * np.add.reduceat(cross, self._face_offsets[:-1], axis=0)

        return self._cached("face_vector_areas", compute)

    @property
    def face_areas(self) -> NDArray[np.float64]:
        """(F,) face areas (of the vector area: exact for planar polygons)."""
        return self._cached("face_areas", lambda: cast("NDArray[np.float64]",  # norm is untyped
                                                       np.linalg.norm(self.face_vector_areas, axis=1)))

    @property
    def face_normals(self) -> NDArray[np.float64]:
        """(F, 3) unit face normals; zero for degenerate (zero-area) faces instead of NaN."""

        def compute() -> NDArray[np.float64]:
            areas = self.face_areas
            normals = np.zeros_like(self.face_vector_areas)
            ok = areas > 0
            normals[ok] = self.face_vector_areas[ok] / areas[ok, None]
            return normals

        return self._cached("face_normals", compute)

    @property
    def area(self) -> float:
        return float(self.face_areas.sum())

    @property
    def volume(self) -> float:
        """Signed enclosed volume Σ_f (c_f · A_f)/3 (meaningful for closed, consistently oriented meshes)."""

        def compute() -> float:
            if self.n_faces == 0:
                return 0.0
            origin = self._vertices.mean(axis=0) if self.n_vertices else np.zeros(3)
            first = self._vertices[self._face_indices[self._face_offsets[:-1]]] - origin
            return float(np.einsum("ij,ij->", first, self.face_vector_areas) / 3.0)

        return self._cached("volume", compute)

    @property
    def bounds(self) -> NDArray[np.float64]:
        """(2, 3) axis-aligned bounding box [min, max] of the vertices (zeros when empty)."""

        def compute() -> NDArray[np.float64]:
            if self.n_vertices == 0:
                return np.zeros((2, 3))
            return np.stack([self._vertices.min(axis=0), self._vertices.max(axis=0)])

        return self._cached("bounds", compute)

    @property
    def bbox_diagonal(self) -> float:
        b = self.bounds
        return float(np.linalg.norm(b[1] - b[0]))

    @property
    def edges(self) -> NDArray[np.int32]:
        """(E, 2) int32 unique undirected edges, each as (min, max), sorted."""
        return self._cached("edges", lambda: cast("NDArray[np.int32]", self._edge_data("edges")))

    @property
    def corner_edges(self) -> NDArray[np.int32]:
        """(C,) the edge (row of :attr:`edges`) from each corner to the next corner of its face."""
        return self._cached("corner_edges", lambda: cast("NDArray[np.int32]", self._edge_data("corner_edges")))

    def _edge_data(self, key: str) -> object:
        """Fill the edge caches (edges, corner_edges, edge_corners) in one pass and return the one asked for."""
        corner_edge, edges, offsets, corners = _number_edges(self._face_indices, self.corner_next, self.n_vertices)
        self._cache.update(edges=_readonly(edges), corner_edges=_readonly(corner_edge),
                           edge_corners=(_readonly(offsets), _readonly(corners)))
        return self._cache[key]

    @property
    def edge_corners(self) -> tuple[NDArray[np.int64], NDArray[np.int32]]:
        """CSR ``(offsets (E+1,), corners (C,))``: the face corners whose side runs along each edge.

        ``corners[offsets[e]:offsets[e+1]]`` lists them in corner order; their count is the
        number of faces at the edge (1 boundary, 2 manifold, more: non-manifold).
        """
        return self._cached("edge_corners", lambda: cast("tuple[NDArray[np.int64], NDArray[np.int32]]",
                                                         self._edge_data("edge_corners")))

    @property
    def edge_lengths(self) -> NDArray[np.float64]:
        """(E,) lengths of :attr:`edges`."""
        return self._cached(
            "edge_lengths",
            lambda: cast("NDArray[np.float64]",  # norm is untyped
                         np.linalg.norm(self._vertices[self.edges[:, 1]] - self._vertices[self.edges[:, 0]], axis=1)),
        )

    @property
    def halfedges(self) -> HalfEdges:
        """The :class:`~meshforge.halfedge.HalfEdges` connectivity (built once, cached).

        Raises a :class:`~meshforge.errors.NonManifoldError` subclass when the faces cannot be
        represented by half-edges; :func:`meshforge.analysis.analyze` reports without raising.
        """
        from .halfedge import HalfEdges

        return self._cached("halfedges", lambda: HalfEdges.from_mesh(self))

    # ------------------------------------------------------------------ new meshes from this one
    def moved(self, vertices: _Vertices) -> Mesh:
        """This mesh with new vertex positions (same faces); the normal attributes (``"normal"``,
        ``"normals"``), which moving makes wrong, are dropped and every other attribute is kept."""
        return self.copy_with(vertices=vertices,
                              vertex_attributes={k: v for k, v in self.vertex_attributes.items()
                                                 if k not in NORMAL_ATTRIBUTES},
                              corner_attributes={k: v for k, v in self.corner_attributes.items()
                                                 if k not in NORMAL_ATTRIBUTES})

    def copy_with(
        self,
        *,
        vertices: _Vertices | None = None,
        faces: ArrayLike | Sequence[Sequence[int]] | None = None,
        face_offsets: ArrayLike | None = None,
        vertex_attributes: _Attributes | None | _Keep = _KEEP,
        face_attributes: _Attributes | None | _Keep = _KEEP,
        corner_attributes: _Attributes | None | _Keep = _KEEP,
        allow_degenerate_faces: bool = False,
    ) -> Mesh:
        """A new mesh with some parts replaced; this one is not changed.

        Attributes are kept where they still fit: vertex attributes when the vertex count is
        unchanged, face and corner attributes when the faces are unchanged.  Pass a mapping to
        replace them, or ``{}`` to drop them.
        """
        same_faces = faces is None and face_offsets is None
        new_vertices = self._vertices if vertices is None else vertices
        keep_vertex = vertices is None or len(new_vertices) == self.n_vertices
        if vertex_attributes is _KEEP:
            vertex_attributes = self._vertex_attributes if keep_vertex else None
        if face_attributes is _KEEP:
            face_attributes = self._face_attributes if same_faces else None
        if corner_attributes is _KEEP:
            corner_attributes = self._corner_attributes if same_faces else None
        if same_faces and keep_vertex:
            return self._with_same_faces(new_vertices, vertex_attributes, face_attributes, corner_attributes)
        if same_faces:
            faces, face_offsets = self._face_indices, self._face_offsets
        return Mesh(
            new_vertices,
            faces,
            face_offsets=face_offsets,
            vertex_attributes=vertex_attributes,
            face_attributes=face_attributes,
            corner_attributes=corner_attributes,
            allow_degenerate_faces=allow_degenerate_faces or (same_faces and len(self.degenerate_faces()) > 0),
        )

    _TOPOLOGY_CACHE = ("face_degrees", "uniform_degree", "edges", "corner_edges", "edge_corners",
                       "corner_faces", "corner_next", "halfedges")

    def _with_same_faces(self, vertices: ArrayLike, vertex_attributes: Mapping[str, ArrayLike] | None,
                         face_attributes: Mapping[str, ArrayLike] | None,
                         corner_attributes: Mapping[str, ArrayLike] | None) -> Mesh:
        """New positions on the same faces: the face checks already passed, and connectivity caches
        (edges, half-edges …) depend on the faces only, so both carry over."""
        mesh = object.__new__(Mesh)
        mesh._cache = {k: self._cache[k] for k in self._TOPOLOGY_CACHE if k in self._cache}
        mesh._vertices = self._vertices if vertices is self._vertices else _readonly(self._check_vertices(vertices))
        mesh._face_indices, mesh._face_offsets = self._face_indices, self._face_offsets
        mesh._vertex_attributes = (self._vertex_attributes if vertex_attributes is self._vertex_attributes
                                   else self._check_attributes(vertex_attributes, mesh.n_vertices, "vertex"))
        mesh._face_attributes = (self._face_attributes if face_attributes is self._face_attributes
                                 else self._check_attributes(face_attributes, mesh.n_faces, "face"))
        mesh._corner_attributes = (self._corner_attributes if corner_attributes is self._corner_attributes
                                   else self._check_attributes(corner_attributes, mesh.n_corners, "corner"))
        return mesh

    def triangulate(self, *, method: str = "auto") -> Mesh:
        """Split every polygon into triangles; triangle meshes are returned unchanged.

        ``method="auto"``: quads are cut along their shorter diagonal and larger convex polygons
        fanned from their first corner; polygons that are not convex (a corner turning against
        the polygon's normal — a fan would fold them into overlapping triangles), and quads whose
        shorter diagonal lies outside, are triangulated by the minimum (max dihedral, area)
        weight programme of hole filling (Liepa 2003; Barequet & Sharir 1995), which for a flat
        polygon picks a triangulation without folds.  ``"minimum-weight"`` uses that programme for
        every polygon of more than three corners, ``"fan"`` fans every polygon.  Face attributes
        are repeated on each triangle and corner attributes follow their corners; face attribute
        ``"source_face"`` is added to map each triangle to the polygon it came from.
        """
        if method not in ("auto", "fan", "minimum-weight"):
            from .errors import ParameterError

            raise ParameterError(f"method must be 'auto', 'fan' or 'minimum-weight', got {method!r}")
        if self.is_triangle_mesh or self.n_faces == 0:
            return self
        degrees = self.face_degrees.astype(np.int64)
        starts = self._face_offsets[:-1].astype(np.int64)
        n_tris = degrees - 2
        source = np.repeat(np.arange(self.n_faces), n_tris)
        # The i-th triangle of a face uses its corners (0, i+1, i+2): the fan.
        local = np.arange(len(source)) - np.repeat(np.cumsum(n_tris) - n_tris, n_tris)
        corners = np.stack([starts[source], starts[source] + local + 1, starts[source] + local + 2], axis=1)
        quads = np.flatnonzero(degrees == 4) if method == "auto" else np.zeros(0, np.int64)
        if len(quads):
            p = self._vertices[self._face_indices[starts[quads, None] + np.arange(4)]]
            d02 = np.linalg.norm(p[:, 2] - p[:, 0], axis=1)
            d13 = np.linalg.norm(p[:, 3] - p[:, 1], axis=1)
            flip = quads[d13 < d02]
            first = np.cumsum(n_tris)[flip] - 2  # the two triangles of each such quad
            s = starts[flip]
            corners[first] = np.stack([s + 1, s + 2, s + 3], axis=1)
            corners[first + 1] = np.stack([s + 1, s + 3, s], axis=1)
        if method == "minimum-weight":
            bent = np.flatnonzero(degrees > 3)
        elif method == "auto":
            bent = self._folding_polygons(corners, n_tris)
        else:
            bent = np.zeros(0, np.int64)
        if len(bent):
            from .repair import minimum_weight_triangulation

            first = np.cumsum(n_tris) - n_tris
            for f in bent:
                ring = starts[f] + np.arange(degrees[f])
                triangles, _, _ = minimum_weight_triangulation(self._vertices[self._face_indices[ring]])
                if triangles is not None:
                    corners[first[f]:first[f] + n_tris[f]] = ring[triangles]
        corners = corners.astype(np.int64)
        face_attributes = {name: values[source] for name, values in self._face_attributes.items()}
        face_attributes["source_face"] = source.astype(INDEX_DTYPE)
        return Mesh(
            self._vertices,
            self._face_indices[corners],
            vertex_attributes=self._vertex_attributes,
            face_attributes=face_attributes,
            corner_attributes={name: values[corners.ravel()] for name, values in self._corner_attributes.items()},
            allow_degenerate_faces=True,
        )

    def _folding_polygons(self, corners: NDArray[np.int64], n_tris: NDArray[np.int64]) -> NDArray[np.intp]:
        """Polygons (of more than three corners) whose chosen triangles fold: a triangle whose
        normal points against the polygon's vector area (Newell), i.e. a reflex corner was cut."""
        p = self._vertices[self._face_indices]
        big = np.repeat(self.face_degrees > 3, n_tris)
        if not big.any():
            return np.zeros(0, np.int64)
        tri = p[corners]
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        polygon = self.face_vector_areas
        owner = np.repeat(np.arange(self.n_faces), n_tris)
        scale = np.linalg.norm(polygon, axis=1)[owner] * np.linalg.norm(normal, axis=1)
        folded = big & ((normal * polygon[owner]).sum(axis=1) <= 1e-12 * scale)
        return np.unique(owner[folded])

    # ------------------------------------------------------------------ display
    def __repr__(self) -> str:
        k = self.uniform_degree
        names: dict[int | None, str] = {3: "triangles", 4: "quads"}
        kind = names.get(k, "polygons") if self.n_faces else "faces"
        attrs = [f"{where}:{name}" for where, table in (
            ("v", self._vertex_attributes), ("f", self._face_attributes), ("c", self._corner_attributes))
            for name in table]
        extra = f", attributes=[{', '.join(attrs)}]" if attrs else ""
        return f"<Mesh {self.n_vertices} vertices, {self.n_faces} {kind}{extra}>"

    def _repr_html_(self) -> str:
        """Jupyter's view of a mesh: the interactive viewer, or a render above a size limit."""
        from .viewer import notebook_html

        return notebook_html(self)


def _number_edges(face_indices: NDArray[np.int32], corner_next: NDArray[np.int32], n_vertices: int, *,
                  pack: bool = True) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int64],
                                              NDArray[np.int32]]:
    """Number the undirected edges of the corners' sides (corner c → its next corner).

    Each side gets the key min·V + max; the edges are the distinct keys in increasing order
    (the (min, max) pairs sorted, as ``np.unique`` would number them).  Returns
    ``corner_edge`` (C,) int32, ``edges`` (E, 2) int32 and the CSR ``offsets`` (E+1,) int64 and
    ``corners`` (C,) int32 of the corners along each edge, in corner order.

    The sides are sorted by (min, max, corner) with ``np.sort`` of int64 keys that carry the
    corner id in their low bits: one sort of (min·V + max, corner) when that fits in 63 bits
    (2·log2 V + log2 C ≤ 63, meshes up to a few million faces), else two sorts, by
    (max, corner) and then stably by min.  That is 1.5–2x a counting-sort kernel, without
    its compile time.  ``pack=False`` takes the two-sort path on any mesh.
    """
    n_corners = len(face_indices)
    n = max(int(n_vertices), 1)
    a = face_indices.astype(np.int64)
    b = a[corner_next]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    shift = np.int64(max(n_corners - 1, 0).bit_length())
    mask = np.int64((1 << int(shift)) - 1)
    corner = np.arange(n_corners, dtype=np.int64)
    if pack and 2 * (n - 1).bit_length() + int(shift) <= 63:
        packed = ((lo * n + hi) << shift) | corner
        packed.sort()
        order = packed & mask
        keys = packed >> shift
    else:  # least significant key first: (max, corner), then min; the rank keeps ties in order
        by_hi = (hi << shift) | corner
        by_hi.sort()
        order = by_hi & mask
        by_lo = (lo[order] << shift) | corner
        by_lo.sort()
        order = order[by_lo & mask]
        keys = lo[order] * n + hi[order]
    first = np.empty(n_corners, dtype=bool)
    first[:1] = True
    np.not_equal(keys[1:], keys[:-1], out=first[1:])
    starts = np.flatnonzero(first)
    corners = order.astype(INDEX_DTYPE)
    corner_edge = np.empty(n_corners, dtype=INDEX_DTYPE)
    corner_edge[corners] = np.cumsum(first) - 1
    unique = keys[starts]
    edges = np.stack([unique // n, unique % n], axis=1).astype(INDEX_DTYPE)
    offsets = np.append(starts, n_corners).astype(np.int64)
    return corner_edge, edges, offsets, corners
