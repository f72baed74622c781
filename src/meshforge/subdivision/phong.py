"""Phong tessellation (Boubekeur & Alexa 2008): curved triangles from vertex normals."""

from __future__ import annotations

from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._deprecate import renamed_keyword
from ..geometry.normals import WEIGHTS, vertex_normals
from ..mesh import Mesh
from ._driver import VertexData, check_levels, float_attributes, require_triangles
from ._stencil import Stencil
from ._topology import INDEX, Topology
from ..errors import ParameterError, check_real

__all__ = ["phong"]


@renamed_keyword("alpha", "shape_factor")
def phong(mesh: Mesh, *, levels: int = 1, shape_factor: float = 0.75, normals: str | ArrayLike | None = None,
          segments: int | None = None) -> Mesh:
    """Phong tessellation: each triangle becomes a quadratic patch through its corners.

    A point with barycentric coordinates ``(u, v, w)`` of triangle ``(p_i, p_j, p_k)`` is first
    placed linearly, ``p = u p_i + v p_j + w p_k``, then projected onto the three tangent
    planes ``π_i(p) = p - ((p - p_i)·n_i) n_i``, and the projections are blended:

        p* = (1 - α) p + α (u π_i(p) + v π_j(p) + w π_k(p)).

    ``α = 3/4`` is the paper's recommended shape factor (0 gives the flat triangle).  Points on
    an edge depend only on that edge's two vertices and normals, so the result is watertight;
    the old vertices stay (the scheme interpolates).  Unlike Loop or Catmull-Clark it does not
    shrink the mesh.

    T. Boubekeur, M. Alexa, *Phong Tessellation*, ACM TOG 27(5) (SIGGRAPH Asia 2008), 141.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.
    levels : int, default 1
        Tessellation level: every edge is cut into ``2**levels`` segments (faces × 4 per level,
        like the other schemes; the patch is evaluated once from the input, not recursively).
    shape_factor : float, default 0.75
        The shape factor α (``alpha`` is its deprecated name).
    normals : None, a weighting name or (V, 3) array
        Vertex normals.  ``None`` uses the vertex attribute ``"normal"`` when the mesh has one,
        else angle-weighted face normals; a name of
        :data:`meshforge.geometry.normals.WEIGHTS` (``"angle"``, ``"area"``, ``"max"`` …)
        forces :func:`~meshforge.geometry.normals.vertex_normals` with those weights.
    segments : int, optional
        Any number of segments per edge instead of ``2**levels``.

    Returns
    -------
    Mesh
        Old vertices first, then ``segments - 1`` points per edge (``mesh.edges`` order, from
        ``edges[e, 0]`` to ``edges[e, 1]``), then the interior points of each face.  Float vertex
        and corner attributes are interpolated linearly (barycentric), face attributes copied.
    """
    require_triangles(mesh, "Phong tessellation", alternative="catmull_clark")
    shape_factor = check_real("shape_factor", shape_factor)
    n = int(segments) if segments is not None else 2 ** check_levels(levels)
    if n < 1:
        raise ParameterError(f"segments must be >= 1, got {segments!r}")
    N = _normals(mesh, normals)
    topo = Topology.from_mesh(mesh)
    linear, node_ids, bary = _tessellation(topo, n)
    data = VertexData(mesh)
    X = linear.apply(data.array)
    p = X[:, :3]
    coo = linear.coo()
    rows, cols, w = coo.row, coo.col, coo.data
    offset = np.einsum("ij,ij->i", p[rows] - mesh.vertices[cols], N[cols]) * w
    correction = np.stack([np.bincount(rows, offset * N[cols, d], minlength=len(p)) for d in range(3)],
                          axis=1).astype(float)
    X[:, :3] = p - float(shape_factor) * correction
    vertices, vertex_attributes = data.unpack(X)

    faces, corner_weights = node_ids, bary
    face_of_tri = np.repeat(np.arange(mesh.n_faces), n * n)
    face_attributes = {name: values[face_of_tri] for name, values in mesh.face_attributes.items()}
    corner_attributes = {}
    if mesh.corner_attributes:
        corner_stencil = Stencil(faces.size, mesh.n_corners)
        parent_corner = 3 * np.repeat(face_of_tri, 3)[:, None] + np.arange(3)
        corner_stencil.dense(np.arange(faces.size), parent_corner, corner_weights)
        for name, values in float_attributes(mesh.corner_attributes).items():
            flat = corner_stencil.apply(values.reshape(len(values), -1))
            corner_attributes[name] = flat.reshape((len(flat),) + values.shape[1:]).astype(values.dtype)
    return Mesh(vertices, faces, vertex_attributes=vertex_attributes, face_attributes=face_attributes,
                corner_attributes=corner_attributes, allow_degenerate_faces=True)


def _normals(mesh: Mesh, normals: str | ArrayLike | None) -> NDArray[np.float64]:
    if normals is None:
        if "normal" in mesh.vertex_attributes:
            normals = np.asarray(mesh.vertex_attributes["normal"], dtype=float)
        else:
            return vertex_normals(mesh, weights="angle")
    if isinstance(normals, str):
        if normals not in WEIGHTS:
            raise ParameterError(f"normals must be None, one of {', '.join(WEIGHTS)} or a (V, 3) array, "
                                 f"got {normals!r}")
        return vertex_normals(mesh, weights=normals)
    normals = np.asarray(normals, dtype=float)
    if normals.shape != (mesh.n_vertices, 3):
        raise ParameterError(f"normals must have shape ({mesh.n_vertices}, 3), got {normals.shape}")
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return cast("NDArray[np.float64]",  # np.linalg.norm is typed Any
                np.divide(normals, length, out=np.zeros_like(normals), where=length > 0))


def _tessellation(topo: Topology, n: int) -> tuple[Stencil, NDArray[np.int32], NDArray[np.float64]]:
    """Linear stencil of the new vertices, the (F·n², 3) triangles, and per-corner barycentrics."""
    V, E, F = topo.n_vertices, topo.n_edges, topo.n_faces
    cv = topo.corner_vertex.reshape(F, 3)
    ce = topo.corner_edges.reshape(F, 3)
    i, j = [a.ravel() for a in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")]
    keep = i + j <= n
    i, j = i[keep], j[keep]
    node_of = -np.ones((n + 1, n + 1), dtype=np.int64)
    node_of[i, j] = np.arange(len(i))
    bary = np.stack([n - i - j, i, j], axis=1) / n  # weights of corners (0, 1, 2): node (0,0) = corner 0

    # template triangles over template nodes
    ci, cj = [a.ravel() for a in np.meshgrid(np.arange(n), np.arange(n), indexing="ij")]
    up = ci + cj <= n - 1
    down = ci + cj <= n - 2
    tmpl = np.concatenate([
        np.stack([node_of[ci[up], cj[up]], node_of[ci[up] + 1, cj[up]], node_of[ci[up], cj[up] + 1]], axis=1),
        np.stack([node_of[ci[down] + 1, cj[down]], node_of[ci[down] + 1, cj[down] + 1],
                  node_of[ci[down], cj[down] + 1]], axis=1),
    ])

    # global id of every template node in every face
    n_int = (n - 1) * (n - 2) // 2
    gid = np.empty((F, len(i)), dtype=np.int64)
    corner_node = [(0, 0), (n, 0), (0, n)]
    for k, (a, b) in enumerate(corner_node):
        gid[:, node_of[a, b]] = cv[:, k]
    t = np.arange(1, n)
    # edge k runs from corner k to corner k+1: (i, j) = corner_k + t/n (corner_{k+1} - corner_k)
    for k in range(3):
        (a0, b0), (a1, b1) = corner_node[k], corner_node[(k + 1) % 3]
        nodes = node_of[a0 + (a1 - a0) * t // n, b0 + (b1 - b0) * t // n]
        forward = (topo.edges[ce[:, k], 0] == cv[:, k])[:, None]
        pos = np.where(forward, t - 1, n - 1 - t)
        gid[:, nodes] = V + ce[:, k, None] * (n - 1) + pos
    inner = np.flatnonzero((i >= 1) & (j >= 1) & (i + j <= n - 1))
    gid[:, inner] = V + E * (n - 1) + np.arange(F)[:, None] * n_int + np.arange(n_int)
    n_new = V + E * (n - 1) + F * n_int

    # linear stencil: one row per new vertex, from its first occurrence in a face
    linear = Stencil(n_new, V).dense(np.arange(V), np.arange(V), 1.0)
    if n > 1:
        e = np.arange(E)
        tt = np.tile(t, E) / n
        rows = V + np.repeat(e, n - 1) * (n - 1) + np.tile(t - 1, E)
        ends = topo.edges[np.repeat(e, n - 1)]
        linear.dense(rows, ends, np.stack([1.0 - tt, tt], axis=1))
    if n_int:
        rows = gid[:, inner].ravel()
        linear.dense(rows, np.repeat(cv, n_int, axis=0), np.tile(bary[inner], (F, 1)))

    faces = gid[:, tmpl].reshape(-1, 3).astype(INDEX)
    corner_bary = np.tile(bary[tmpl.ravel()], (F, 1))
    return linear, faces, corner_bary
