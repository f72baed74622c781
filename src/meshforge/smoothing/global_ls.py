"""Global least-squares Laplacian smoothing with barycenter and feature constraints (Ji, Liu & Wang 2005)."""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray
import scipy.sparse as sp

from .._deprecate import renamed_keyword
from ..errors import ParameterError, SolverError, check_real
from ..mesh import Mesh
from ..linalg import SPDSolver
from ._common import Stencil, finish, unconstrained, vertex_mask, Smoothed

__all__ = ["global_laplacian_smoothing", "SOLVERS"]

SOLVERS = ("auto", "direct", "cg", "lsqr")


@renamed_keyword("alpha", "anchor_weight")
@renamed_keyword("beta", "barycenter_weight")
def global_laplacian_smoothing(mesh: Mesh, *, barycenter_weight: float = 0.1, anchors: ArrayLike | None = None,
                               anchor_weight: float = 5.0, weights: str = "uniform", boundary: str = "fixed",
                               keep: ArrayLike | None = None, sigma: float | None = None, solver: str = "auto",
                               return_report: bool = False) -> Smoothed:
    """Non-iterative smoothing: one sparse least-squares solve for x, y and z.

    Z. Ji, L. Liu, G. Wang, "A global Laplacian smoothing approach with feature preservation",
    CAD/Graphics 2005.  The new positions X' minimise, per coordinate,

        ‖L X'‖² + β² Σ_faces |Σ_{i∈f} (x'_i − x_i)|² + α² Σ_{i∈anchors} |x'_i − x_i|²

    with L the row-normalised Laplacian (L_ii = −1, L_ij = w_ij / Σ_j w_ij; uniform w in the
    paper), β the barycenter weight and α the anchor weight (the paper's β and α).  The Laplacian rows make the mesh smooth, the face rows keep every
    face's barycenter (so the mesh does not shrink) and the anchor rows keep feature points.
    Written as A X' = c, A = [L; β B; α C], it is solved through the normal equations
    AᵀA X' = Aᵀc for the three coordinates together: with one sparse factorisation
    (``"direct"``) or Jacobi-preconditioned conjugate gradients (``"cg"``; AᵀA is well
    conditioned here because every vertex has barycenter rows), or with LSQR on A per
    coordinate (``"lsqr"``).  ``"auto"`` (default) factorises up to 5,000 free vertices and
    uses CG above; the measurements behind this are in docs/smoothing.md.

    Vertices fixed by ``boundary="fixed"`` (default) or ``keep`` are hard constraints
    (eliminated, kept exactly); anchors are the paper's soft constraints, exact only in the
    limit ``anchor_weight=np.inf``, which makes them hard constraints too.

    Parameters
    ----------
    barycenter_weight : float, default 0.1
        β, in the paper's (sum) form.  meshforge's face rows are barycenters (1/k per corner)
        weighted 3β, identical to the paper's sums for triangles and meaningful for polygons.
        0.1 and 0.03 are the values of the paper's Figs. 3 and 4.  (``beta`` is its deprecated
        name.)
    anchors : vertex indices or (V,) bool mask, optional
        Feature points (the paper's C rows).
    anchor_weight : float, default 5.0
        α (the paper's Figs. 3 and 4); ``np.inf`` fixes the anchors exactly.  (``alpha`` is its
        deprecated name.)
    weights : {"uniform", "inverse-length", "gaussian", "cotan"}, default "uniform"
    solver : {"auto", "direct", "cg", "lsqr"}
    boundary, keep, sigma, return_report
        As :func:`meshforge.smoothing.laplacian_smoothing`.

    Raises
    ------
    SolverError
        When the system is singular: no barycenter rows (β = 0), no anchors and nothing fixed
        on some connected component (L has the constant vectors in its kernel).
    """
    if solver not in SOLVERS:
        raise ParameterError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
    # Both weights enter the normal equations squared.
    beta = check_real("barycenter_weight", barycenter_weight, minimum=0, maximum=1e150)
    alpha = anchor_weight if anchor_weight == np.inf else check_real("anchor_weight", anchor_weight, minimum=0,
                                                                        maximum=1e150)  # inf: hard anchors
    started = time.perf_counter()
    anchor_mask = vertex_mask(mesh, anchors, "anchors")
    hard = vertex_mask(mesh, keep)
    if np.isinf(alpha):
        hard |= anchor_mask
        anchor_mask = np.zeros_like(anchor_mask)
    stencil = Stencil(mesh, weights, boundary=boundary, keep=hard, sigma=sigma)
    free, fixed = stencil.free, ~stencil.free
    x = np.array(mesh.vertices)
    details = {"barycenter_weight": beta, "anchor_weight": alpha, "weights": weights, "solver": solver,
               "anchors": int(anchor_mask.sum())}
    if free.any() and beta == 0 and unconstrained(mesh.n_vertices, mesh.edges, free, fixed | anchor_mask):
        raise SolverError("global Laplacian smoothing: a connected part has no barycenter rows "
                          "(barycenter_weight = 0), "
                          "no anchor and no fixed vertex, so its position is undetermined")
    if free.any():
        matrix, rhs = _system(mesh, stencil, x, anchor_mask & free, beta=beta, alpha=alpha)
        if solver != "lsqr":
            normal = SPDSolver(matrix.T @ matrix, solver=solver, what="global Laplacian smoothing")
            x[free] = normal.solve(matrix.T @ rhs, x0=x[free])
            details["solver"] = normal.method
            if normal.iterations:
                details["cg_iterations"] = normal.iterations
        else:
            import scipy.sparse.linalg as spla

            columns, steps = [], []
            for k in range(3):
                result = spla.lsqr(matrix, rhs[:, k], atol=1e-12, btol=1e-12, iter_lim=20 * matrix.shape[1],
                                   x0=x[free, k])
                columns.append(result[0])
                steps.append(int(result[2]))
            x[free] = np.stack(columns, axis=1)
            details["lsqr_iterations"] = steps
        if not np.all(np.isfinite(x)):
            raise SolverError("global Laplacian smoothing: the least-squares system is singular; "
                              "use barycenter_weight > 0, anchors or fixed vertices")
    return finish(mesh, x, method="global", iterations=1, stencil_free=stencil.n_free, closed=stencil.closed,
                  started=started, return_report=return_report, details=details)


def _system(mesh: Mesh, stencil: Stencil, x: np.ndarray, anchors: np.ndarray, *, beta: float,
            alpha: float) -> tuple[sp.csr_array, NDArray[np.float64]]:
    """The stacked rows A (over the free vertices only) and right-hand sides c, fixed vertices moved to c."""
    free, fixed = stencil.free, ~stencil.free
    laplacian = stencil.laplacian(normalized=True)[free]
    degrees = mesh.face_degrees
    barycenters = sp.csr_array((np.repeat(1.0 / degrees, degrees), mesh.face_indices, mesh.face_offsets),
                               shape=(mesh.n_faces, mesh.n_vertices))
    touches_free = (barycenters @ free.astype(float)) > 0
    barycenters = barycenters[touches_free]
    target = barycenters @ x
    blocks = [laplacian[:, free], (3.0 * beta) * barycenters[:, free]]
    rhs = [np.zeros((laplacian.shape[0], 3)), (3.0 * beta) * target]
    if fixed.any():
        rhs[0] = rhs[0] - laplacian[:, fixed] @ x[fixed]
        rhs[1] = rhs[1] - (3.0 * beta) * (barycenters[:, fixed] @ x[fixed])
    if anchors.any() and alpha > 0:
        rows = np.flatnonzero(anchors[free])
        blocks.append(sp.csr_array((np.full(len(rows), alpha), (np.arange(len(rows)), rows)),
                                   shape=(len(rows), int(free.sum()))))
        rhs.append(alpha * x[anchors])
    return sp.vstack(blocks, format="csr"), np.vstack(rhs)
