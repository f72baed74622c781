"""Implicit fairing (Desbrun, Meyer, Schröder & Barr 1999): backward-Euler diffusion with volume rescaling."""

from __future__ import annotations

import time

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike
import scipy.sparse as sp

from ..geometry.laplacian import vertex_areas
from ..mesh import Mesh
from ..linalg import SPDSolver
from ._common import Stencil, check_iterations, finish, Smoothed
from ..errors import check_real

__all__ = ["implicit_fairing"]

DIRECT_LIMIT = 80_000
"""``solver="auto"`` factorises up to this many free vertices (measured crossover, docs/smoothing.md)."""


def implicit_fairing(mesh: Mesh, *, time_step: float = 10.0, iterations: int = 1, weights: str = "cotan",
                     mass: str = "voronoi", preserve_volume: bool = True, boundary: str = "fixed", keep: ArrayLike | None = None,
                     sigma: float | None = None, solver: str = "auto", callback: Callable[[int], object] | None = None,
                     return_report: bool = False) -> Smoothed:
    """Implicit fairing: solve (I − t K) X' = X per iteration, then rescale to the original volume.

    M. Desbrun, M. Meyer, P. Schröder, A. H. Barr, "Implicit fairing of irregular meshes using
    diffusion and curvature flow", SIGGRAPH 99.  K is the diffusion operator, written with a
    diagonal mass matrix 𝓜 so that the system is symmetric: (𝓜 − t L) X' = 𝓜 X with L = W − D.

    - ``weights="cotan"`` (default; the paper's curvature flow): L the cotangent Laplacian,
      𝓜 the mixed Voronoi (``mass="voronoi"``, Meyer et al. 2003) or barycentric areas, so that
      K = 𝓜⁻¹L is the mean-curvature normal operator −2H n.  The time step is scale-free:
      ``time_step`` multiplies h² = Σ𝓜 / ΣD (about ℓ̄²/4 on a regular mesh of mean edge ℓ̄), so
      the same value smooths a mesh the same whatever its units and is comparable to the
      umbrella's.
    - other weights: 𝓜 = D, K = D⁻¹W − I, the (scale-dependent) umbrella operator; the time
      step is dimensionless (1 step with t damps the mode of eigenvalue k by 1/(1 + t k)).

    The system is unconditionally stable, so one large step works where explicit smoothing
    needs many (the paper's point).  The operator is assembled once from the input (Desbrun's
    linearised flow; re-assembling per step, true mean-curvature flow, is not done) and its
    solver is reused by every iteration: one sparse factorisation (SuperLU), or for large
    meshes preconditioned conjugate gradients warm-started from the previous iterate (the
    paper's choice; ``solver``, see :class:`meshforge.linalg.SPDSolver`).

    Volume: with ``preserve_volume`` on a closed mesh without fixed vertices, every iteration
    scales the vertices about their mean by (V⁰/Vⁿ)^{1/3} (the paper's rescaling).  Open meshes
    and meshes with kept vertices are not rescaled (the report says so).

    Parameters
    ----------
    time_step : float, default 10.0
        t = λ·dt in the units above.  The paper gives no default; 10 removes 1%-of-radius noise
        on a sphere in one step (docs/smoothing.md).
    iterations : int, default 1
    weights : {"cotan", "uniform", "inverse-length", "gaussian"}
        Cotan: the exact cotangent stiffness matrix and the exact mass matrix, neither clamped
        (as PMP's implicit smoothing, and unlike its explicit smoothing): clamped cotangents of
        an obtuse sliver would make 𝓜 − tL indefinite, and the unclamped mixed Voronoi areas
        sum to the surface area.  Weights may be negative.
    mass : {"voronoi", "barycentric"}
        Mass matrix for cotan weights.
    solver : {"auto", "direct", "cg"}, default "auto"
        "auto" factorises up to 80,000 free vertices and uses CG above: on irregular scans the
        cotan system needs 50–130 CG steps, so the factorisation (reused by every iteration)
        is faster up to about that size (skull, 50k: 0.6 s direct against 2.2 s CG for 3
        iterations; igea, 134k: 6.6 s against 2.4 s).
    boundary, keep, sigma, callback, return_report
        As :func:`meshforge.smoothing.laplacian_smoothing`; with ``boundary="along"`` the
        boundary rows are the (umbrella-normalised) curve Laplacian and the system is no longer
        symmetric (always one LU factorisation then).
    """
    iterations = check_iterations(iterations)
    time_step = check_real("time_step", time_step, minimum=0, exclusive=True)
    started = time.perf_counter()
    # the exact cotan stiffness matrix and mass matrix (no clamping, as PMP's implicit smoothing):
    # clamped cotangents of obtuse slivers would make 𝓜 − tL indefinite
    stencil = Stencil(mesh, weights, boundary=boundary, keep=keep, sigma=sigma, clamp=False, nonnegative=False)
    laplacian = stencil.laplacian(normalized=False)
    free = stencil.free
    row_mass = stencil.row_sums.copy()
    scale = 1.0
    if weights == "cotan":
        areas = vertex_areas(mesh, mass, clamp=False)
        surface_rows = free & ~stencil.along
        scale = float(areas[surface_rows].sum() / stencil.row_sums[surface_rows].sum()) if surface_rows.any() else 1.0
        row_mass[~stencil.along] = areas[~stencil.along] / scale
    x = np.array(mesh.vertices)
    fixed = ~free
    rescale = preserve_volume and stencil.closed and not fixed.any()
    details = {"time_step": time_step, "weights": weights, "mass": mass if weights == "cotan" else "degree",
               "length_scale_squared": scale, "volume_rescaled": bool(rescale)}
    if free.any() and iterations:
        rows = laplacian[free]
        system = sp.diags_array(row_mass[free]) - time_step * rows[:, free]
        system_solver = SPDSolver(system, solver=solver, what="implicit fairing", symmetric=not stencil.along.any(),
                                  direct_limit=DIRECT_LIMIT)
        coupling = time_step * (rows[:, fixed] @ x[fixed]) if fixed.any() else 0.0
        volume0 = mesh.volume if rescale else None
        for i in range(iterations):
            x[free] = system_solver.solve(row_mass[free, None] * x[free] + coupling, x0=x[free])
            if rescale and volume0 is not None:  # volume0 is set exactly when rescale
                volume = mesh.copy_with(vertices=x, vertex_attributes={}, corner_attributes={}).volume
                if volume * volume0 > 0:
                    center = x.mean(axis=0)
                    x = center + (x - center) * (volume0 / volume) ** (1.0 / 3.0)
            if callback is not None:
                callback(i + 1)
        details["solver"] = system_solver.method
        if system_solver.iterations:
            details["cg_iterations"] = system_solver.iterations
    return finish(mesh, x, method="implicit", iterations=iterations, stencil_free=stencil.n_free,
                  closed=stencil.closed, started=started, return_report=return_report, details=details)
