"""Linear refinements: midpoint 1-to-4, tri → quad (a Catmull-Clark split), quad → tri."""

from __future__ import annotations

import numpy as np

from ..mesh import Mesh
from ._driver import Level, check_levels, run_levels, Subdivided
from ._stencil import Stencil, Step
from ._topology import INDEX, Topology, split_polygons, split_triangles
from .catmull_clark import face_point_stencil
from ..errors import ParameterError

__all__ = ["midpoint", "tri_to_quad", "quad_to_tri"]


def midpoint(mesh: Mesh, *, levels: int = 1, return_matrix: bool = False) -> Subdivided:
    """Linear subdivision: old vertices stay, new vertices at edge midpoints (and face centroids).

    Triangle meshes split 1-to-4 (Loop's topology, all weights ½); any other mesh gets the
    Catmull-Clark split with linear weights (n quads per n-gon, see :func:`tri_to_quad`).  The
    surface does not change shape: planes and every polyhedron are reproduced exactly.

    Returns the new mesh, or ``(mesh, S)`` with ``return_matrix``.
    """
    levels = check_levels(levels)
    return run_levels(mesh, levels, _midpoint_level, return_matrix=return_matrix)


def tri_to_quad(mesh: Mesh, *, return_matrix: bool = False) -> Subdivided:
    """One Catmull-Clark split without smoothing: each n-gon becomes n quads.

    New vertices are the edge midpoints (``V + e``) and face centroids (``V + E + f``); old
    vertices stay.  Triangles give three quads each, so a triangle mesh becomes a quad mesh.
    """
    return run_levels(mesh, 1, _polygon_level, return_matrix=return_matrix)


def quad_to_tri(mesh: Mesh, *, method: str = "diagonal", return_matrix: bool = False) -> Subdivided:
    """Split quads (and larger polygons) into triangles.

    ``method="diagonal"``: each quad is cut along its shorter diagonal (2 triangles), larger
    polygons are fanned (:meth:`Mesh.triangulate`); no vertex is added.  ``method="center"``:
    each non-triangle face gets its centroid as a new vertex (``V + k`` for the k-th such face)
    and n triangles around it — symmetric, no diagonal to choose.  Triangles are kept.
    Face attributes are copied to the pieces, corner attributes follow their corners (the
    centre gets the face mean).
    """
    if method == "diagonal":
        result = mesh.triangulate()
        if return_matrix:
            import scipy.sparse as sp

            return result, sp.identity(mesh.n_vertices, format="csr")
        return result
    if method != "center":
        raise ParameterError(f"method must be 'diagonal' or 'center', got {method!r}")
    return run_levels(mesh, 1, _center_level, return_matrix=return_matrix)


# ---------------------------------------------------------------------- levels
def _midpoint_level(topo: Topology) -> Level:
    if topo.degree == 3:
        child, parent, corners = split_triangles(topo)
        V, E = topo.n_vertices, topo.n_edges
        stencil = Stencil(V + E, V).dense(np.arange(V), np.arange(V), 1.0)
        stencil.dense(V + np.arange(E), topo.edges, (0.5, 0.5))
        return Level(Step(stencil), child, parent, corners)
    return _polygon_level(topo)


def _polygon_level(topo: Topology) -> Level:
    child, parent, corners = split_polygons(topo)
    V, E, F = topo.n_vertices, topo.n_edges, topo.n_faces
    main = Stencil(V + E + F, V + F).dense(np.arange(V), np.arange(V), 1.0)
    main.dense(V + np.arange(E), topo.edges, (0.5, 0.5))
    main.dense(V + E + np.arange(F), V + np.arange(F), 1.0)
    return Level(Step(main, pre=face_point_stencil(topo)), child, parent, corners)


def _center_level(topo: Topology) -> Level:
    V, F = topo.n_vertices, topo.n_faces
    cv, cf, nxt = topo.corner_vertex, topo.corner_face, topo.corner_next
    big = topo.face_degrees > 3
    centre = np.full(F, -1, dtype=INDEX)
    centre[big] = V + np.arange(int(big.sum()), dtype=INDEX)
    n_new = V + int(big.sum())

    faces_pre = face_point_stencil(topo)
    main = Stencil(n_new, V + F).dense(np.arange(V), np.arange(V), 1.0)
    main.dense(centre[big], V + np.flatnonzero(big), 1.0)

    tri_faces = np.flatnonzero(~big)
    tri_corners = (topo.face_offsets[tri_faces][:, None] + np.arange(3)).ravel()
    fan = np.flatnonzero(big[cf])  # corners of split faces: triangle (c, next c, centre)
    faces = np.concatenate([cv[tri_corners].reshape(-1, 3),
                            np.stack([cv[fan], cv[nxt[fan]], centre[cf[fan]]], axis=1)]).astype(INDEX)
    child = Topology.from_faces(n_new, faces.ravel(), np.arange(0, faces.size + 1, 3, dtype=INDEX))
    parent = np.concatenate([tri_faces, cf[fan]])

    def corner_stencil() -> Stencil:
        n_tri = len(tri_corners) // 3
        stencil = Stencil(faces.size, topo.n_corners)
        stencil.dense(np.arange(3 * n_tri), tri_corners, 1.0)
        base = 3 * n_tri + 3 * np.arange(len(fan))
        stencil.dense(base, fan, 1.0)
        stencil.dense(base + 1, nxt[fan], 1.0)
        deg = topo.face_degrees[cf[fan]]
        rows = np.repeat(base + 2, deg)
        local = np.arange(len(rows)) - np.repeat(np.cumsum(deg) - deg, deg)
        cols = np.repeat(topo.face_offsets[cf[fan]], deg) + local
        return stencil.scattered(rows, cols, 1.0 / np.repeat(deg, deg))

    return Level(Step(main, pre=faces_pre), child, lambda: parent, corner_stencil)

