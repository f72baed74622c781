"""Spectral filtering of the coordinates: low-pass reconstruction (Karni & Gotsman 2000) and band gains.

With the manifold harmonics φ_i (M-orthonormal) and the coordinates x (V, 3), the transform is
c_i = φ_iᵀ M x and a filter with per-mode gains g_i gives

    x' = Σ_{i<k} g_i c_i φ_i                  (remainder="drop": the low-pass / compression form)
    x' = x + Σ_{i<k} (g_i − 1) c_i φ_i        (remainder="keep": only the k computed modes change)

The second form leaves the part of x outside the first k modes untouched, so a gain of 1 is the
identity and an enhancement of a band needs no more modes than the band's last.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field

from collections.abc import Callable, Iterable
from typing import SupportsIndex, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_real
from ..mesh import Mesh
from ._harmonics import ManifoldHarmonics, manifold_harmonics

__all__ = ["SpectralReport", "spectral_filter", "low_pass", "band_gains", "REMAINDERS"]

REMAINDERS = ("drop", "keep")


Gains = Union[ArrayLike, Callable[[NDArray[np.float64]], ArrayLike]]
"""Per-mode gains: one number, one per mode, or a function of the eigenvalues."""
Filtered = Union[Mesh, "tuple[Mesh, SpectralReport]"]
"""What a spectral filter returns: the mesh, or the mesh and its report when ``return_report=True``."""

@dataclass(frozen=True)
class SpectralReport:
    """What a spectral filter did (returned with the mesh when ``return_report=True``)."""

    filter: str
    modes: int
    """Eigenpairs used."""
    method: str
    """How they were found ("dense" or "sparse", see :func:`manifold_harmonics`)."""
    error: float
    """‖x' − x‖_M / ‖x − x̄‖_M: the change in the M-norm, relative to the coordinates about their
    area-weighted mean (for a low-pass filter, Karni & Gotsman's reconstruction error)."""
    max_displacement: float
    """Largest vertex displacement ‖x'_v − x_v‖, in units of the bounding-box diagonal."""
    seconds: float
    details: dict[str, object] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def spectral_filter(mesh: Mesh, *, gains: Gains, modes: int | None = None, remainder: str = "keep",
                    harmonics: ManifoldHarmonics | None = None, weights: str = "cotan", mass: str = "voronoi",
                    return_report: bool = False) -> Filtered:
    """Scale each manifold-harmonic coefficient of the coordinates by its gain: x' = Σ g_i c_i φ_i (+ remainder).

    The formula is in the module docstring; B. Vallet, B. Lévy, "Spectral geometry processing
    with manifold harmonics", Computer Graphics Forum 27(2) (Eurographics 2008), filter a mesh
    this way with a transfer function of the frequency ω_i = √λ_i.

    Parameters
    ----------
    gains : (k,) array, float, or callable
        g_i per mode, one number for all, or a function of the (k,) eigenvalues returning (k,) gains.
    modes : int, optional
        k, the eigenpairs to compute (default: ``len(gains)``, or 100 when ``gains`` is not an array).
        Ignored when ``harmonics`` is given.
    remainder : {"keep", "drop"}, default "keep"
        Keep the part of x outside the k modes (filters) or drop it (low-pass reconstruction).
    harmonics : ManifoldHarmonics, optional
        A basis computed before by :func:`manifold_harmonics` (for several filters on one mesh).
    weights, mass
        As :func:`manifold_harmonics`.
    return_report : bool, default False
        Also return a :class:`SpectralReport`.

    Returns
    -------
    Mesh, or (Mesh, SpectralReport)
    """
    return _filter(mesh, gains, modes=modes, remainder=remainder, harmonics=harmonics, weights=weights, mass=mass,
                   return_report=return_report, name="gains")


def low_pass(mesh: Mesh, *, modes: int = 100, harmonics: ManifoldHarmonics | None = None, weights: str = "cotan",
             mass: str = "voronoi", return_report: bool = False) -> Filtered:
    """Spectral low-pass reconstruction from the first ``modes`` manifold harmonics: x' = Σ_{i<k} c_i φ_i.

    Z. Karni, C. Gotsman, "Spectral compression of mesh geometry", SIGGRAPH 2000: the geometry
    is coded by its k lowest spectral coefficients c_i (3k numbers instead of 3V) and
    reconstructed by the inverse transform.  With the M-orthonormal basis of Vallet & Lévy
    (2008) the reconstruction is the M-orthogonal projection on the first k modes, so the error
    ‖x − x'‖²_M = ‖x‖²_M − Σ_{i<k} ‖c_i‖² falls monotonically with k and is zero with all modes.
    ``harmonics`` (more modes than ``modes``) is truncated, so one basis serves every k.

    Parameters as :func:`spectral_filter`; ``modes`` defaults to 100.
    """
    if harmonics is not None:
        modes = _check_truncation(modes, harmonics)
        harmonics = _truncated(harmonics, modes)
    return _filter(mesh, 1.0, modes=modes, remainder="drop", harmonics=harmonics, weights=weights, mass=mass,
                   return_report=return_report, name="low-pass")


def band_gains(eigenvalue_count: int, *, band: tuple[int, int], gain: float) -> np.ndarray:
    """(k,) gains: ``gain`` on the modes first..last of ``band`` (inclusive, 0-based), 1 elsewhere."""
    first, last = _check_band(band, eigenvalue_count)
    gain = check_real("gain", gain, minimum=-1e6, maximum=1e6)
    gains = np.ones(eigenvalue_count)
    gains[first:last + 1] = gain
    return gains


def _filter(mesh: Mesh, gains: Gains, *, modes: int | None, remainder: str, harmonics: ManifoldHarmonics | None,
            weights: str, mass: str, return_report: bool, name: str) -> Filtered:
    started = time.perf_counter()
    if remainder not in REMAINDERS:
        raise ParameterError(f"unknown remainder {remainder!r}; choose 'keep' or 'drop'")
    if harmonics is None:
        if modes is None:
            # np.ndim of a callable is 0: len is taken of a 1-D sequence only
            modes = len(gains) if np.ndim(gains) == 1 else 100  # type: ignore[arg-type]
        harmonics = manifold_harmonics(mesh, modes=modes, weights=weights, mass=mass)
    elif len(harmonics.areas) != mesh.n_vertices:
        raise ParameterError(f"harmonics were computed for {len(harmonics.areas)} vertices, "
                             f"the mesh has {mesh.n_vertices}")
    g = _gains(gains, harmonics)
    x = mesh.vertices
    c = harmonics.coefficients(x)
    if remainder == "keep":
        positions = x + harmonics.reconstruct((g - 1.0)[:, None] * c)
    else:
        positions = np.array(x)
        active = harmonics.areas > 0  # vertices without area have no coefficients: they stay
        positions[active] = harmonics.reconstruct(g[:, None] * c)[active]
    result = mesh.moved(positions)
    if not return_report:
        return result
    return result, _report(mesh, positions, harmonics, name, started, {"remainder": remainder})


def _check_band(band: Iterable[SupportsIndex | float], count: int) -> tuple[int, int]:
    try:
        first, last = (int(b) for b in band)
        exact = all(int(b) == b for b in band)
    except (TypeError, ValueError):
        raise ParameterError(f"band must be two mode numbers (first, last), got {band!r}") from None
    if not exact or not 0 <= first <= last < count:
        raise ParameterError(f"band must be modes (first, last) with 0 <= first <= last < {count} "
                             f"(the modes computed), got {tuple(band)}")
    return first, last


def _check_truncation(modes: int, harmonics: ManifoldHarmonics) -> int:
    if isinstance(modes, bool) or int(modes) != modes or not 1 <= modes <= harmonics.modes:
        raise ParameterError(f"modes must lie in 1..{harmonics.modes} (the modes of the given harmonics), got {modes!r}")
    return int(modes)


def _truncated(harmonics: ManifoldHarmonics, modes: int) -> ManifoldHarmonics:
    if modes == harmonics.modes:
        return harmonics
    return ManifoldHarmonics(eigenvalues=harmonics.eigenvalues[:modes], basis=harmonics.basis[:, :modes],
                             areas=harmonics.areas, weights=harmonics.weights, mass=harmonics.mass,
                             method=harmonics.method, seconds=harmonics.seconds, details=harmonics.details)


def _gains(gains: Gains, harmonics: ManifoldHarmonics) -> NDArray[np.float64]:
    k = harmonics.modes
    if callable(gains):
        gains = gains(harmonics.eigenvalues.copy())
    g = np.asarray(gains, dtype=np.float64)
    if g.ndim == 0:
        g = np.full(k, float(g))
    if g.shape != (k,):
        raise ParameterError(f"gains must be one number or one per mode ({k}), got shape {g.shape}")
    if not np.all(np.isfinite(g)):
        raise ParameterError("gains must be finite")
    return g




def _report(mesh: Mesh, positions: np.ndarray, harmonics: ManifoldHarmonics, name: str, started: float,
            details: dict[str, object]) -> SpectralReport:
    x, a = mesh.vertices, harmonics.areas
    centred = x - (a @ x) / max(a.sum(), 1e-300)
    scale = np.sqrt(np.einsum("i,ij,ij->", a, centred, centred))
    change = positions - x
    error = np.sqrt(np.einsum("i,ij,ij->", a, change, change))
    diagonal = mesh.bbox_diagonal
    moved = float(np.linalg.norm(change, axis=1).max()) if len(x) else 0.0
    return SpectralReport(filter=name, modes=harmonics.modes, method=harmonics.method,
                          error=float(error / scale) if scale > 0 else 0.0,
                          max_displacement=moved / diagonal if diagonal > 0 else 0.0,
                          seconds=time.perf_counter() - started, details=details)
