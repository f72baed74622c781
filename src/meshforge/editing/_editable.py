"""The Python face of the editing core: :class:`EditableMesh` and the thin entry kernels it calls."""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._numba import kernel
from ..errors import MeshError, ParameterError
from ..mesh import Mesh
from ._compact import INVARIANT_MESSAGES, check_state, collect_garbage, export_faces
from ._guards import (
    collapse_flips_normals,
    collapse_quality,
    face_quality,
    is_collapse_ok,
    is_flip_ok,
    is_remove_vertex_ok,
    vertex_quality,
)
from ._operators import (
    collapse,
    flip,
    insert_diagonal,
    insert_edge,
    insert_vertex,
    is_remove_edge_ok,
    remove_edge,
    remove_vertex,
    split_edge,
    split_face,
)
from ._state import (
    DELETED,
    EDGE_SLOTS,
    FACE_SLOTS,
    LIVE_EDGES,
    LIVE_FACES,
    LIVE_VERTICES,
    NO_CAPACITY,
    REFUSED,
    STATUS_NAMES,
    VERTEX_SLOTS,
    EditState,
    allocate_state,
    find_halfedge,
    resized_state,
    valence,
)

if TYPE_CHECKING:
    from ._state import HalfEdgeArrays

    _Column = tuple[str, np.dtype[Any], tuple[int, ...], bool]
    """How an attribute is packed into float64 columns: (name, dtype, tail shape, copied from the nearest parent)."""
    _Selection = Union[slice, NDArray[np.integer[Any]], NDArray[np.bool_]]
    """Slots chosen by a slice, an index array or a mask."""

_INT32_MAX = np.iinfo(np.int32).max


class EditError(MeshError, ValueError):
    """An editing operation was refused or named a deleted element (``status``: the kernel's code)."""

    def __init__(self, message: str, status: int) -> None:
        self.status = int(status)
        super().__init__(message)


class InvariantError(MeshError, AssertionError):
    """The editable state broke a half-edge invariant (``code``, ``element``: see ``check_invariants``)."""

    def __init__(self, code: int, element: int) -> None:
        self.code = int(code)
        self.element = int(element)
        super().__init__(f"invariant {code} broken at element {element}: {INVARIANT_MESSAGES.get(code, '?')}")


# ---------------------------------------------------------------------- entry kernels
# Thin kernels called from Python (``meshforge precompile``'s tour reaches each of them).
_entry = kernel


@_entry
def _run_collapse(state: EditState, h: int, check: bool) -> int:
    if check and not is_collapse_ok(state, h):
        return REFUSED
    status: int = collapse(state, h)
    return status


@_entry
def _run_flip(state: EditState, e: int, check: bool) -> int:
    if check and not is_flip_ok(state, e):
        return REFUSED
    status: int = flip(state, e)
    return status


@_entry
def _run_split_edge(state: EditState, e: int, p: NDArray[np.float64]) -> int:
    status: int = split_edge(state, e, p)
    return status


@_entry
def _run_split_face(state: EditState, f: int, p: NDArray[np.float64]) -> int:
    status: int = split_face(state, f, p)
    return status


@_entry
def _run_insert_vertex(state: EditState, e: int, p: NDArray[np.float64]) -> int:
    status: int = insert_vertex(state, e, p)
    return status


@_entry
def _run_insert_edge(state: EditState, h0: int, h1: int) -> int:
    status: int = insert_edge(state, h0, h1)
    return status


@_entry
def _run_remove_edge(state: EditState, e: int) -> int:
    status: int = remove_edge(state, e)
    return status


@_entry
def _run_remove_vertex(state: EditState, v: int) -> int:
    status: int = remove_vertex(state, v)
    return status


@_entry
def _run_insert_diagonal(state: EditState, f: int, ab: NDArray[np.int64]) -> int:
    status: int = insert_diagonal(state, f, ab[0], ab[1])
    return status


@_entry
def _run_guard(state: EditState, which: int, i: int) -> bool:
    """0: is_collapse_ok(h), 1: is_flip_ok(e), 2: is_remove_edge_ok(e), 3: is_remove_vertex_ok(v)."""
    if which == 0:
        collapse_ok: bool = is_collapse_ok(state, i)
        return collapse_ok
    if which == 1:
        flip_ok: bool = is_flip_ok(state, i)
        return flip_ok
    if which == 2:
        remove_edge_ok: bool = is_remove_edge_ok(state, i)
        return remove_edge_ok
    remove_vertex_ok: bool = is_remove_vertex_ok(state, i)
    return remove_vertex_ok


@_entry
def _run_collapse_flips_normals(state: EditState, h: int, p: NDArray[np.float64], min_cos: float) -> bool:
    flips: bool = collapse_flips_normals(state, h, p, min_cos)
    return flips


@_entry
def _run_quality(state: EditState, which: int, i: int, p: NDArray[np.float64]) -> tuple[float, float]:
    """0: collapse_quality(h, p), 1: vertex_quality(v), 2: face_quality(f)."""
    if which == 0:
        of_collapse: tuple[float, float] = collapse_quality(state, i, p)
        return of_collapse
    if which == 1:
        of_vertex: tuple[float, float] = vertex_quality(state, i)
        return of_vertex
    of_face: tuple[float, float] = face_quality(state, i)
    return of_face


@_entry
def _run_query(state: EditState, which: int, a: int, b: int) -> int:
    """0: find_halfedge(a, b), 1: valence(a)."""
    if which == 0:
        h: int = find_halfedge(state, a, b)
        return h
    n: int = valence(state, a)
    return n


@_entry
def _run_collect_garbage(state: EditState) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    maps: tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]] = collect_garbage(state)
    return maps


@_entry
def _boundary_flags(state: EditState) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(vertex slots,) and (edge slots,) bool: live boundary vertices and edges."""
    nv, ne = state.counts[VERTEX_SLOTS], state.counts[EDGE_SLOTS]
    vertices = np.zeros(nv, np.bool_)
    edges = np.zeros(ne, np.bool_)
    for e in range(ne):
        if state.edge_deleted[e]:
            continue
        for h in (2 * e, 2 * e + 1):
            if state.he_face[h] < 0:
                edges[e] = True
                vertices[state.he_to[h]] = True
                vertices[state.he_to[h ^ 1]] = True
    return vertices, edges


def precompile_tour() -> None:
    """Call every entry kernel of the editing module once on a tiny mesh (for ``meshforge precompile``)."""
    from ..shapes import grid

    em = EditableMesh.from_mesh(grid(2, 2), extra_vertices=4, extra_faces=8)
    h = next(h for h in range(2 * em.edge_slots) if em.is_collapse_ok(h))
    em.collapse_flips_normals(h)
    em.collapse_quality(h)
    em.vertex_quality(0)
    em.face_quality(0)
    em.is_flip_ok(0)
    em.is_remove_edge_ok(0)
    em.is_remove_vertex_ok(0)
    em.valence(0)
    em.find_halfedge(0, 1)
    em.lock_boundary()
    em.locked_vertex[:] = False
    em.locked_edge[:] = False
    em.collapse(h)
    em.split_edge(int(em.live_edges()[0]))
    em.split_face(int(em.live_faces()[0]))
    e = next(int(e) for e in em.live_edges() if em.is_flip_ok(int(e)))
    em.flip(e)
    em.insert_vertex(e)
    em.remove_edge(next(int(e) for e in em.live_edges() if em.is_remove_edge_ok(int(e))))
    f = next(int(f) for f in em.live_faces() if len(em.face_vertices(int(f))) > 3)
    h0 = int(em.state.face_he[f])
    em.insert_edge(h0, int(em.state.he_next[em.state.he_next[h0]]))
    v = next(int(v) for v in em.live_vertices() if em.is_remove_vertex_ok(int(v)) and em.valence(int(v)) > 3)
    f = em.remove_vertex(v)
    hole = em.face_vertices(f)
    em.insert_diagonal(f, hole[0], hole[2])
    em.check_invariants()
    em.compact()
    em.collect_garbage()


# ---------------------------------------------------------------------- the class
class EditableMesh:
    """A half-edge mesh that numba kernels can edit in place: collapse, split, flip, with guards.

    Build it with :meth:`from_mesh`; edit with the methods below (each a thin kernel call) or
    pass :attr:`state` to your own numba kernels and call the kernel-level operators of
    :mod:`meshforge.editing` there; finish with :meth:`compact`, which returns a clean
    :class:`~meshforge.Mesh`.  Element ids are slots: deleted elements keep theirs until
    :meth:`collect_garbage` (in place) or :meth:`compact` (a new mesh) renumbers.

    Vertex attributes with a numeric dtype travel as columns of ``state.vertex_data``: new
    vertices get them interpolated (integer and boolean attributes: copied from the nearest
    parent vertex); face attributes as ``state.face_data``, copied to the faces a face is
    split into.  Corner attributes are not carried.
    """

    def __init__(self, state: EditState, *, vertex_layout: Iterable[_Column] = (),
                 face_layout: Iterable[_Column] = ()) -> None:
        self.state = state
        self._vertex_layout = tuple(vertex_layout)
        self._face_layout = tuple(face_layout)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mesh(cls, mesh: Mesh, *, extra_vertices: int = 0, extra_faces: int = 0,
                  extra_edges: int | None = None) -> "EditableMesh":
        """An editable copy of ``mesh`` with room for the given numbers of new elements.

        ``extra_edges`` defaults to ``extra_vertices + extra_faces``, exactly what the splits
        need (each split adds V + F edges).  Collapses and flips need no room.

        Raises
        ------
        NonManifoldError
            From ``mesh.halfedges`` when the faces are not an oriented manifold.
        InvalidMeshError
            When a capacity would exceed the int32 index range.
        """
        he = mesh.halfedges
        return cls.from_halfedges(mesh.vertices, (he.he_to_vertex, he.he_next, he.he_prev, he.he_face, he.vertex_he,
                                                  he.face_he), vertex_attributes=mesh.vertex_attributes,
                                  face_attributes=mesh.face_attributes, extra_vertices=extra_vertices,
                                  extra_faces=extra_faces, extra_edges=extra_edges)

    @classmethod
    def from_halfedges(cls, points: ArrayLike, halfedges: HalfEdgeArrays, *,
                       vertex_attributes: Mapping[str, ArrayLike] | None = None,
                       face_attributes: Mapping[str, ArrayLike] | None = None,
                       extra_vertices: int = 0, extra_faces: int = 0, extra_edges: int | None = None) -> "EditableMesh":
        """An editable mesh from half-edge arrays ``(he_to, he_next, he_prev, he_face, vertex_he,
        face_he)`` in the layout of :class:`~meshforge.halfedge.HalfEdges` (half-edges 2e and
        2e + 1 are twins; a boundary vertex's ``vertex_he`` is its outgoing boundary half-edge).
        They are trusted, not checked: for arrays derived from a checked mesh (e.g. a part of
        one); :meth:`check_invariants` verifies them.  Capacities as in :meth:`from_mesh`.
        """
        he_to, he_next, he_prev, he_face, vertex_he, face_he = halfedges
        n_v, n_e, n_f = len(vertex_he), len(he_to) // 2, len(face_he)
        extra_vertices, extra_faces = int(extra_vertices), int(extra_faces)
        extra_edges = extra_vertices + extra_faces if extra_edges is None else int(extra_edges)
        if min(extra_vertices, extra_faces, extra_edges) < 0:
            raise ParameterError("extra capacities must be >= 0")
        vertex_columns, vertex_layout = _pack(vertex_attributes or {}, n_v)
        face_columns, face_layout = _pack(face_attributes or {}, n_f)
        cap_v, cap_e, cap_f = _check_capacity(n_v + extra_vertices, n_e + extra_edges, n_f + extra_faces)
        state = allocate_state(cap_v, cap_e, cap_f, vertex_columns.shape[1], face_columns.shape[1])
        n_h = 2 * n_e
        state.he_to[:n_h] = he_to
        state.he_next[:n_h] = he_next
        state.he_prev[:n_h] = he_prev
        state.he_face[:n_h] = he_face
        state.vertex_he[:n_v] = vertex_he
        state.face_he[:n_f] = face_he
        state.points[:n_v] = points
        state.vertex_data[:n_v] = vertex_columns
        state.vertex_data_nearest[:] = nearest_columns(vertex_layout)
        state.face_data[:n_f] = face_columns
        state.counts[VERTEX_SLOTS] = state.counts[LIVE_VERTICES] = n_v
        state.counts[EDGE_SLOTS] = state.counts[LIVE_EDGES] = n_e
        state.counts[FACE_SLOTS] = state.counts[LIVE_FACES] = n_f
        return cls(state, vertex_layout=vertex_layout, face_layout=face_layout)

    # ------------------------------------------------------------------ sizes
    @property
    def n_vertices(self) -> int:
        """Live vertices."""
        return int(self.state.counts[LIVE_VERTICES])

    @property
    def n_edges(self) -> int:
        return int(self.state.counts[LIVE_EDGES])

    @property
    def n_faces(self) -> int:
        return int(self.state.counts[LIVE_FACES])

    @property
    def euler_characteristic(self) -> int:
        """V − E + F over live elements (an isolated vertex counts 1)."""
        return self.n_vertices - self.n_edges + self.n_faces

    @property
    def vertex_slots(self) -> int:
        """Vertex ids in use, live or deleted: valid ids are ``0 .. vertex_slots - 1``."""
        return int(self.state.counts[VERTEX_SLOTS])

    @property
    def edge_slots(self) -> int:
        return int(self.state.counts[EDGE_SLOTS])

    @property
    def face_slots(self) -> int:
        return int(self.state.counts[FACE_SLOTS])

    @property
    def capacity(self) -> tuple[int, int, int]:
        """(vertices, edges, faces) slots allocated."""
        s = self.state
        return len(s.vertex_he), len(s.edge_deleted), len(s.face_he)

    @property
    def points(self) -> NDArray[np.float64]:
        """(vertex_slots, 3) positions, a writable view (deleted slots hold stale values)."""
        return self.state.points[:self.vertex_slots]

    @property
    def locked_vertex(self) -> NDArray[np.bool_]:
        """(vertex_slots,) writable view: locked vertices are never removed by a collapse."""
        return self.state.locked_vertex[:self.vertex_slots]

    @property
    def locked_edge(self) -> NDArray[np.bool_]:
        """(edge_slots,) writable view: locked edges are never collapsed, flipped, moved or removed."""
        return self.state.locked_edge[:self.edge_slots]

    def live_vertices(self) -> NDArray[np.intp]:
        return np.flatnonzero(~self.state.vertex_deleted[:self.vertex_slots])

    def live_edges(self) -> NDArray[np.intp]:
        return np.flatnonzero(~self.state.edge_deleted[:self.edge_slots])

    def live_faces(self) -> NDArray[np.intp]:
        return np.flatnonzero(~self.state.face_deleted[:self.face_slots])

    def lock_boundary(self) -> None:
        """Lock every boundary vertex and boundary edge (adds to the current locks)."""
        vertices, edges = _boundary_flags(self.state)
        self.locked_vertex[vertices] = True
        self.locked_edge[edges] = True

    # ------------------------------------------------------------------ queries
    def halfedge(self, e: int, i: int = 0) -> int:
        """Half-edge ``2e + i`` of edge e."""
        return 2 * int(e) + int(i)

    def from_vertex(self, h: int) -> int:
        return int(self.state.he_to[int(h) ^ 1])

    def to_vertex(self, h: int) -> int:
        return int(self.state.he_to[int(h)])

    def edge_vertices(self, e: int) -> tuple[int, int]:
        """(from, to) of half-edge 2e."""
        return self.from_vertex(2 * int(e)), self.to_vertex(2 * int(e))

    def find_halfedge(self, a: int, b: int) -> int:
        """The half-edge a → b, or −1."""
        return int(_run_query(self.state, 0, self._vertex(a), self._vertex(b)))

    def valence(self, v: int) -> int:
        return int(_run_query(self.state, 1, self._vertex(v), 0))

    def is_boundary_vertex(self, v: int) -> bool:
        h = self.state.vertex_he[self._vertex(v)]
        return bool(h < 0 or self.state.he_face[h] < 0)

    def is_boundary_edge(self, e: int) -> bool:
        e = self._edge(e)
        return bool(self.state.he_face[2 * e] < 0 or self.state.he_face[2 * e + 1] < 0)

    def vertex_ring(self, v: int) -> NDArray[np.int32]:
        """The neighbours of v in rotation order (clockwise, as the kernels rotate; empty if deleted)."""
        s = self.state
        h0 = int(s.vertex_he[self._vertex(v)])
        ring = []
        h = h0
        while h0 >= 0:
            ring.append(int(s.he_to[h]))
            h = int(s.he_next[h ^ 1])
            if h == h0:
                break
        return np.array(ring, np.int32)

    def face_vertices(self, f: int) -> NDArray[np.int32]:
        """The corners of live face f, from the from-vertex of its ``face_he``."""
        s = self.state
        f = self._face(f)
        if s.face_deleted[f]:
            raise EditError(f"face {f}: {STATUS_NAMES[DELETED]}", DELETED)
        h0 = int(s.face_he[f])
        corners = []
        h = h0
        while True:
            corners.append(int(s.he_to[h ^ 1]))
            h = int(s.he_next[h])
            if h == h0:
                break
        return np.array(corners, np.int32)

    # ------------------------------------------------------------------ guards
    def is_collapse_ok(self, h: int) -> bool:
        """See :func:`meshforge.editing.is_collapse_ok` (link condition, boundary rules, locks)."""
        return bool(_run_guard(self.state, 0, int(h)))

    def is_flip_ok(self, e: int) -> bool:
        return bool(_run_guard(self.state, 1, int(e)))

    def is_remove_edge_ok(self, e: int) -> bool:
        return bool(_run_guard(self.state, 2, int(e)))

    def is_remove_vertex_ok(self, v: int) -> bool:
        """See :func:`meshforge.editing.is_remove_vertex_ok` (the hole polygon stays simple; locks; no ears)."""
        return bool(_run_guard(self.state, 3, self._vertex(v)))

    def collapse_flips_normals(self, h: int, p: ArrayLike | None = None, *, max_angle: float = 90.0) -> bool:
        """Collapsing h with the kept vertex at p (default: where it is) turns a face by more than
        ``max_angle`` degrees or makes it degenerate."""
        return bool(_run_collapse_flips_normals(self.state, self._halfedge(h), self._collapse_point(h, p),
                                                float(np.cos(np.radians(max_angle)))))

    def collapse_quality(self, h: int, p: ArrayLike | None = None) -> tuple[float, float]:
        """(smallest angle in degrees, largest aspect ratio) of the triangles left by collapsing h."""
        angle, aspect = _run_quality(self.state, 0, self._halfedge(h), self._collapse_point(h, p))
        return float(np.degrees(angle)), float(aspect)

    def vertex_quality(self, v: int) -> tuple[float, float]:
        """(smallest angle in degrees, largest aspect ratio) of the triangles around v."""
        angle, aspect = _run_quality(self.state, 1, self._vertex(v), np.zeros(3))
        return float(np.degrees(angle)), float(aspect)

    def face_quality(self, f: int) -> tuple[float, float]:
        angle, aspect = _run_quality(self.state, 2, self._face(f), np.zeros(3))
        return float(np.degrees(angle)), float(aspect)

    # ------------------------------------------------------------------ operators
    def collapse(self, h: int, p: ArrayLike | None = None, *, check: bool = True) -> int:
        """Collapse half-edge h (its from-vertex goes); the kept vertex moves to p if given.

        With ``check`` (default) a collapse that :meth:`is_collapse_ok` refuses raises
        :class:`EditError` and changes nothing.  Returns the kept vertex.
        """
        target = None if p is None else _point(p)
        v = self._status(_run_collapse(self.state, int(h), bool(check)), "collapse", h)
        if target is not None:
            self.state.points[v] = target
        return v

    def flip(self, e: int, *, check: bool = True) -> int:
        """Flip edge e (two triangles: the other diagonal); raises :class:`EditError` if refused."""
        return self._status(_run_flip(self.state, int(e), bool(check)), "flip", e)

    def split_edge(self, e: int, p: ArrayLike | None = None) -> int:
        """New vertex at p (default: the midpoint) on edge e, its triangles split; returns the vertex."""
        if p is None:
            a, b = self.edge_vertices(self._edge(e))
            p = 0.5 * (self.state.points[a] + self.state.points[b])
        return self._grow_and_run(_run_split_edge, int(e), _point(p), "split_edge", extra=(1, 3, 2))

    def split_face(self, f: int, p: ArrayLike | None = None) -> int:
        """New vertex at p (default: the centroid) inside face f, fanned to its corners; returns it."""
        if p is None:
            p = self.state.points[self.face_vertices(f)].mean(axis=0)
        degree = len(self.face_vertices(f))
        return self._grow_and_run(_run_split_face, int(f), _point(p), "split_face", extra=(1, degree, degree - 1))

    def insert_vertex(self, e: int, p: ArrayLike | None = None) -> int:
        """New vertex at p (default: midpoint) on edge e without splitting faces; returns it."""
        if p is None:
            a, b = self.edge_vertices(self._edge(e))
            p = 0.5 * (self.state.points[a] + self.state.points[b])
        return self._grow_and_run(_run_insert_vertex, int(e), _point(p), "insert_vertex", extra=(1, 1, 0))

    def insert_edge(self, h0: int, h1: int) -> int:
        """Cut the face of h0 and h1 from to(h0) to to(h1); returns the new half-edge."""
        return self._grow_and_run(_run_insert_edge, int(h0), int(h1), "insert_edge", extra=(0, 1, 1))

    def remove_edge(self, e: int) -> int:
        """Merge the two faces of edge e (refused when they share another vertex); returns the face kept."""
        return self._status(_run_remove_edge(self.state, int(e)), "remove_edge", e)

    def remove_vertex(self, v: int) -> int:
        """Remove vertex v with its edges and faces; returns the one polygon face left for the hole.

        Refused (:class:`EditError`) when :meth:`is_remove_vertex_ok` says no.  Triangulate the
        hole with :meth:`insert_diagonal`.
        """
        return self._status(_run_remove_vertex(self.state, int(v)), "remove_vertex", v)

    def insert_diagonal(self, f: int, a: int, b: int) -> int:
        """Cut face f between its corners a and b; returns the new half-edge a → b (f keeps b … a)."""
        pair = np.array([int(a), int(b)], np.int64)
        return self._grow_and_run(_run_insert_diagonal, int(f), pair, "insert_diagonal", extra=(0, 1, 1))

    # ------------------------------------------------------------------ capacity and output
    def reserve(self, n_vertices: int = 0, n_faces: int = 0, n_edges: int | None = None) -> None:
        """Make room for at least this many *more* vertices, faces and edges (edges default V + F).

        Reallocates (copies) the arrays: kernels must be given the new :attr:`state`.
        """
        n_edges = int(n_vertices) + int(n_faces) if n_edges is None else int(n_edges)
        cap_v, cap_e, cap_f = self.capacity
        need = (self.vertex_slots + int(n_vertices), self.edge_slots + n_edges, self.face_slots + int(n_faces))
        if need[0] <= cap_v and need[1] <= cap_e and need[2] <= cap_f:
            return
        self.state = resized_state(self.state, *_check_capacity(max(cap_v, need[0]), max(cap_e, need[1]),
                                                                max(cap_f, need[2])))

    def collect_garbage(self) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
        """Renumber in place without the deleted elements; returns (vertex_map, edge_map, face_map) old → new."""
        maps: tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]] = _run_collect_garbage(self.state)
        return maps

    def compact(self) -> tuple[Mesh, NDArray[np.int32], NDArray[np.int32]]:
        """The live mesh as a new :class:`~meshforge.Mesh`, with (vertex_map, face_map) old → new (−1: deleted).

        Vertex and face attributes of the source mesh come back with their names and dtypes
        (rows of new elements as described in the class docstring).  This editable mesh is not
        changed and stays usable.
        """
        vertex_map, face_map, indices, offsets = export_faces(self.state)
        keep_v = vertex_map >= 0
        vertex_attributes, face_attributes = self.attributes_of(keep_v, face_map >= 0)
        mesh = Mesh(self.points[keep_v], indices, face_offsets=offsets, vertex_attributes=vertex_attributes,
                    face_attributes=face_attributes)
        return mesh, vertex_map, face_map

    def attributes_of(self, vertices: _Selection, faces: _Selection) -> tuple[dict[str, NDArray[Any]],
                                                                              dict[str, NDArray[Any]]]:
        """(vertex attributes, face attributes) by name, as :meth:`compact` returns them, of the
        vertex slots ``vertices`` and the face slots ``faces`` (index or mask arrays)."""
        return (unpack_columns(self.state.vertex_data[:self.vertex_slots][vertices], self._vertex_layout),
                unpack_columns(self.state.face_data[:self.face_slots][faces], self._face_layout))

    def check_invariants(self) -> None:
        """Check every half-edge invariant of the live elements; raise :class:`InvariantError` at the first failure."""
        code, element = check_state(self.state)
        if code != 0:
            raise InvariantError(code, element)

    def __repr__(self) -> str:
        cap_v, cap_e, cap_f = self.capacity
        return (f"<EditableMesh {self.n_vertices} vertices, {self.n_edges} edges, {self.n_faces} faces "
                f"(slots {self.vertex_slots}/{cap_v}, {self.edge_slots}/{cap_e}, {self.face_slots}/{cap_f})>")

    # ------------------------------------------------------------------ helpers
    def _grow_and_run(self, entry: Callable[..., int], a: int, b: int | NDArray[Any], name: str, *,
                      extra: tuple[int, int, int]) -> int:
        status = entry(self.state, a, b)
        if status == NO_CAPACITY:
            cap_v, cap_e, cap_f = self.capacity
            self.reserve(max(extra[0], cap_v // 2), max(extra[2], cap_f // 2), max(extra[1], cap_e // 2))
            status = entry(self.state, a, b)
        return self._status(status, name, a)

    @staticmethod
    def _status(status: int, name: str, element: int) -> int:
        status = int(status)
        if status < 0:
            raise EditError(f"{name}({element}): {STATUS_NAMES.get(status, status)}", status)
        return status

    def _collapse_point(self, h: int, p: ArrayLike | None) -> NDArray[np.float64]:
        h = self._halfedge(h)
        if self.state.edge_deleted[h >> 1]:
            raise EditError(f"half-edge {h}: {STATUS_NAMES[DELETED]}", DELETED)
        return self.state.points[self.to_vertex(h)].copy() if p is None else _point(p)

    def _vertex(self, v: int) -> int:
        return _in_range(v, self.vertex_slots, "vertex")

    def _edge(self, e: int) -> int:
        return _in_range(e, self.edge_slots, "edge")

    def _face(self, f: int) -> int:
        return _in_range(f, self.face_slots, "face")

    def _halfedge(self, h: int) -> int:
        return _in_range(h, 2 * self.edge_slots, "half-edge")


def _in_range(i: int, n: int, what: str) -> int:
    i = int(i)
    if not 0 <= i < n:
        raise IndexError(f"{what} {i} out of range 0..{n - 1}")
    return i


def _point(p: ArrayLike) -> NDArray[np.float64]:
    p = np.ascontiguousarray(p, dtype=np.float64).reshape(-1)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise ParameterError(f"a point must be 3 finite numbers, got {p!r}")
    return p


def _check_capacity(cap_v: int, cap_e: int, cap_f: int) -> tuple[int, int, int]:
    if max(cap_v, 2 * cap_e, cap_f) > _INT32_MAX:
        from ..errors import InvalidMeshError

        raise InvalidMeshError(f"capacity ({cap_v} vertices, {cap_e} edges, {cap_f} faces) exceeds the int32 ids")
    return int(cap_v), int(cap_e), int(cap_f)


def nearest_columns(layout: Iterable[_Column]) -> NDArray[np.bool_]:
    """(columns,) bool: which packed columns are copied from the nearest parent (integer, boolean)."""
    return np.array([nearest for (_, _, tail, nearest) in layout for _ in range(int(np.prod(tail, dtype=np.int64)))],
                    dtype=np.bool_)


def _pack(attributes: Mapping[str, ArrayLike], n: int) -> tuple[NDArray[np.float64], list[_Column]]:
    """Numeric attributes as float64 columns; layout entries (name, dtype, tail shape, nearest)."""
    columns, layout = [], []
    for name, values in attributes.items():
        values = np.asarray(values)
        if values.dtype.kind not in "biuf":
            continue  # strings, objects, complex: not carried
        if values.dtype.kind in "iu" and values.size and np.abs(values).max() > 2**53:
            continue  # would not survive float64
        columns.append(values.reshape(n, -1).astype(np.float64))
        layout.append((name, values.dtype, values.shape[1:], values.dtype.kind != "f"))
    data = np.concatenate(columns, axis=1) if columns else np.zeros((n, 0))
    return np.ascontiguousarray(data), layout


def unpack_columns(data: NDArray[np.float64], layout: Iterable[_Column]) -> dict[str, NDArray[Any]]:
    """The attributes packed as float64 columns (the inverse of ``_pack``), with their names, dtypes and shapes."""
    attributes, start = {}, 0
    for name, dtype, tail, nearest in layout:
        width = int(np.prod(tail, dtype=np.int64))
        block = data[:, start:start + width]
        start += width
        if nearest:
            block = np.rint(block)
        attributes[name] = block.astype(dtype).reshape((len(data),) + tuple(tail))
    return attributes
