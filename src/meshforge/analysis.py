"""Topology analysis of a raw face list: :func:`analyze` returns a :class:`TopologyReport`.

Unlike :class:`~meshforge.halfedge.HalfEdges`, which refuses what it cannot represent, this
works on any valid :class:`~meshforge.Mesh` — non-manifold, inconsistently oriented, with
degenerate or duplicate faces, in many parts — and counts what is wrong instead of raising.

Definitions:

- edges: the distinct vertex pairs {a, b}, a ≠ b, of consecutive face corners (a corner
  repeated in a degenerate face makes no edge); an edge's *sides* are the corners running along
  it (one per face, two if a face uses it twice);
- boundary edge: one side; non-manifold edge: three or more sides;
- boundary loops: connected components of the graph of boundary edges;
- components: faces connected through shared vertices; ``components_edge``: through shared edges;
- non-manifold vertex: a vertex whose incident faces, joined when they share an edge at the
  vertex, form more than one fan (a bow-tie or a pinch point);
- inconsistent edge: a two-sided edge whose two sides run the same direction;
- closed: no boundary edge and no non-manifold edge; manifold: no non-manifold edge or vertex;
- euler: V − E + F with V the *referenced* vertices (unreferenced vertices are not part of the
  surface; each would add 1);
- genus: per component (ordered by smallest face), from χ = 2 − 2g − b; only for manifold,
  oriented meshes without degenerate faces, else ``None``;
- degenerate face: repeats a vertex; duplicate face: same vertices (as a multiset, in any
  order) as an earlier face; duplicate vertex: same position (exactly) as an earlier vertex.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ._kernels import repeated_rows, union_find

if TYPE_CHECKING:
    from .mesh import Mesh

__all__ = ["analyze", "TopologyReport"]

_INDEX = np.int32


@dataclass(frozen=True)
class TopologyReport:
    """Counts of a mesh's topology and of everything that keeps it from being a clean manifold.

    The ``*_list`` fields hold the offending elements (edges as (k, 2) vertex pairs with the
    smaller vertex first, vertices and faces as ids); :meth:`to_dict` leaves them out unless
    ``elements=True``.
    """

    vertices: int
    faces: int
    edges: int
    face_degrees: dict[int, int]
    components: int
    components_edge: int
    boundary_edges: int
    boundary_loops: int
    nonmanifold_edges: int
    nonmanifold_vertices: int
    inconsistent_edges: int
    oriented: bool
    closed: bool
    manifold: bool
    euler: int
    genus: tuple[int, ...] | None
    degenerate_faces: int
    duplicate_faces: int
    unreferenced_vertices: int
    duplicate_vertices: int
    nonmanifold_edge_list: np.ndarray = field(repr=False, compare=False)
    nonmanifold_vertex_list: np.ndarray = field(repr=False, compare=False)
    inconsistent_edge_list: np.ndarray = field(repr=False, compare=False)
    degenerate_face_list: np.ndarray = field(repr=False, compare=False)
    duplicate_face_list: np.ndarray = field(repr=False, compare=False)

    _COUNTS = ("vertices", "faces", "edges", "face_degrees", "components", "components_edge", "boundary_edges",
               "boundary_loops", "nonmanifold_edges", "nonmanifold_vertices", "inconsistent_edges", "oriented",
               "closed", "manifold", "euler", "genus", "degenerate_faces", "duplicate_faces",
               "unreferenced_vertices", "duplicate_vertices")
    _LISTS = ("nonmanifold_edge_list", "nonmanifold_vertex_list", "inconsistent_edge_list",
              "degenerate_face_list", "duplicate_face_list")

    def to_dict(self, *, elements: bool = False) -> dict[str, object]:
        """Plain Python values (int, bool, list, dict) ready for ``json.dumps``; lists too if ``elements``."""
        out: dict[str, object] = {}
        for key in self._COUNTS:
            value = getattr(self, key)
            if key == "face_degrees":
                value = {int(k): int(v) for k, v in value.items()}
            elif key == "genus":
                value = None if value is None else [int(g) for g in value]
            elif isinstance(value, (bool, np.bool_)):
                value = bool(value)
            else:
                value = int(value)
            out[key] = value
        if elements:
            for key in self._LISTS:
                out[key] = np.asarray(getattr(self, key)).tolist()
        return out

    def __str__(self) -> str:
        degrees = ", ".join(f"{_degree_name(k)} {v}" for k, v in sorted(self.face_degrees.items())) or "none"
        genus = "" if self.genus is None else f", genus {', '.join(map(str, self.genus))}"
        lines = [
            f"vertices              {self.vertices} (unreferenced {self.unreferenced_vertices}, "
            f"duplicate positions {self.duplicate_vertices})",
            f"edges                 {self.edges} (boundary {self.boundary_edges}, "
            f"non-manifold {self.nonmanifold_edges})",
            f"faces                 {self.faces} ({degrees}; degenerate {self.degenerate_faces}, "
            f"duplicate {self.duplicate_faces})",
            f"components            {self.components} through vertices, {self.components_edge} through edges",
            f"boundary loops        {self.boundary_loops}",
            f"non-manifold vertices {self.nonmanifold_vertices}",
            "orientation           " + ("consistent" if self.oriented
                                          else f"{self.inconsistent_edges} inconsistent edges"),
            f"closed                {'yes' if self.closed else 'no'}; manifold {'yes' if self.manifold else 'no'}",
            f"euler characteristic  {self.euler}{genus}",
        ]
        return "\n".join(lines)


def analyze(mesh: Mesh) -> TopologyReport:
    """Topology counts of ``mesh``'s raw face list (see the module docstring for the definitions).

    Never raises on a valid :class:`~meshforge.Mesh`; the mesh's (cached) edge numbering, one
    vectorised pass and union-find, about as fast as building half-edges.
    """
    n_vertices, n_faces = mesh.n_vertices, mesh.n_faces
    idx = mesh.face_indices
    degrees = mesh.face_degrees
    corner_faces = mesh.corner_faces
    corner_next = mesh.corner_next

    corner_edge = mesh.corner_edges
    edge_lo, edge_hi = np.ascontiguousarray(mesh.edges.T)
    sides = np.diff(mesh.edge_corners[0])
    corner_to = idx[corner_next]
    proper = edge_lo != edge_hi  # a vertex repeated consecutively makes a zero-length "edge": not an edge
    downhill = np.bincount(corner_edge, weights=idx > corner_to, minlength=len(sides)).astype(np.int64)
    boundary = proper & (sides == 1)
    crowded = proper & (sides >= 3)
    inconsistent = proper & (sides == 2) & (downhill != 1)
    edge_pairs = np.stack([edge_lo, edge_hi], axis=1)

    referenced = np.bincount(idx, minlength=n_vertices) > 0 if n_vertices else np.zeros(0, bool)
    n_referenced = int(np.count_nonzero(referenced))
    n_edges = int(np.count_nonzero(proper))

    # Faces and vertices in one graph: components through shared vertices.
    vertex_count, node_labels = union_find(n_faces + n_vertices, corner_faces.astype(_INDEX),
                                            (idx + n_faces).astype(_INDEX))
    face_labels = node_labels[:n_faces]
    n_components = int(face_labels.max()) + 1 if n_faces else 0  # a face is its component's smallest node

    on_proper = proper[corner_edge]
    representative = np.empty(len(sides), _INDEX)
    representative[corner_edge] = np.arange(len(idx), dtype=_INDEX)  # any side of each edge
    other_side = representative[corner_edge]
    edge_count, _ = union_find(n_faces, corner_faces[on_proper].astype(_INDEX),
                                corner_faces[other_side[on_proper]].astype(_INDEX))

    b_lo, b_hi = edge_lo[boundary], edge_hi[boundary]
    _, vertex_loop = union_find(n_vertices, b_lo, b_hi)
    loop_ids = np.unique(vertex_loop[b_lo])

    pinched = _pinched_vertices(idx, corner_to, corner_next, corner_edge, other_side, proper, n_vertices)

    degenerate = np.asarray(mesh.degenerate_faces(), dtype=_INDEX)
    duplicate = mesh.duplicate_faces()
    manifold = not crowded.any() and len(pinched) == 0
    oriented = not inconsistent.any()
    euler = n_referenced - n_edges + n_faces

    genus = None
    if manifold and oriented and len(degenerate) == 0:
        vertex_labels = node_labels[n_faces:]
        v = np.bincount(vertex_labels[referenced], minlength=n_components)
        e = np.bincount(vertex_labels[edge_lo[proper]], minlength=n_components)
        f = np.bincount(face_labels, minlength=n_components)
        first_vertex_of_loop = np.zeros(len(loop_ids), _INDEX)
        if len(loop_ids):
            order = np.argsort(vertex_loop[b_lo], kind="stable")
            keys = vertex_loop[b_lo][order]
            first_vertex_of_loop = b_lo[order][np.r_[True, keys[1:] != keys[:-1]]]
        b = np.bincount(vertex_labels[first_vertex_of_loop], minlength=n_components)
        genus = tuple(int(g) for g in (2 - b - (v - e + f)) // 2)

    degree_counts = np.bincount(degrees)
    unique_degrees = np.flatnonzero(degree_counts)
    return TopologyReport(
        vertices=n_vertices,
        faces=n_faces,
        edges=n_edges,
        face_degrees={int(k): int(degree_counts[k]) for k in unique_degrees},
        components=n_components,
        components_edge=int(edge_count),
        boundary_edges=int(np.count_nonzero(boundary)),
        boundary_loops=len(loop_ids),
        nonmanifold_edges=int(np.count_nonzero(crowded)),
        nonmanifold_vertices=len(pinched),
        inconsistent_edges=int(np.count_nonzero(inconsistent)),
        oriented=bool(oriented),
        closed=not boundary.any() and not crowded.any(),
        manifold=bool(manifold),
        euler=int(euler),
        genus=genus,
        degenerate_faces=len(degenerate),
        duplicate_faces=len(duplicate),
        unreferenced_vertices=n_vertices - n_referenced,
        duplicate_vertices=_duplicate_vertex_count(mesh.vertices),
        nonmanifold_edge_list=_readonly(edge_pairs[crowded]),
        nonmanifold_vertex_list=_readonly(pinched),
        inconsistent_edge_list=_readonly(edge_pairs[inconsistent]),
        degenerate_face_list=_readonly(degenerate),
        duplicate_face_list=_readonly(duplicate),
    )


def _pinched_vertices(idx: NDArray[np.int32], corner_to: NDArray[np.int32], corner_next: NDArray[np.int32],
                      corner_edge: NDArray[np.int32], other_side: NDArray[np.int32], proper: NDArray[np.bool_],
                      n_vertices: int) -> NDArray[np.int32]:
    """Vertices whose faces form more than one fan.

    Each corner is a node "vertex v in face f".  The sides along an edge {a, b} join their nodes
    at a and their nodes at b (through any edge, manifold or not: faces around a non-manifold
    edge are still one fan at its ends).  A vertex whose nodes fall into more than one group is
    non-manifold.
    """
    n_corners = len(idx)
    if n_corners == 0:
        return np.zeros(0, _INDEX)
    corners = np.arange(n_corners, dtype=_INDEX)
    uphill = idx < corner_to
    node_lo = np.where(uphill, corners, corner_next).astype(_INDEX)
    node_hi = np.where(uphill, corner_next, corners).astype(_INDEX)
    keep = proper[corner_edge]
    a = np.concatenate([node_lo[keep], node_hi[keep]])
    b = np.concatenate([node_lo[other_side[keep]], node_hi[other_side[keep]]])
    n_fans, fan = union_find(n_corners, a, b)
    fan_vertex = np.empty(n_fans, _INDEX)
    fan_vertex[fan] = idx  # joins never leave a vertex: every fan has one
    return np.flatnonzero(np.bincount(fan_vertex, minlength=n_vertices) > 1).astype(_INDEX)


def _duplicate_vertex_count(vertices: np.ndarray) -> int:
    if len(vertices) < 2:
        return 0
    return int(np.count_nonzero(repeated_rows(vertices)))


def _readonly(array: np.ndarray) -> np.ndarray:
    array = np.ascontiguousarray(array)
    array.flags.writeable = False
    return array


def _degree_name(k: int) -> str:
    return {3: "tri", 4: "quad", 5: "pent", 6: "hex"}.get(int(k), f"{k}-gon")
