"""√3 subdivision (Kobbelt 2000): face points, vertex relaxation, edge flips; ternary boundary steps."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..mesh import Mesh
from ._driver import Level, check_levels, require_triangles, run_levels, Subdivided
from ._stencil import Stencil, Step
from ._topology import INDEX, Topology

__all__ = ["sqrt3", "sqrt3_alpha"]


def sqrt3(mesh: Mesh, *, levels: int = 1, return_matrix: bool = False) -> Subdivided:
    """√3 subdivision: the face count triples per step, every second step refines the boundary.

    Each step inserts the centroid ``(a + b + c)/3`` of every triangle, moves every old vertex
    to ``(1 - a_n) v + (a_n/n) Σ v_j`` with ``a_n = (4 - 2 cos(2π/n)) / 9`` and flips every old
    interior edge, so that the new edges join face points.  Two steps refine each old edge
    into three (a ternary scheme); the limit surface is C² away from extraordinary vertices.

    Boundary (Kobbelt 2000, Sec. 4): in odd steps boundary edges are not flipped (the boundary
    triangle keeps its edge and joins it to its face point) and boundary vertices stay; in even
    steps every boundary triangle — it now has one boundary edge and its face point opposite
    — is not given a face point: its boundary edge is trisected and the triangle fanned from
    the opposite vertex, with the ternary cubic B-spline mask ``[1 4 10 16 19 16 10 4 1]/27``:
    old boundary vertex ``(4, 19, 4)/27``, new points ``(1, 16, 10)/27`` and ``(10, 16, 1)/27``.
    The boundary curve converges to the cubic B-spline of the boundary polygon.  Step parity
    counts from the start of each call: on open meshes ``sqrt3(m, levels=2)`` is not the same as
    calling ``sqrt3`` twice with ``levels=1``.  Boundary vertices with other than two boundary
    edges are kept as corners.

    L. Kobbelt, *√3-subdivision*, SIGGRAPH 2000, pp. 103–112.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh, manifold and consistently oriented.
    levels : int, default 1
    return_matrix : bool, default False
        Also return ``S`` (new vertices = ``S @ old``).

    Returns
    -------
    Mesh, or (Mesh, scipy.sparse.csr_array)
        Old vertices first, then the face points (one per face that got one), then — in even
        steps — two points per boundary edge.  Face attributes come from the parent face (each
        old face gives three new triangles); corner attributes take the old corner value at old
        vertices and the face's mean value at face points (across a flipped edge that is the
        neighbour face's mean: seams along old edges are not kept, as every old edge flips).
    """
    levels = check_levels(levels)
    require_triangles(mesh, "√3 subdivision", alternative="catmull_clark")
    step_number = [0]

    def make_level(topo: Topology) -> Level:
        step_number[0] += 1
        return _level(topo, even=step_number[0] % 2 == 0)

    return run_levels(mesh, levels, make_level, return_matrix=return_matrix)


def sqrt3_alpha(valence: ArrayLike) -> NDArray[np.float64]:
    """Kobbelt's relaxation weight ``a_n = (4 - 2 cos(2π/n)) / 9``."""
    n = np.maximum(np.asarray(valence, dtype=float), 1.0)
    alpha: NDArray[np.float64] = (4.0 - 2.0 * np.cos(2.0 * np.pi / n)) / 9.0
    return alpha


def _level(topo: Topology, *, even: bool) -> Level:
    V, F = topo.n_vertices, topo.n_faces
    cv, cf, nxt, prv = topo.corner_vertex, topo.corner_face, topo.corner_next, topo.corner_prev
    boundary = topo.boundary_edge
    face_on_boundary = np.zeros(F, dtype=bool)
    face_on_boundary[cf[boundary[topo.corner_edges]]] = True
    split = ~face_on_boundary if even else np.ones(F, dtype=bool)  # faces that get a face point
    point_of_face = np.full(F, -1, dtype=INDEX)
    point_of_face[split] = V + np.arange(int(split.sum()), dtype=INDEX)
    n_face_points = int(split.sum())
    be = np.flatnonzero(boundary)
    trisect = even and len(be) > 0
    n_new = V + n_face_points + (2 * len(be) if trisect else 0)

    # ---- geometry
    stencil = Stencil(n_new, V)
    n = topo.valence
    interior_v = ~topo.boundary_vertex
    alpha = np.where(interior_v & (n > 0), sqrt3_alpha(n), 0.0)
    rows, cols, _ = topo.edge_ends
    stencil.scattered(rows, cols, (alpha / np.maximum(n, 1))[rows])
    diag = 1.0 - alpha
    bn = topo.boundary_neighbours()
    if trisect:
        smooth_boundary = topo.boundary_vertex & (bn[:, 0] >= 0)
        diag[smooth_boundary] = 19.0 / 27.0
        sb = np.flatnonzero(smooth_boundary)
        stencil.dense(sb, bn[sb], (4.0 / 27.0, 4.0 / 27.0))
    stencil.dense(np.arange(V), np.arange(V), diag)
    split_faces = np.flatnonzero(split)
    stencil.dense(point_of_face[split_faces], cv.reshape(F, 3)[split_faces], 1.0 / 3.0)
    if trisect:
        p, q = topo.edges[be, 0], topo.edges[be, 1]
        pp, qq = _other_neighbour(bn, p, q), _other_neighbour(bn, q, p)
        first = V + n_face_points + 2 * np.arange(len(be), dtype=INDEX)  # near p, then near q
        for rows_, (x, y, z) in ((first, (pp, p, q)), (first + 1, (qq, q, p))):
            has = x >= 0
            w = np.where(has[:, None], (1.0 / 27.0, 16.0 / 27.0, 10.0 / 27.0), (0.0, 2.0 / 3.0, 1.0 / 3.0))
            stencil.dense(rows_, np.stack([np.where(has, x, y), y, z], axis=1), w)

    # ---- connectivity: flipped edges give two triangles, an edge with a face point on one
    # side only gives that side's triangle (x, y, point), unsplit boundary faces are fanned
    k1, k2 = topo.edge_corners[:, 0], topo.edge_corners[:, 1]
    f1 = cf[k1]
    f2 = np.where(k2 >= 0, cf[np.maximum(k2, 0)], 0)
    flip = (k2 >= 0) & split[f1] & split[f2]
    tri, parent, src = [], [], []  # triangles, parent faces, source of each corner's attributes

    e = np.flatnonzero(flip)
    a, b = cv[k1[e]], cv[nxt[k1[e]]]
    pf, pg = point_of_face[f1[e]], point_of_face[f2[e]]
    tri += [np.stack([a, pg, pf], axis=1), np.stack([pg, b, pf], axis=1)]
    parent += [f1[e], f2[e]]
    src += [np.stack([k1[e], -1 - f2[e], -1 - f1[e]], axis=1), np.stack([-1 - f2[e], k2[e], -1 - f1[e]], axis=1)]

    c = np.flatnonzero(split[cf] & ~flip[topo.corner_edges])
    tri.append(np.stack([cv[c], cv[nxt[c]], point_of_face[cf[c]]], axis=1))
    parent.append(cf[c])
    src.append(np.stack([c, nxt[c], -1 - cf[c]], axis=1))

    if trisect:
        kb = k1[be]
        x, y = cv[kb], cv[nxt[kb]]
        apex = cv[prv[kb]]
        forward = topo.edges[be, 0] == x
        near_x = np.where(forward, first, first + 1)
        near_y = np.where(forward, first + 1, first)
        tri += [np.stack([x, near_x, apex], axis=1), np.stack([near_x, near_y, apex], axis=1),
                np.stack([near_y, y, apex], axis=1)]
        parent += [cf[kb]] * 3
        mid = -1 - cf[kb]  # trisection points take the face mean (corner attributes)
        src += [np.stack([kb, mid, prv[kb]], axis=1), np.stack([mid, mid, prv[kb]], axis=1),
                np.stack([mid, nxt[kb], prv[kb]], axis=1)]

    faces = np.concatenate(tri).astype(INDEX)
    child = Topology.from_faces(n_new, faces.ravel(), np.arange(0, faces.size + 1, 3, dtype=INDEX))
    parents = np.concatenate(parent)
    sources = np.concatenate(src).ravel()

    def corner_stencil() -> Stencil:
        return _corner_stencil(topo, sources)

    return Level(Step(stencil), child, lambda: parents, corner_stencil)


def _other_neighbour(bn: np.ndarray, v: np.ndarray, not_this: np.ndarray) -> np.ndarray:
    """The boundary neighbour of ``v`` other than ``not_this`` (-1 at corners)."""
    other: np.ndarray = np.where(bn[v, 0] == not_this, bn[v, 1], bn[v, 0])
    return other


def _corner_stencil(topo: Topology, sources: np.ndarray) -> Stencil:
    """Child corner values: an old corner (``source >= 0``) or the mean of face ``-1 - source``."""
    n = len(sources)
    stencil = Stencil(n, topo.n_corners)
    own = np.flatnonzero(sources >= 0)
    stencil.dense(own, sources[own], 1.0)
    mean = np.flatnonzero(sources < 0)
    face = -1 - sources[mean]
    stencil.dense(mean, topo.face_offsets[face][:, None] + np.arange(3), 1.0 / 3.0)
    return stencil
