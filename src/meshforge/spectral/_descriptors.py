"""Heat kernel signature (Sun, Ovsjanikov & Guibas 2009): a per-vertex multi-scale shape descriptor."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_real
from ..mesh import Mesh
from ._harmonics import ManifoldHarmonics, manifold_harmonics

__all__ = ["heat_kernel_signature", "heat_kernel_times"]

LOG_TEN_FOUR = 4.0 * np.log(10.0)
"""4 ln 10: Sun et al.'s factor for the time range, t = 4 ln 10 / λ (the time at which mode λ has
decayed to e^{−4 ln 10} = 10⁻⁴)."""


def heat_kernel_times(eigenvalues: np.ndarray, count: int = 100) -> np.ndarray:
    """``count`` times sampled logarithmically over [4 ln 10 / λ_max, 4 ln 10 / λ_min], Sun et al.'s range.

    λ_min is the smallest non-zero eigenvalue and λ_max the largest computed one.
    """
    if isinstance(count, bool) or int(count) != count or count < 1:
        raise ParameterError(f"count must be a positive integer, got {count!r}")
    eigenvalues = np.asarray(eigenvalues, dtype=np.float64)
    positive = eigenvalues[eigenvalues > 1e-8 * max(float(eigenvalues.max(initial=0.0)), 1e-300)]
    if len(positive) == 0:
        raise ParameterError("the heat kernel signature needs at least one non-zero eigenvalue: compute more modes")
    t_min, t_max = LOG_TEN_FOUR / positive.max(), LOG_TEN_FOUR / positive.min()
    return np.geomspace(t_min, t_max, int(count)) if t_max > t_min else np.array([t_min])


def heat_kernel_signature(mesh: Mesh, *, times: ArrayLike | None = None, modes: int = 300,
                          harmonics: ManifoldHarmonics | None = None, scaled: bool = False, weights: str = "cotan",
                          mass: str = "voronoi") -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Heat kernel signature HKS(x, t) = k_t(x, x) = Σ_i e^{−λ_i t} φ_i(x)² at every vertex and time.

    J. Sun, M. Ovsjanikov, L. Guibas, "A concise and provably informative multi-scale signature
    based on heat diffusion", Computer Graphics Forum 28(5) (SGP 2009).  φ_i and λ_i are the
    M-orthonormal eigenpairs of :func:`manifold_harmonics`, the sum truncated at ``modes`` (the
    paper uses 300); small t sees local geometry (HKS ≈ 1/(4πt) + K/(12π), K the Gaussian
    curvature), large t the global shape.  The paper samples 100 times logarithmically over
    [4 ln 10 / λ_max, 4 ln 10 / λ_min] (:func:`heat_kernel_times`).

    Parameters
    ----------
    times : (T,) array, optional
        Diffusion times (in length² units); default :func:`heat_kernel_times` of the eigenvalues.
    modes : int, default 300
        Eigenpairs to compute (ignored when ``harmonics`` is given).
    harmonics : ManifoldHarmonics, optional
        A basis computed before.
    scaled : bool, default False
        Divide each time's column by its area-weighted integral Σ_x M_x HKS(x, t) = Σ_i e^{−λ_i t}
        (the heat trace), the normalisation the paper uses to compare shapes of different size.
    weights, mass
        As :func:`manifold_harmonics`.

    Returns
    -------
    signature : (V, T) array
        Zero rows at vertices without area.
    times : (T,) array
    """
    if harmonics is None:
        harmonics = manifold_harmonics(mesh, modes=modes, weights=weights, mass=mass)
    elif len(harmonics.areas) != mesh.n_vertices:
        raise ParameterError(f"harmonics were computed for {len(harmonics.areas)} vertices, "
                             f"the mesh has {mesh.n_vertices}")
    if times is None:
        times = heat_kernel_times(harmonics.eigenvalues)
    times = np.atleast_1d(np.asarray(times, dtype=np.float64))
    if times.ndim != 1 or len(times) == 0:
        raise ParameterError(f"times must be a non-empty 1-D array, got shape {times.shape}")
    for t in times:
        check_real("times", t, minimum=0.0, exclusive=True)
    decay = np.exp(-np.outer(np.maximum(harmonics.eigenvalues, 0.0), times))  # (k, T)
    signature = (harmonics.basis ** 2) @ decay
    if scaled:
        signature /= decay.sum(axis=0)
    return signature, times
