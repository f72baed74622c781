"""Building blocks shared by the topology-changing polygon filters (truncate, bevel).

Both cut a mesh around its vertices: the new faces are the old faces with new corners, plus one
polygon around each cut vertex, whose corners come from the vertex's ordered ring of outgoing
half-edges (:meth:`HalfEdges.vertex_ring_halfedges`, counter-clockwise seen from outside, so
a polygon listed in ring order faces outwards).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..mesh import INDEX_DTYPE, Mesh

if TYPE_CHECKING:
    from ..halfedge import HalfEdges

Piece = tuple[NDArray[Any], ArrayLike, NDArray[Any], Mapping[str, NDArray[Any]]]
"""(flat corners, degrees, face attribute rows, corner attributes by name) of some faces."""


class Rings:
    """The ring slots of a half-edge mesh: slot i is outgoing half-edge ``halfedge[i]`` of vertex ``owner[i]``."""

    def __init__(self, he: HalfEdges) -> None:
        self.offsets, self.halfedge = (np.asarray(a, dtype=np.int64) for a in he.vertex_ring_halfedges())
        self.valence = np.diff(self.offsets)
        self.owner = np.repeat(np.arange(he.n_vertices, dtype=np.int64), self.valence)
        self.face = np.asarray(he.he_face, dtype=np.int64)[self.halfedge]
        self.slot_of = np.empty(he.n_halfedges, np.int64)
        self.slot_of[self.halfedge] = np.arange(len(self.halfedge))


def offsets_of(counts: np.ndarray) -> np.ndarray:
    offsets = np.zeros(len(counts) + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    return offsets


def drop_repeats(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(flat corners, degrees, kept (k, d) mask) of the cyclic polygons ``rows`` (k, d) with
    consecutive repeats removed."""
    keep = rows != np.roll(rows, 1, axis=1)
    return rows[keep], keep.sum(axis=1), keep


def corner_of_halfedge(he: HalfEdges, n_corners: int) -> NDArray[np.int64]:
    """(H,) the corner whose side is each half-edge (the inverse of ``corner_halfedge``), −1 on the boundary."""
    corner = np.full(he.n_halfedges, -1, np.int64)
    corner[np.asarray(he.corner_halfedge, np.int64)] = np.arange(n_corners)
    return corner


def build_mesh(vertices: np.ndarray, pieces: Iterable[Piece], *, vertex_attributes: Mapping[str, NDArray[Any]],
               face_attributes: Mapping[str, NDArray[Any]]) -> Mesh:
    """A mesh from face pieces ``(flat corners, degrees, face attribute rows, corner attributes)``,
    polygons of fewer than three corners dropped and unreferenced vertices removed (renumbered in
    order).  A corner attribute is kept when every piece has it."""
    flats, degrees, sources, corners = [], [], [], []
    for flat, degree, source, corner in pieces:
        degree = np.asarray(degree, np.int64)
        good = degree >= 3
        if not good.all():
            kept = np.repeat(good, degree)
            flat, degree, source = flat[kept], degree[good], source[good]
            corner = {name: values[kept] for name, values in corner.items()}
        flats.append(np.asarray(flat, np.int64))
        degrees.append(degree)
        sources.append(np.asarray(source, np.int64))
        corners.append(corner)
    flat = np.concatenate(flats)
    degree = np.concatenate(degrees)
    source = np.concatenate(sources)
    used = np.zeros(len(vertices), bool)
    used[flat] = True
    renumber = np.cumsum(used) - 1
    vertex = {name: values[used] for name, values in vertex_attributes.items()}
    face = {name: values[source] for name, values in face_attributes.items()}
    shared = set.intersection(*(set(c) for c in corners)) if corners else set()
    corner = {name: np.concatenate([c[name] for c in corners]) for name in corners[0] if name in shared} \
        if corners else {}
    return Mesh(vertices[used], renumber[flat].astype(INDEX_DTYPE), face_offsets=offsets_of(degree),
                vertex_attributes=vertex, face_attributes=face, corner_attributes=corner)
