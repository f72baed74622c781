"""Modified butterfly subdivision (Dyn, Levin & Gregory 1990; Zorin, Schröder & Sweldens 1996)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..mesh import Mesh
from ._driver import Level, check_levels, require_triangles, run_levels, Subdivided
from ._stencil import Stencil, Step
from ._topology import INDEX, Topology, split_triangles
from .curves import four_point_weights

__all__ = ["butterfly", "butterfly_weights"]


def butterfly(mesh: Mesh, *, levels: int = 1, tension: float = 1.0 / 16.0, return_matrix: bool = False) -> Subdivided:
    """Modified butterfly subdivision: interpolating (old vertices never move), 1-to-4 triangles.

    * regular edge (both ends interior, valence 6): the 8-point butterfly ``1/2`` on the ends,
      ``2w`` on the two wings, ``-w`` on the four tails (``w = 1/16``: ``1/2, 1/8, -1/16``);
    * one end interior with valence K ≠ 6 (Zorin et al. 1996): ``3/4`` on it and ``s_j`` on its
      ring, ``j = 0`` at the other end — K ≥ 5: ``s_j = (1/4 + cos(2πj/K) + 1/2 cos(4πj/K)) / K``;
      K = 3: ``5/12, -1/12, -1/12``; K = 4: ``3/8, 0, -1/8, 0``; both ends extraordinary: the
      average of the two;
    * boundary edge: the 4-point curve rule ``(-w, 1/2 + w, 1/2 + w, -w)`` along the boundary
      (``(-1, 9, 9, -1)/16``), with quadratic end conditions at boundary corners.

    Interior edges next to the boundary (no full ring at a boundary end) fall back to the
    8-point rule, as OpenMesh does; a tail that would lie across a boundary edge ``(x, y)`` of
    the wing triangle ``(x, y, o)`` is the reflected ghost ``x + y - o``, which keeps linear
    precision.  On a regular grid the scheme reproduces cubic polynomials.

    N. Dyn, D. Levin, J. Gregory, *A butterfly subdivision scheme for surface interpolation
    with tension control*, ACM TOG 9(2):160–169, 1990; D. Zorin, P. Schröder, W. Sweldens,
    *Interpolating subdivision for meshes with arbitrary topology*, SIGGRAPH 1996, pp. 189–192.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh, manifold and consistently oriented.
    levels : int, default 1
    tension : float, default 1/16
        The butterfly's ``w`` (regular and boundary rules; Zorin's extraordinary rules are fixed).
    return_matrix : bool, default False
        Also return ``S``; its first V rows are the identity.
    """
    levels = check_levels(levels)
    require_triangles(mesh, "butterfly subdivision")

    def make_level(topo: Topology) -> Level:
        child, parent, corners = split_triangles(topo)
        return Level(butterfly_step(topo, float(tension)), child, parent, corners)

    return run_levels(mesh, levels, make_level, return_matrix=return_matrix)


def butterfly_weights(K: int) -> np.ndarray:
    """Zorin's ring weights ``s_0 … s_{K-1}`` around an extraordinary vertex of valence K."""
    if K == 3:
        return np.array([5.0, -1.0, -1.0]) / 12.0  # type: ignore[no-any-return]  # numpy: array / float is Any
    if K == 4:
        return np.array([3.0, 0.0, -1.0, 0.0]) / 8.0  # type: ignore[no-any-return]  # as above
    j = np.arange(K)
    return (0.25 + np.cos(2.0 * np.pi * j / K) + 0.5 * np.cos(4.0 * np.pi * j / K)) / K


def butterfly_step(topo: Topology, w: float) -> Step:
    V, E = topo.n_vertices, topo.n_edges
    cv, nxt, prv, other = topo.corner_vertex, topo.corner_next, topo.corner_prev, topo.corner_other
    stencil = Stencil(V + E, V).dense(np.arange(V), np.arange(V), 1.0)
    k1, k2 = topo.edge_corners[:, 0], topo.edge_corners[:, 1]
    a, b = cv[k1], cv[nxt[k1]]
    interior_vertex = ~topo.boundary_vertex
    extraordinary = interior_vertex & (topo.valence != 6)
    inner = k2 >= 0
    ex_a, ex_b = extraordinary[a] & inner, extraordinary[b] & inner

    # regular 8-point stencil (also the fallback next to the boundary)
    e8 = np.flatnonzero(inner & ~ex_a & ~ex_b)
    if len(e8):
        c1, c2 = k1[e8], k2[e8]
        cols = [cv[c1], cv[nxt[c1]], cv[prv[c1]], cv[prv[c2]]]
        weights = [np.full(len(e8), 0.5), np.full(len(e8), 0.5), np.full(len(e8), 2 * w), np.full(len(e8), 2 * w)]
        ghost_rows, ghost_cols, ghost_w = [], [], []
        # tails: across the two other edges of each wing triangle (the corner whose outgoing
        # edge it is); the tail is the vertex opposite that edge in the neighbouring face
        for corner in (nxt[c1], prv[c1], nxt[c2], prv[c2]):
            across = other[corner]
            has = across >= 0
            x, y, o = cv[corner], cv[nxt[corner]], cv[prv[corner]]
            cols.append(np.where(has, cv[prv[np.maximum(across, 0)]], x))
            weights.append(np.full(len(e8), -w))
            miss = np.flatnonzero(~has)  # ghost x + y - o: x is already in place, add y and -o
            ghost_rows += [V + e8[miss], V + e8[miss]]
            ghost_cols += [y[miss], o[miss]]
            ghost_w += [np.full(len(miss), -w), np.full(len(miss), w)]
        stencil.dense(V + e8, np.stack(cols, axis=1), np.stack(weights, axis=1))
        stencil.scattered(np.concatenate(ghost_rows), np.concatenate(ghost_cols), np.concatenate(ghost_w))

    # extraordinary ends: Zorin's ring stencils (averaged when both ends are extraordinary)
    _ring_stencils(topo, stencil, ex_a, ex_b, k1, k2)

    # boundary edges: the 4-point rule along the boundary polygon
    be = np.flatnonzero(~inner)
    if len(be):
        bn = topo.boundary_neighbours()
        p, q = a[be], b[be]
        before = np.where(bn[p, 0] == q, bn[p, 1], bn[p, 0])
        after = np.where(bn[q, 0] == p, bn[q, 1], bn[q, 0])
        has_before, has_after = (bn[p, 0] >= 0), (bn[q, 0] >= 0)
        boundary_cols = np.stack([np.where(has_before, before, p), p, q, np.where(has_after, after, q)], axis=1)
        stencil.dense(V + be, boundary_cols, four_point_weights(has_before, has_after, w))
    return Step(stencil)


def _ring_stencils(topo: Topology, stencil: Stencil, ex_a: NDArray[np.bool_], ex_b: NDArray[np.bool_], k1: np.ndarray,
                   k2: np.ndarray) -> None:
    if not (ex_a.any() or ex_b.any()):
        return
    V = topo.n_vertices
    cv = topo.corner_vertex
    order, offsets, _ = topo.fans
    rank = np.empty(topo.n_corners, dtype=INDEX)
    count = np.diff(offsets)
    rank[order] = np.arange(topo.n_corners, dtype=INDEX) - np.repeat(offsets[:-1], count)
    # (edge, corner at the extraordinary end whose outgoing edge is this edge, share)
    at_a = np.flatnonzero(ex_a)
    at_b = np.flatnonzero(ex_b)
    edges = np.concatenate([at_a, at_b])
    start = np.concatenate([k1[at_a], k2[at_b]])  # k2 runs b -> a, so it sits at b
    share = np.where(ex_a[edges] & ex_b[edges], 0.5, 1.0)
    centre = cv[start]
    K = count[centre]
    stencil.dense(V + edges, centre, 0.75 * share)
    rep = np.repeat(np.arange(len(edges)), K)
    local = np.arange(len(rep)) - np.repeat(np.cumsum(K) - K, K)
    ring_corner = order[offsets[centre[rep]] + local]
    j = (local - rank[start[rep]]) % K[rep]
    weights = np.zeros(len(rep))
    for k in np.unique(K):
        sel = K[rep] == k
        weights[sel] = butterfly_weights(int(k))[j[sel]]
    stencil.scattered(V + edges[rep], cv[topo.corner_next[ring_corner]], weights * share[rep])
