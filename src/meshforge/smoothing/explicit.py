"""Explicit (iterative) smoothing: Laplacian, Taubin λ|μ, tangential, HC, and push-back smoothing.

Every step is computed "in parallel" (Jacobi): all new positions come from the old ones.  With
P = D⁻¹W the row-normalised neighbour average of the chosen weights (see
:mod:`meshforge.geometry.laplacian`) and U(x) = P x − x the umbrella operator, the steps are
sparse matrix products with a matrix built once per call, so an iteration costs one or two
sparse mat-vecs on the (V, 3) coordinates.  Fixed vertices (boundary, ``keep``) have identity
rows.  See :mod:`meshforge.smoothing._common` for the boundary modes.
"""

from __future__ import annotations

import time

from collections.abc import Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike

from .._deprecate import renamed_keyword
from ..geometry.normals import vertex_normals
from ..mesh import Mesh
from ._common import Stencil, check_iterations, finish, Smoothed
from ..errors import ParameterError, check_real

MAX_STEP = 2.0
"""The largest step |λ| accepted: the umbrella operator's eigenvalues k lie in [0, 2], and past
|λ| = 2 every mode is amplified by |1 − λk| at each iteration (0 < λ ≤ 1 is the stable range)."""

__all__ = ["laplacian_smoothing", "taubin", "tangential_smoothing", "hc_laplacian", "pushback_smoothing"]


def laplacian_smoothing(mesh: Mesh, *, iterations: int = 10, lam: float = 0.5, weights: str = "uniform",
                        boundary: str = "fixed", keep: ArrayLike | None = None, sigma: float | None = None,
                        callback: Callable[[int], object] | None = None, return_report: bool = False) -> Smoothed:
    """Explicit Laplacian smoothing x ← x + λ U(x), all vertices at once.

    U(x_i) = Σ_j w_ij (x_j − x_i) / Σ_j w_ij, the umbrella operator (Taubin 1995 with μ = 0;
    G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 95).  Each mode
    of K = I − P with eigenvalue k is scaled by (1 − λk) per iteration; 0 < λ ≤ 1 is stable.
    The mesh shrinks (a closed mesh converges to a point).

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh (cotan weights need triangles).
    iterations : int, default 10
    lam : float, default 0.5
        Step λ.  The paper leaves λ and the iterations to the user; 0.5 and 10 are the defaults
        of trimesh's ``filter_laplacian``.
    weights : {"uniform", "inverse-length", "gaussian", "cotan"}, default "uniform"
        Cotan weights are clamped as PMP does (±19.1 per cotangent, negative edge weights to 0).
    boundary : {"fixed", "smooth", "along"}, default "fixed"
    keep : vertex indices or (V,) bool mask, optional
        Vertices that do not move.
    sigma : float, optional
        Gaussian width (default: mean edge length).
    callback : callable, optional
        Called as ``callback(i)`` after iteration i (1-based): progress bars.
    return_report : bool, default False
        Also return a :class:`~meshforge.smoothing.SmoothingReport`.

    Returns
    -------
    Mesh, or (Mesh, SmoothingReport)
    """
    lam = check_real("lam", lam, minimum=-MAX_STEP, maximum=MAX_STEP)
    return _iterate(mesh, "laplacian", iterations, [lam], weights=weights, boundary=boundary, keep=keep,
                    sigma=sigma, callback=callback, return_report=return_report, details={"lam": lam})


def taubin(mesh: Mesh, *, iterations: int = 10, lam: float = 0.5, mu: float = -0.53, weights: str = "uniform",
           boundary: str = "fixed", keep: ArrayLike | None = None, sigma: float | None = None, callback: Callable[[int], object] | None = None,
           return_report: bool = False) -> Smoothed:
    """Taubin λ|μ smoothing: per iteration x ← x + λ U(x), then x ← x + μ U(x).

    G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 95.  A mode of
    K = I − P with eigenvalue k is scaled by f(k) = (1 − λk)(1 − μk) per iteration: frequencies
    below the pass-band k_PB = 1/λ + 1/μ are kept (f ≈ 1), higher ones are damped, so the mesh
    does not shrink.  Needs λ > 0 and μ < −λ (|μ| > λ; with |μ| ≤ λ there is no pass band and the mesh shrinks).

    Parameters
    ----------
    lam, mu : float, default 0.5, -0.53
        MeshLab's defaults (its "Taubin Smooth" filter; k_PB ≈ 0.113), not the paper's.
        Taubin's own example pair is λ = 0.6307, μ = −0.6732 (k_PB = 0.1).
    iterations : int, default 10
        Iterations of the (λ, μ) pair: 2 × iterations sparse products.

    The other parameters are those of :func:`laplacian_smoothing`.  The report's details hold
    ``pass_band`` = k_PB.
    """
    if not lam > 0:
        raise ParameterError(f"Taubin smoothing needs lam > 0, got {lam}")
    if not mu < -lam:
        raise ParameterError(f"Taubin smoothing needs mu < -lam (|mu| > lam), got lam={lam}, mu={mu}")
    details = {"lam": lam, "mu": mu, "pass_band": 1.0 / lam + 1.0 / mu}
    return _iterate(mesh, "taubin", iterations, [lam, mu], weights=weights, boundary=boundary, keep=keep,
                    sigma=sigma, callback=callback, return_report=return_report, details=details)


@renamed_keyword("normal_weighting", "normal_weights")
def tangential_smoothing(mesh: Mesh, *, iterations: int = 10, lam: float = 0.5, weights: str = "uniform",
                         normal_weights: str = "angle", boundary: str = "fixed", keep: ArrayLike | None = None,
                         sigma: float | None = None, callback: Callable[[int], object] | None = None, return_report: bool = False) -> Smoothed:
    """Tangential smoothing x ← x + λ (I − n nᵀ) U(x): the Laplacian step projected to the tangent plane.

    The relaxation step of isotropic remeshing (M. Botsch, L. Kobbelt, "A remeshing approach
    to multiresolution modeling", SGP 2004).  It moves vertices within the surface to even out
    the sampling, not to remove noise, so the shape (and the volume, to first order) is kept.
    The vertex normals n are recomputed every iteration with
    :func:`meshforge.geometry.normals.vertex_normals` (``weights=normal_weights``;
    ``normal_weighting`` is the deprecated name).
    Boundary vertices under ``boundary="along"`` move along the boundary curve unprojected.

    On a planar mesh the motion stays in the plane; with cotan weights a planar triangulation
    is a fixed point (the cotan Laplacian reproduces linear functions, U = 0 at every interior
    vertex whose weights are not clamped).  Other parameters as :func:`laplacian_smoothing`.
    """
    iterations = check_iterations(iterations)
    started = time.perf_counter()
    stencil = Stencil(mesh, weights, boundary=boundary, keep=keep, sigma=sigma)
    average = stencil.average()
    project = stencil.free & ~stencil.along   # "along" boundary rows move along the boundary curve
    x = np.array(mesh.vertices)
    current = mesh
    for i in range(iterations):
        if i:
            current = mesh.copy_with(vertices=x, vertex_attributes={}, corner_attributes={})
        n = vertex_normals(current, weights=normal_weights)
        u = average @ x - x
        u[project] -= n[project] * np.einsum("ij,ij->i", n[project], u[project])[:, None]
        x += lam * u
        if callback is not None:
            callback(i + 1)
    return finish(mesh, x, method="tangential", iterations=iterations, stencil_free=stencil.n_free,
                  closed=stencil.closed, started=started, return_report=return_report,
                  details={"lam": lam, "weights": weights, "normal_weights": normal_weights})


def hc_laplacian(mesh: Mesh, *, iterations: int = 10, alpha: float = 0.0, beta: float = 0.5,
                 weights: str = "uniform", boundary: str = "fixed", keep: ArrayLike | None = None, sigma: float | None = None,
                 callback: Callable[[int], object] | None = None, return_report: bool = False) -> Smoothed:
    """HC ("Humphrey's Classes") Laplacian smoothing of Vollmer, Mencl & Müller (1999).

    J. Vollmer, R. Mencl, H. Müller, "Improved Laplacian smoothing of noisy surface meshes",
    Computer Graphics Forum 18(3) (Eurographics '99).  With o the original points, q the
    previous iterate and p the current one, each iteration is::

        q := p
        p_i := (1/|adj i|) Σ_{j∈adj i} q_j                        (Laplacian average)
        b_i := p_i − (α o_i + (1 − α) q_i)                        (difference to push back)
        p_i := p_i − (β b_i + (1 − β)/|adj i| Σ_{j∈adj i} b_j)

    i.e. p ← Pq − (βI + (1 − β)P)(Pq − αo − (1 − α)q).  Low frequencies are damped only to
    second order (1 − (1 − β)ε² for a mode with P-eigenvalue 1 − ε), so the mesh hardly shrinks.
    This is the paper's algorithm; :func:`pushback_smoothing` is a simpler relative.

    Parameters
    ----------
    alpha : float in [0, 1], default 0.0
        Weight of the original points (0 ignores them; 1 means no smoothing).
    beta : float in [0, 1], default 0.5
        Weight of a vertex's own difference against its neighbours' average.  α = 0, β = 0.5
        is the value used by MeshLab's HC filter; the paper recommends α small and β ≈ 0.5–0.6
        (trimesh's ``filter_humphrey`` defaults to α = 0.1, β = 0.5).
    weights
        The paper uses the uniform average; other weights replace P.

    Other parameters as :func:`laplacian_smoothing`.
    """
    for name, value in (("alpha", alpha), ("beta", beta)):
        if not 0.0 <= value <= 1.0:
            raise ParameterError(f"{name} must lie in [0, 1], got {value}")
    iterations = check_iterations(iterations)
    started = time.perf_counter()
    stencil = Stencil(mesh, weights, boundary=boundary, keep=keep, sigma=sigma)
    average = stencil.average()
    original = np.array(mesh.vertices)
    p = original.copy()
    for i in range(iterations):
        q = p
        p = average @ q
        b = p - (alpha * original + (1.0 - alpha) * q)
        p -= beta * b + (1.0 - beta) * (average @ b)
        if callback is not None:
            callback(i + 1)
    return finish(mesh, p, method="hc", iterations=iterations, stencil_free=stencil.n_free, closed=stencil.closed,
                  started=started, return_report=return_report,
                  details={"alpha": alpha, "beta": beta, "weights": weights})


def pushback_smoothing(mesh: Mesh, *, iterations: int = 10, lam: float = 0.5, alpha: float = 0.5,
                       weights: str = "uniform", boundary: str = "fixed", keep: ArrayLike | None = None, sigma: float | None = None,
                       callback: Callable[[int], object] | None = None, return_report: bool = False) -> Smoothed:
    """Push-back smoothing: a Laplacian step minus a share of its average over the closed 1-ring.

    Δv_i = U(v_i); d_i = (1/(d+1)) Σ_{j∈N(i)∪{i}} Δv_j (the average over the closed 1-ring);
    v_i ← v_i + λ (α Δv_i − (1 − α) d_i).  For a smooth mode (Δ ≈ d) the step is
    λ(2α − 1)Δ, so α = ½ keeps low frequencies to first order (they are damped only by a
    second-order term); α = 1 is plain Laplacian smoothing.

    It resembles the HC Laplacian of Vollmer, Mencl & Müller (1999, :func:`hc_laplacian`),
    which also pushes a smoothed vertex back by a blend of its own and its neighbours'
    differences, and differs from it in what it pushes back by: HC pushes back towards the
    original (and previous) positions, b_i = p_i − (α o_i + (1 − α) q_i), so it remembers the
    input surface; push-back uses the averaged Laplacian of the current positions only, a
    fixed linear filter per step with no memory of the input, and its α weighs the two terms
    of the step rather than the original points.  It has no paper of its own: λ = 0.5 and
    α = 0.5 are meshforge's defaults.  Other parameters as :func:`laplacian_smoothing`.
    """
    if not 0.0 <= alpha <= 1.0:
        raise ParameterError(f"alpha must lie in [0, 1], got {alpha}")
    iterations = check_iterations(iterations)
    started = time.perf_counter()
    stencil = Stencil(mesh, weights, boundary=boundary, keep=keep, sigma=sigma)
    average = stencil.average()
    op = stencil.op
    valence_plus_one = np.bincount(op.lo, minlength=mesh.n_vertices) + np.bincount(op.hi, minlength=mesh.n_vertices) + 1.0
    closed_ring = op.matrix(1.0 / valence_plus_one[op.lo], 1.0 / valence_plus_one[op.hi], 1.0 / valence_plus_one)
    x = np.array(mesh.vertices)
    for i in range(iterations):
        delta = average @ x - x           # zero on fixed rows, so fixed vertices never move
        d = closed_ring @ delta
        d[~stencil.free] = 0.0
        x += lam * (alpha * delta - (1.0 - alpha) * d)
        if callback is not None:
            callback(i + 1)
    return finish(mesh, x, method="pushback", iterations=iterations, stencil_free=stencil.n_free,
                  closed=stencil.closed, started=started, return_report=return_report,
                  details={"lam": lam, "alpha": alpha, "weights": weights})


def _iterate(mesh: Mesh, method: str, iterations: int, steps: list[float], *, weights: str, boundary: str,
             keep: ArrayLike | None, sigma: float | None, callback: Callable[[int], object] | None,
             return_report: bool, details: Mapping[str, object]) -> Smoothed:
    """Apply the step matrices I + s (P − I), s in ``steps``, in turn, ``iterations`` times."""
    iterations = check_iterations(iterations)
    started = time.perf_counter()
    stencil = Stencil(mesh, weights, boundary=boundary, keep=keep, sigma=sigma)
    matrices = [stencil.step(s) for s in steps]
    x = np.array(mesh.vertices)
    for i in range(iterations):
        for matrix in matrices:
            x = matrix @ x
        if callback is not None:
            callback(i + 1)
    return finish(mesh, x, method=method, iterations=iterations, stencil_free=stencil.n_free, closed=stencil.closed,
                  started=started, return_report=return_report, details={**details, "weights": weights})
