"""Doo-Sabin subdivision (Doo & Sabin 1978): the dual scheme — faces from faces, edges and vertices."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..mesh import Mesh
from ._driver import Level, check_levels, run_levels, Subdivided
from ._stencil import Stencil, Step
from ._topology import INDEX, Topology, face_mean_entries

__all__ = ["doo_sabin", "doo_sabin_weights"]


def doo_sabin(mesh: Mesh, *, levels: int = 1, return_matrix: bool = False) -> Subdivided:
    """Doo-Sabin subdivision: one new vertex per face corner; the limit is C¹ (biquadratic
    B-spline on regular quad regions).

    The new vertex of corner i of an n-gon with vertices ``v_j`` is ``Σ_j α_ij v_j`` with

        α_ii = 1/4 + 5/(4n),    α_ij = (3 + 2 cos(2π (i - j)/n)) / (4n)   (j ≠ i),

    i.e. ``9/16, 3/16, 1/16, 3/16`` for quads.  (The "midpoint of the centroid and the
    vertex" rule, sometimes quoted for it, gives ``5/8, 1/8, 1/8, 1/8``; that is not Doo-Sabin.)  New faces: an *F-face* inside
    every old face (same degree), a quad *E-face* across every interior edge, and a *V-face*
    around every interior vertex (degree = valence; none below 3).  Isolated vertices vanish:
    the new vertices are the old corners.

    Boundary (documented choice; the 1978 paper has no boundary rule): the corners next to a
    boundary edge move by Chaikin's rule instead — ``3/4`` on the corner's vertex, ``1/4`` on the
    other end of the boundary edge — and a boundary vertex with k ≥ 3 faces gets an open V-face
    through its k corners, so the new boundary polygon is exactly Chaikin's corner cutting of
    the old one and converges to its quadratic B-spline.  A corner whose two face edges both lie
    on the boundary (a vertex with a single face) stays at its vertex.

    D. Doo, M. Sabin, *Behaviour of recursive division surfaces near extraordinary points*,
    Computer-Aided Design 10(6):356–360, 1978.

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh, manifold and consistently oriented (the V-faces walk around vertices).
    levels : int, default 1
    return_matrix : bool, default False
        Also return ``S`` (new vertices = ``S @ old``; one row per old corner at each level).

    Returns
    -------
    Mesh, or (Mesh, scipy.sparse.csr_array)
        Vertex ``c`` of the result belongs to corner ``c`` of the input.  F-faces come first (in
        input face order), then E-faces (edge order), then V-faces (vertex order).  Face
        attributes are copied from the face of each new face's first corner; corner attributes
        are carried with the same weights inside each face (E- and V-faces then cross seams).
    """
    levels = check_levels(levels)
    return run_levels(mesh, levels, _make_level, return_matrix=return_matrix)


def doo_sabin_weights(n: int) -> np.ndarray:
    """(n,) weights ``α_0 … α_{n-1}`` of one corner of an n-gon (``α_0`` on its own vertex)."""
    i = np.arange(n)
    w = (3.0 + 2.0 * np.cos(2.0 * np.pi * i / n)) / (4.0 * n)
    w[0] = 0.25 + 5.0 / (4.0 * n)
    return w


def _make_level(topo: Topology) -> Level:
    order, offsets, _ = topo.fans
    C, V = topo.n_corners, topo.n_vertices
    cv, cf, nxt = topo.corner_vertex, topo.corner_face, topo.corner_next

    rows, cols, weights = _corner_weights(topo)
    step = Step(Stencil(C, V).scattered(rows, cv[cols], weights))

    # faces: F-faces (the corners of each old face), E-faces, V-faces (k >= 3 corners)
    k1, k2 = topo.edge_corners[:, 0], topo.edge_corners[:, 1]
    interior = np.flatnonzero(k2 >= 0)
    a, b = k1[interior], k2[interior]
    e_faces = np.stack([nxt[a], a, nxt[b], b], axis=1).ravel()
    count = np.diff(offsets)
    v_face = count >= 3
    v_corners = order[np.repeat(v_face, count)]
    v_counts = count[v_face]

    corner_vertex = np.concatenate([np.arange(C, dtype=INDEX), e_faces.astype(INDEX), v_corners.astype(INDEX)])
    degrees = np.concatenate([topo.face_degrees, np.full(len(interior), 4), v_counts])
    face_offsets = np.zeros(len(degrees) + 1, dtype=INDEX)
    np.cumsum(degrees, out=face_offsets[1:])
    child = Topology.from_faces(C, corner_vertex, face_offsets)

    def face_parent() -> NDArray[np.int32]:
        first = v_corners[np.cumsum(v_counts) - v_counts]
        return np.concatenate([np.arange(topo.n_faces), cf[a], cf[first]]).astype(INDEX)

    def corner_stencil() -> Stencil:
        # a child corner sits on a new vertex = an old corner: it takes that corner's value,
        # smoothed inside the old face with the same weights as the position
        picked = Stencil(C, C).scattered(rows, cols, weights).matrix()[corner_vertex].tocoo()
        return Stencil(len(corner_vertex), C).scattered(picked.row, picked.col, picked.data)

    return Level(step, child, face_parent, corner_stencil)


def _corner_weights(topo: Topology) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(new corner, old corner, weight) triplets: Doo-Sabin inside, Chaikin at the boundary."""
    cf, nxt, prv = topo.corner_face, topo.corner_next, topo.corner_prev
    rows, cols = face_mean_entries(topo)
    deg = topo.face_degrees[cf[rows]]
    shift = rows - cols  # i - j: both corners of the same face
    weights = (3.0 + 2.0 * np.cos(2.0 * np.pi * shift / deg)) / (4.0 * deg)
    own = shift == 0
    weights[own] = 0.25 + 5.0 / (4.0 * deg[own])

    boundary = topo.boundary_edge
    out_b = boundary[topo.corner_edges]      # outgoing edge of the corner on the boundary
    in_b = boundary[topo.corner_edges[prv]]  # incoming edge on the boundary
    keep = ~(out_b | in_b)[rows]
    only_out = np.flatnonzero(out_b & ~in_b)
    only_in = np.flatnonzero(in_b & ~out_b)
    both = np.flatnonzero(out_b & in_b)
    rows = np.concatenate([rows[keep], only_out, only_out, only_in, only_in, both])
    cols = np.concatenate([cols[keep], only_out, nxt[only_out], only_in, prv[only_in], both])
    weights = np.concatenate([weights[keep], np.full(len(only_out), 0.75), np.full(len(only_out), 0.25),
                              np.full(len(only_in), 0.75), np.full(len(only_in), 0.25), np.ones(len(both))])
    return rows, cols, weights
