"""Fairing of a vertex region: Δ^k x = 0 on the free vertices, the others as boundary conditions."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
import scipy.sparse as sp

from ..errors import ParameterError, SolverError
from ..geometry.laplacian import EdgeOperator, edge_weights, vertex_areas
from ..mesh import Mesh
from ..linalg import factorize
from ._common import check_weights, unconstrained, vertex_mask

__all__ = ["fair"]


def fair(mesh: Mesh, vertices: ArrayLike, *, order: int = 2, weights: str = "cotan") -> Mesh:
    """Move the given vertices so that the k-th power of the Laplacian vanishes there.

    ``order=1`` is the membrane (harmonic, least-area) surface, ``order=2`` the thin plate
    (bi-Laplacian; Liepa's second-order umbrella U²(v) = 0), ``order=3`` minimal
    curvature variation.  All other vertices stay where they are and act as boundary
    conditions: order k needs k rings of fixed vertices around the free region for C^{k−1}
    continuity (PMP's ``fair`` locks them the same way).  Used by hole filling (Liepa 2003).

    With Δ = 𝓜⁻¹ L, L = W − D, the conditions (Δ^k x)_i = 0 at free vertices are multiplied by
    𝓜_ii, giving the symmetric system (L (𝓜⁻¹ L)^{k−1})_ff x_f = −(…)_fc x_c, solved once for
    x, y and z with a sparse factorisation.

    Parameters
    ----------
    mesh : Mesh
    vertices : vertex indices or (V,) bool mask
        The free vertices (for hole filling: the patch's interior vertices).
    order : int, default 2
    weights : {"cotan", "uniform", "inverse-length"}, default "cotan"
        Liepa's harmonic, uniform and scale-dependent umbrellas.  Cotan (as PMP and CGAL):
        w = max(0, ½(cot α + cot β)) with PMP's cotangent clamp, 𝓜 the barycentric areas
        (PMP's ``voronoi_area``); the others use 𝓜 = D, i.e. Δ = D⁻¹W − I (Liepa's U).
        ``"gaussian"`` is accepted as well.

    Returns
    -------
    Mesh
        A new mesh; only the free vertices moved.

    Raises
    ------
    ValueError
        If every vertex is free (nothing to hold the surface) or ``order < 1``.
    SolverError
        If a connected part of the free region touches no fixed vertex.
    """
    check_weights(weights)
    if int(order) != order or order < 1:
        raise ParameterError(f"order must be a positive integer, got {order}")
    op = EdgeOperator(mesh.n_vertices, mesh.edges)
    w = edge_weights(mesh, weights, nonnegative=True)
    degree = op.row_sums(w, w)
    free = vertex_mask(mesh, vertices, "vertices") & (degree > 0)
    if not free.any():
        return mesh.moved(mesh.vertices)
    fixed = ~free
    if not (fixed & (degree > 0)).any():
        raise ParameterError("fair() needs fixed vertices as boundary conditions, but every vertex is free")
    if unconstrained(mesh.n_vertices, mesh.edges[w > 0], free, fixed):
        raise SolverError("fair: a connected part of the free vertices touches no fixed vertex")
    laplacian = op.matrix(w, w, -degree)
    area = vertex_areas(mesh, "barycentric") if weights == "cotan" else degree
    inverse_area = sp.diags_array(np.divide(1.0, area, out=np.zeros_like(area), where=area > 0))
    system = laplacian
    for _ in range(int(order) - 1):
        system = laplacian @ (inverse_area @ system)
    system = sp.csr_array(system)[free]
    x = np.array(mesh.vertices)
    rhs = -(system[:, fixed] @ x[fixed])
    x[free] = factorize(system[:, free], symmetric=True, what="fair")(rhs)
    return mesh.moved(x)
