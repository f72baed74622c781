"""Cutting a face list into an oriented 2-manifold (:func:`split_nonmanifold`) and back (:func:`weld`).

Definitions (those of :mod:`meshforge.analysis`):

- a *side* of edge {a, b} is a face corner running along it (a → b or b → a);
- a *non-manifold edge* has three or more sides; an *inconsistent edge* has two sides running
  the same direction;
- *cutting* an edge means its faces no longer share it: each side gets its own copy of the edge
  unless the faces stay joined around both ends through other, un-cut edges;
- a *fan* of vertex v is a maximal set of faces at v connected through shared, un-cut edges at v;
  a vertex with more than one fan is non-manifold (a bow-tie or a pinch).

:func:`split_nonmanifold` cuts every non-manifold edge (and every inconsistent one when asked),
then gives every fan of every vertex its own vertex: the cutting half of Guéziec, Taubin, Lazarus
& Horn, "Cutting and stitching: converting sets of polygons to manifold surfaces", IEEE TVCG 7(2),
2001.  Nothing moves and no face is dropped.  Why the result always builds half-edges: at a vertex
every face has exactly two sides (no face repeats a vertex), and an un-cut edge has at most two
sides, so the faces around a vertex joined through un-cut edges form paths and cycles.  A face at
a cut edge is the end of such a path, so a path holds at most two of that edge's faces, and, its
edges being consistent, two such ends run the cut edge in opposite directions — sharing it again
is then a manifold edge.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DegenerateFaceError, ParameterError
from .._kernels import union_find
from ..mesh import INDEX_DTYPE, Mesh

__all__ = ["SplitReport", "split_nonmanifold", "weld"]


@dataclass(frozen=True)
class SplitReport:
    """What :func:`split_nonmanifold` did.

    ``nonmanifold_edges``: edges with three or more faces, cut; ``inconsistent_edges``: two-face
    edges whose faces run them the same way, cut (0 unless ``cut_inconsistent``);
    ``split_vertices``: input vertices that became more than one vertex (one per fan);
    ``added_vertices``: copies added (output vertices − input vertices);
    ``vertex_origin`` (V_out,): the input vertex each output vertex copies — the identity on the
    first V_in vertices, copies appended after them.  :meth:`to_dict` leaves ``vertex_origin`` out.
    """

    vertices: int
    faces: int
    nonmanifold_edges: int
    inconsistent_edges: int
    split_vertices: int
    added_vertices: int
    vertex_origin: np.ndarray = field(repr=False, compare=False)

    def to_dict(self) -> dict[str, int]:
        return {"vertices": self.vertices, "faces": self.faces, "nonmanifold_edges": self.nonmanifold_edges,
                "inconsistent_edges": self.inconsistent_edges, "split_vertices": self.split_vertices,
                "added_vertices": self.added_vertices}

    def then(self, later: SplitReport) -> SplitReport:
        """The report of this split followed by ``later`` (a split of this split's output)."""
        return _report(self.vertices, self.faces, self.nonmanifold_edges + later.nonmanifold_edges,
                       self.inconsistent_edges + later.inconsistent_edges, self.vertex_origin[later.vertex_origin])


def split_nonmanifold(mesh: Mesh, *, cut_inconsistent: bool = True) -> tuple[Mesh, SplitReport]:
    """Cut non-manifold (and inconsistent) edges, then give each fan of a vertex its own vertex.

    The face set becomes an oriented 2-manifold with boundary without moving or dropping
    anything (see the module docstring for the definitions and why the result always builds a
    :class:`~meshforge.halfedge.HalfEdges`).  Output faces are the input faces in the same order
    and winding with remapped vertex indices; a vertex's first fan (the one holding its lowest
    corner) keeps the vertex's index, every further fan gets a copy appended after the input
    vertices, at the same position and with the same vertex attributes.  Unreferenced vertices
    are kept.  This is what OpenMesh's importer and PMP do to faces they cannot add, made
    independent of the face order; :func:`weld` undoes it.

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh without degenerate faces.
    cut_inconsistent : bool, default True
        Also cut two-face edges whose faces run them the same way (needed for a half-edge mesh).
        ``False`` keeps such faces together, for :func:`meshforge.orientation.orient` to fix
        afterwards; until then the output can still hold inconsistent edges.

    Returns
    -------
    (Mesh, SplitReport)

    Raises
    ------
    DegenerateFaceError
        A face repeats a vertex: remove such faces first with :func:`meshforge.repair.clean`.
    """
    degenerate = mesh.degenerate_faces()
    if len(degenerate):
        raise DegenerateFaceError(degenerate, hint="remove them first with meshforge.repair.clean "
                                                   "(or run `meshforge repair`, which does both)")
    idx = mesh.face_indices
    n_vertices, n_corners = mesh.n_vertices, mesh.n_corners
    if n_corners == 0:
        return mesh, _report(n_vertices, 0, 0, 0, np.arange(n_vertices, dtype=INDEX_DTYPE))
    corner_next = mesh.corner_next
    corner_edge = mesh.corner_edges
    offsets, by_edge = mesh.edge_corners
    sides = np.diff(offsets)
    uphill = idx < idx[corner_next]  # the side runs from the smaller vertex to the larger
    uphill_sides = np.bincount(corner_edge, weights=uphill, minlength=len(sides))
    crowded = sides >= 3
    inconsistent = (sides == 2) & (uphill_sides != 1)
    cut = crowded | (inconsistent if cut_inconsistent else False)

    fan = _fans(idx, corner_next, uphill, offsets, by_edge, (sides == 2) & ~cut)
    vertex_of_fan, vertex_origin = _number_fans(fan, idx, n_vertices)
    report = _report(n_vertices, mesh.n_faces, int(crowded.sum()),
                     int((cut & inconsistent).sum()), vertex_origin)
    if report.added_vertices == 0:
        return mesh, report
    return Mesh(
        mesh.vertices[vertex_origin],
        vertex_of_fan[fan],
        face_offsets=mesh.face_offsets,
        vertex_attributes={k: v[vertex_origin] for k, v in mesh.vertex_attributes.items()},
        face_attributes=mesh.face_attributes,
        corner_attributes=mesh.corner_attributes,
    ), report


def weld(mesh: Mesh, vertex_origin: ArrayLike) -> Mesh:
    """Merge the vertices that copy the same vertex: the inverse of :func:`split_nonmanifold`.

    Output vertex j stands for the j-th smallest origin (so when the origins are 0..n−1, output
    vertex k is origin k) and takes the position and vertex attributes of its first copy; faces
    keep their order, winding, face and corner attributes.  ``weld(*split_nonmanifold(m))``
    equals ``m``.

    Parameters
    ----------
    mesh : Mesh
    vertex_origin : (V,) array_like of int, or a :class:`SplitReport`
        The origin of every vertex of ``mesh`` (``SplitReport.vertex_origin``).
    """
    origin = np.asarray(getattr(vertex_origin, "vertex_origin", vertex_origin))
    if origin.shape != (mesh.n_vertices,) or (origin.size and (origin.dtype.kind not in "iu" or origin.min() < 0)):
        raise ParameterError(f"vertex_origin must hold one non-negative integer per vertex ({mesh.n_vertices}), "
                         f"got shape {origin.shape} and dtype {origin.dtype}")
    _, first, inverse = np.unique(origin, return_index=True, return_inverse=True)
    inverse = inverse.ravel().astype(INDEX_DTYPE)
    if len(first) == mesh.n_vertices and np.array_equal(inverse, np.arange(mesh.n_vertices)):
        return mesh
    return Mesh(
        mesh.vertices[first],
        inverse[mesh.face_indices],
        face_offsets=mesh.face_offsets,
        vertex_attributes={k: v[first] for k, v in mesh.vertex_attributes.items()},
        face_attributes=mesh.face_attributes,
        corner_attributes=mesh.corner_attributes,
        allow_degenerate_faces=True,
    )


# ---------------------------------------------------------------------------------------- steps
def _fans(idx: NDArray[np.int32], corner_next: NDArray[np.int32], uphill: NDArray[np.bool_], offsets: NDArray[np.int64], by_edge: NDArray[np.int32],
          joined: NDArray[np.bool_]) -> NDArray[np.int32]:
    """(C,) the fan of each corner ("vertex idx[c] in its face"), numbered by smallest corner.

    Across a joined edge {a, b} with sides c1, c2, the nodes of c1 and c2 at a are one fan, and
    so are those at b.  A corner c is the node of its face at idx[c] and corner_next[c] the node
    at the other end of its side.
    """
    corners = np.arange(len(idx), dtype=INDEX_DTYPE)
    at_lo = np.where(uphill, corners, corner_next).astype(INDEX_DTYPE)  # node at the edge's smaller vertex
    at_hi = np.where(uphill, corner_next, corners).astype(INDEX_DTYPE)
    first = offsets[:-1][joined]
    c1, c2 = by_edge[first], by_edge[first + 1]
    fan: NDArray[np.int32]
    _, fan = union_find(len(idx), np.concatenate([at_lo[c1], at_hi[c1]]), np.concatenate([at_lo[c2], at_hi[c2]]))
    return fan


def _number_fans(fan: NDArray[np.int32], idx: NDArray[np.int32], n_vertices: int) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Output vertex of every fan, and the origin of every output vertex.

    Fans are numbered by their smallest corner, so sorting them stably by vertex lists each
    vertex's fans in that order: the first keeps the vertex, the others become copies
    ``n_vertices, n_vertices + 1, …`` in (vertex, fan) order.
    """
    n_fans = int(fan.max()) + 1
    fan_vertex = np.empty(n_fans, dtype=INDEX_DTYPE)
    fan_vertex[fan] = idx  # joins never leave a vertex: all corners of a fan share it
    order = np.argsort(fan_vertex, kind="stable")
    sorted_vertex = fan_vertex[order]
    is_copy = np.r_[False, sorted_vertex[1:] == sorted_vertex[:-1]]
    vertex_of_fan = np.empty(n_fans, dtype=INDEX_DTYPE)
    vertex_of_fan[order] = np.where(is_copy, n_vertices + np.cumsum(is_copy) - 1, sorted_vertex)
    vertex_origin = np.concatenate([np.arange(n_vertices), sorted_vertex[is_copy]]).astype(INDEX_DTYPE)
    return vertex_of_fan, vertex_origin


def _report(n_vertices: int, n_faces: int, nonmanifold_edges: int, inconsistent_edges: int,
            vertex_origin: ArrayLike) -> SplitReport:
    copies = np.bincount(vertex_origin, minlength=n_vertices)
    vertex_origin = np.ascontiguousarray(vertex_origin, dtype=INDEX_DTYPE)
    vertex_origin.flags.writeable = False
    return SplitReport(vertices=int(n_vertices), faces=int(n_faces), nonmanifold_edges=int(nonmanifold_edges),
                       inconsistent_edges=int(inconsistent_edges), split_vertices=int(np.count_nonzero(copies > 1)),
                       added_vertices=int(len(vertex_origin) - n_vertices), vertex_origin=vertex_origin)
