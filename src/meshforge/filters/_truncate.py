"""Truncation: every vertex cut off at a fraction of its edges (the Archimedean truncation)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import check_real
from ..mesh import Mesh
from ._polygons import Rings, build_mesh, corner_of_halfedge, offsets_of

if TYPE_CHECKING:
    from ..halfedge import HalfEdges

__all__ = ["truncate"]


def truncate(mesh: Mesh, *, fraction: float = 1 / 3) -> Mesh:
    """Cut every vertex off through the points at ``fraction`` of its edges: the truncation t of a polyhedron.

    Each half-edge h from v to w gets a new vertex p_h = v + τ (w − v), τ = ``fraction``.  Every
    n-gon becomes a 2n-gon (p_h, p_twin(h) along each of its edges), and every vertex of valence
    k is replaced by the k-gon of the points p_h of its outgoing half-edges, in ring order, so it
    faces outwards.  V' = 2E, E' = 3E, F' = F + V: the Euler characteristic is kept.  On a
    regular polyhedron with edge length a the new edges have lengths (1 − 2τ) a and
    2 τ a sin(α/2) (α = π (n − 2)/n the angle of the n-gons), so τ = 1 / (2 + 2 cos(π/n)) gives
    regular 2n-gons:
    the Archimedean truncations (τ = 1/3 for the tetrahedron, icosahedron and octahedron,
    1 / (2 + √2) for the cube).  τ = 1/2 is the rectification (Conway's *ambo*): the two points
    of an edge merge into its midpoint and faces keep their degree.

    Boundary (a documented choice): the polygon of a boundary vertex is closed through the
    vertex itself, so the outline of an open mesh is kept (its edges are split into three).
    Isolated vertices are dropped.  Float vertex attributes are interpolated along the edges,
    others taken from the nearer end; face attributes are copied (a vertex polygon takes those
    of the first face around its vertex); float corner attributes (UVs) are interpolated inside
    the old face each new corner lies in (a vertex polygon's corners along their edges' faces).

    J. H. Conway, H. Burgiel, C. Goodman-Strauss, *The Symmetries of Things*, A K Peters 2008,
    ch. 21 (the operations t and a); G. W. Hart, *Conway Notation for Polyhedra*, 1998.

    Parameters
    ----------
    mesh : Mesh
        A manifold, consistently oriented polygon mesh (with or without boundary).
    fraction : float, default 1/3
        τ in (0, 1/2]: where each edge is cut, as a share of its length from each end.

    Returns
    -------
    Mesh
        Old faces first (in input order), then one polygon per vertex (in vertex order).
    """
    tau = check_real("fraction", fraction, minimum=0.0, exclusive=True, maximum=0.5)
    he = mesh.halfedges
    rings = Rings(he)
    H = he.n_halfedges
    frm = np.asarray(he.he_from_vertex, np.int64)
    to = np.asarray(he.he_to_vertex, np.int64)
    P = mesh.vertices
    rectify = tau == 0.5
    point_of = (np.arange(H) >> 1) if rectify else np.arange(H)
    ends = (frm[0::2], to[0::2]) if rectify else (frm, to)
    points = P[ends[0]] + tau * (P[ends[1]] - P[ends[0]])

    boundary = np.flatnonzero(he.is_boundary_vertex)
    vertex_point = np.full(mesh.n_vertices, -1, np.int64)
    vertex_point[boundary] = len(points) + np.arange(len(boundary))
    vertices = np.concatenate([points, P[boundary]])

    # Old faces: corner c (half-edge h from its vertex) contributes p_h, then p_twin(h).
    corner_he = np.asarray(he.corner_halfedge, np.int64)
    if rectify:
        face_flat, face_degrees = point_of[corner_he], mesh.face_degrees
    else:
        face_flat = np.stack([point_of[corner_he], point_of[corner_he ^ 1]], axis=1).ravel()
        face_degrees = 2 * mesh.face_degrees

    # Vertex polygons: the ring's points, closed through the vertex on the boundary.
    closing = he.is_boundary_vertex.astype(np.int64)
    counts = rings.valence + closing
    offsets = offsets_of(counts)
    flat = np.empty(int(counts.sum()), np.int64)
    position = offsets[rings.owner] + (np.arange(len(rings.owner)) - rings.offsets[rings.owner])
    flat[position] = point_of[rings.halfedge]
    flat[offsets[boundary + 1] - 1] = vertex_point[boundary]
    keep = (counts >= 3) & (rings.valence > 0)
    first_face = np.zeros(mesh.n_vertices, np.int64)  # a vertex polygon takes the first face around it
    used = rings.valence > 0
    first_face[used] = rings.face[rings.offsets[:-1][used]]
    vertex_faces = (flat[np.repeat(keep, counts)], counts[keep], first_face[keep])

    vertex: dict[str, NDArray[Any]] = {}
    for name, values in mesh.vertex_attributes.items():
        a, b = values[ends[0]], values[ends[1]]
        moved = (a + tau * (b - a)).astype(values.dtype) if values.dtype.kind == "f" else a
        vertex[name] = np.concatenate([moved, values[boundary]])
    face_corners, ring_corners = _corner_values(mesh, he, rings, tau, rectify, position, offsets, boundary,
                                                counts, keep)
    return build_mesh(vertices, [(face_flat, face_degrees, np.arange(mesh.n_faces), face_corners),
                                 (*vertex_faces, ring_corners)],
                      vertex_attributes=vertex, face_attributes=dict(mesh.face_attributes))


def _corner_values(mesh: Mesh, he: HalfEdges, rings: Rings, tau: float, rectify: bool, position: NDArray[np.int64], offsets: NDArray[np.int64],
                   boundary: NDArray[np.intp], counts: NDArray[np.int64],
                   keep: NDArray[np.bool_]) -> tuple[dict[str, NDArray[Any]], dict[str, NDArray[Any]]]:
    """Float corner attributes (UVs) of the old faces' and the vertex polygons' corners, each
    interpolated inside one old face: the point of half-edge h takes τ of the way along h in the
    face left of h (its twin's face for a boundary half-edge)."""
    corner_of = corner_of_halfedge(he, mesh.n_corners)
    nxt = mesh.corner_next.astype(np.int64)
    own, twin = corner_of[rings.halfedge], corner_of[rings.halfedge ^ 1]
    inside = own >= 0
    start, toward = np.where(inside, own, nxt[twin]), np.where(inside, nxt[own], twin)
    c = np.arange(mesh.n_corners)
    faces: dict[str, NDArray[Any]] = {}
    rings_out: dict[str, NDArray[Any]] = {}
    for name, values in mesh.corner_attributes.items():
        if values.dtype.kind != "f":
            continue

        def along(a: NDArray[np.integer[Any]], b: NDArray[np.integer[Any]],
                  values: NDArray[Any] = values) -> NDArray[Any]:
            moved: NDArray[Any] = (values[a] + tau * (values[b] - values[a])).astype(values.dtype)
            return moved

        faces[name] = along(c, nxt) if rectify else \
            np.stack([along(c, nxt), along(nxt, c)], axis=1).reshape(-1, *values.shape[1:])
        flat = np.zeros((int(counts.sum()), *values.shape[1:]), values.dtype)
        flat[position] = along(start, toward)
        flat[offsets[boundary + 1] - 1] = values[corner_of[rings.halfedge[rings.offsets[boundary]]]]
        rings_out[name] = flat[np.repeat(keep, counts)]
    return faces, rings_out
