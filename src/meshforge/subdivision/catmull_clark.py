"""Catmull-Clark subdivision (Catmull & Clark 1978): any polygons in, quads out; creases; limit positions."""

from __future__ import annotations

import numpy as np

from .._deprecate import renamed_keyword
from ..mesh import Mesh
from ._creases import Corners, Creases, Sharpness
from ._driver import CreasedLevels, check_levels, run_levels, Subdivided
from ._stencil import Stencil, Step
from ._topology import Topology, split_polygons
from ..errors import ParameterError

__all__ = ["catmull_clark", "catmull_clark_limit"]


@renamed_keyword("crease_angle", "feature_angle")
def catmull_clark(mesh: Mesh, *, levels: int = 1, creases: Creases | None = None, feature_angle: float | None = None, corners: Corners | None = None,
                  boundary: str = "crease", return_matrix: bool = False) -> Subdivided:
    """Catmull-Clark subdivision: each n-gon becomes n quads; the limit is a C² bicubic B-spline
    surface away from extraordinary vertices.

    * face point: the centroid of the face;
    * edge point: ``(a + b + f0 + f1) / 4`` (endpoints and the two new face points);
    * vertex point of valence n: ``v' = (Q + 2R + (n - 3) v) / n`` with ``Q`` the average of the
      new face points and ``R`` the average of the **old edge midpoints** — i.e.
      ``((n - 2)/n) v + (1/n²) Σ v_j + (1/n²) Σ f_j``.  (Averaging the new edge *points* instead,
      a variant often quoted, is a different scheme that does not reproduce B-splines.)

    On a regular quad grid this is the uniform bicubic B-spline refinement: vertex mask
    ``(1 6 1)⊗(1 6 1)/64``, edge mask ``(1 6 1)⊗(1 1)/16``.  Boundary edges and sharp creases use
    the cubic B-spline curve rules (edge midpoint; vertex ``1/8, 3/4, 1/8``); corners stay;
    semi-sharp creases as in :func:`~meshforge.subdivision.loop`.

    E. Catmull, J. Clark, *Recursively generated B-spline surfaces on arbitrary topological
    meshes*, Computer-Aided Design 10(6):350–355, 1978; DeRose, Kass, Truong, SIGGRAPH 1998
    (semi-sharp creases).

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh, every edge in at most two faces.
    levels : int, default 1
        Number of steps; after the first every face is a quad (an n-gon gives n quads).
    creases, feature_angle, corners, boundary, return_matrix
        As in :func:`~meshforge.subdivision.loop`.

    Returns
    -------
    Mesh (quads), or (Mesh, scipy.sparse.csr_array)
        Vertices: old vertices (moved), then one per edge (``V + e``), then one per face
        (``V + E + f``).
    """
    levels = check_levels(levels)
    topo = Topology.from_mesh(mesh)
    sharp = Sharpness.from_arguments(mesh, topo, creases=creases, feature_angle=feature_angle, corners=corners,
                                     boundary=boundary)
    return run_levels(mesh, levels, _levels(sharp).make, return_matrix=return_matrix, topology=topo)


@renamed_keyword("crease_angle", "feature_angle")
def catmull_clark_limit(mesh: Mesh, *, levels: int | None = None, creases: Creases | None = None, feature_angle: float | None = None,
                        corners: Corners | None = None, boundary: str = "crease", return_matrix: bool = False) -> Subdivided:
    """Positions on the Catmull-Clark limit surface: ``levels`` steps, then the limit masks.

    Interior vertex of valence n on a quad mesh: ``(n² v + 4 Σ e_j + Σ d_j) / (n (n + 5))`` with
    ``e_j`` the edge neighbours and ``d_j`` the diagonal corners of the incident quads (regular:
    ``16/36, 4/36, 1/36``, the bicubic B-spline at the knot); boundary and crease vertices:
    ``1/6, 2/3, 1/6``; corners stay.  The mask needs an all-quad mesh: ``levels=None`` means 0
    for quad meshes and 1 otherwise.  Semi-sharp creases must have decayed (see
    :func:`~meshforge.subdivision.loop_limit`).
    """
    if levels is None:
        levels = 0 if mesh.is_quad_mesh or mesh.n_faces == 0 else 1
    levels = check_levels(levels)
    if levels == 0 and mesh.n_faces and not mesh.is_quad_mesh:
        raise ParameterError("the Catmull-Clark limit mask needs an all-quad mesh: pass levels >= 1")
    topo = Topology.from_mesh(mesh)
    sharp = Sharpness.from_arguments(mesh, topo, creases=creases, feature_angle=feature_angle, corners=corners,
                                     boundary=boundary)
    levels_of = _levels(sharp)

    def finish(topo: Topology) -> Stencil:
        levels_of.sharp.check_limit(levels)
        return limit_stencil(topo, levels_of.sharp)

    return run_levels(mesh, levels, levels_of.make, return_matrix=return_matrix, topology=topo, finish=finish)


def _levels(sharp: Sharpness) -> CreasedLevels:
    return CreasedLevels(sharp, catmull_clark_step, split_polygons, lambda topo: topo.n_corners)


def face_point_stencil(topo: Topology) -> Stencil:
    """(F, V) face centroids."""
    F = topo.n_faces
    if topo.degree is not None:
        return Stencil(F, topo.n_vertices).dense(np.arange(F), topo.corner_vertex.reshape(F, topo.degree),
                                                 1.0 / topo.degree)
    deg = topo.face_degrees.astype(float)
    return Stencil(F, topo.n_vertices).scattered(topo.corner_face, topo.corner_vertex, 1.0 / deg[topo.corner_face])


def catmull_clark_step(topo: Topology, sharp: Sharpness) -> Step:
    """One step: ``new = T @ [old vertices; face points]``; rows: vertices, edge points, face points."""
    V, E, F = topo.n_vertices, topo.n_edges, topo.n_faces
    cf = topo.corner_face
    main = Stencil(V + E + F, V + F)

    k1, k2 = topo.edge_corners[:, 0], topo.edge_corners[:, 1]
    f0 = cf[k1]
    f1 = np.where(k2 >= 0, cf[np.maximum(k2, 0)], f0)
    t = sharp.edge_crease_weight()
    w_ab = 0.25 + 0.25 * t
    w_f = 0.25 * (1.0 - t)
    main.dense(V + np.arange(E), [topo.edges[:, 0], topo.edges[:, 1], V + f0, V + f1], [w_ab, w_ab, w_f, w_f])

    n = topo.valence.astype(float)
    has = n > 0
    safe = np.where(has, n, 1.0)
    inv_n2 = np.where(has, 1.0 / safe**2, 0.0)
    diag, nbr, smooth_share = sharp.vertex_masks(topo, np.where(has, (safe - 2.0) / safe, 1.0), inv_n2)
    rows, cols, _ = topo.edge_ends
    main.dense(np.arange(V), np.arange(V), diag)
    main.scattered(rows, cols, nbr)
    cv = topo.corner_vertex
    main.scattered(cv, V + cf, (smooth_share * inv_n2)[cv])

    main.dense(V + E + np.arange(F), V + np.arange(F), 1.0)
    return Step(main, pre=face_point_stencil(topo))


def limit_stencil(topo: Topology, sharp: Sharpness) -> Stencil:
    """Limit masks at the vertices of an all-quad ``topo``."""
    if topo.n_faces and topo.degree != 4:
        raise ParameterError("the Catmull-Clark limit mask needs an all-quad mesh")
    V = topo.n_vertices
    n = topo.valence.astype(float)
    has = n > 0
    safe = np.where(has, n, 1.0)
    scale = np.where(has, 1.0 / (safe * (safe + 5.0)), 0.0)
    diag, nbr, smooth_share = sharp.vertex_masks(topo, np.where(has, safe * safe * scale, 1.0), 4.0 * scale,
                                                 crease_diag=2.0 / 3.0, crease_nbr=1.0 / 6.0, limit=True)
    rows, cols, _ = topo.edge_ends
    stencil = Stencil(V, V).dense(np.arange(V), np.arange(V), diag).scattered(rows, cols, nbr)
    cv = topo.corner_vertex
    diagonal = cv[topo.corner_next[topo.corner_next]]
    return stencil.scattered(cv, diagonal, (smooth_share * scale)[cv])
