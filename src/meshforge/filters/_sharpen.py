"""Sharpening: unsharp masking on any smoother, and spectral enhancement of a band of manifold harmonics.

Unsharp masking adds back, amplified, what a smoother removes: x' = x + s (x − S(x)).  With
S one explicit Laplacian step S = I − λK (K = I − D⁻¹W, eigenvalues k ∈ [0, 2]), sharpening is
the step I + sλK: a mode of frequency k grows by 1 + sλk, low frequencies stay.  It is undone
exactly by the implicit step (I + sλK)⁻¹ (:func:`meshforge.smoothing.implicit_fairing` with
uniform weights, time step sλ and no volume rescaling) and to second order by the explicit
Laplacian step with λ' = sλ: (I − sλK)(I + sλK) = I − (sλ)²K².

Spectral enhancement scales the manifold-harmonic coefficients of chosen modes and leaves every
other part of the shape untouched (:func:`meshforge.spectral.spectral_filter` with the
remainder kept); a gain g is undone exactly by the gain 1/g on the same basis.
"""

from __future__ import annotations

import dataclasses
import inspect
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Union, cast

from numpy.typing import ArrayLike

from ..errors import ParameterError, check_real
from ..mesh import Mesh

if TYPE_CHECKING:
    from ..smoothing import SmoothingReport
    from ..spectral import ManifoldHarmonics, SpectralReport

__all__ = ["sharpen", "spectral_sharpen", "MAX_STRENGTH", "MAX_GAIN"]

MAX_STRENGTH = 1_000.0
"""Largest ``strength`` accepted: past it the output is dominated by the amplified noise of rounding."""
MAX_GAIN = 1_000.0
"""Largest |gain| of :func:`spectral_sharpen`."""


def sharpen(mesh: Mesh, *, strength: float = 1.0, method: str = "laplacian", iterations: int = 1,
            weights: str = "uniform", boundary: str = "fixed", keep: ArrayLike | None = None,
            callback: Callable[[int], object] | None = None, return_report: bool = False,
            **smoothing_options: object) -> Union[Mesh, tuple[Mesh, SmoothingReport]]:
    """Unsharp masking: x' = x + s (x − S(x)), S a smoother of :mod:`meshforge.smoothing`.

    The technique of photographic unsharp masking applied to the vertex positions: the
    smoother's residual x − S(x) is the high-pass (detail) part of the shape, and adding it
    back s times amplifies the detail by 1 + s.  In Taubin's signal-processing view (G. Taubin,
    "A signal processing approach to fair surface design", SIGGRAPH 95) a mode of K = I − D⁻¹W
    with eigenvalue k is scaled by 1 + s(1 − f(k)), f the smoother's transfer function; for one
    Laplacian step f(k) = 1 − λk, so sharpening is x' = x + sλ K x, the inverse of smoothing to
    first order (see the module docstring for the exact inverse).

    Parameters
    ----------
    strength : float, default 1.0
        s ≥ 0 (at most :data:`MAX_STRENGTH`); 0 returns the input's positions.
    method : str, default "laplacian"
        The smoother S, a name of :data:`meshforge.smoothing.METHODS` ("laplacian", "taubin",
        "hc", "implicit", "bilateral" …).
    iterations : int, default 1
        Iterations of the smoother (the width of the mask: more iterations, coarser detail);
        "global" is not iterative and takes only 1.
    weights, boundary, keep, callback
        As the smoother's (``weights`` is not passed to "bilateral", ``callback`` not to
        "global"; "implicit" with "uniform" weights uses the umbrella operator).  Fixed boundary and kept vertices do not move.
    return_report : bool, default False
        Also return a :class:`~meshforge.smoothing.SmoothingReport` (``details`` hold the
        strength and the smoother's own details).
    **smoothing_options
        Other keywords of the smoother: ``lam`` (default 0.5 for Laplacian smoothing),
        ``mu``, ``alpha``, ``beta``, ``time_step`` …

    Returns
    -------
    Mesh, or (Mesh, SmoothingReport)
    """
    from ..smoothing import METHODS, SmoothingReport

    started = time.perf_counter()
    strength = check_real("strength", strength, minimum=0.0, maximum=MAX_STRENGTH)
    if method not in METHODS:
        raise ParameterError(f"unknown smoothing method {method!r} for sharpen; choose one of {', '.join(METHODS)}")
    smoother = METHODS[method]
    accepted = inspect.signature(smoother).parameters
    if "iterations" not in accepted and iterations != 1:
        raise ParameterError(f"iterations does not apply to sharpening with method={method!r} (it is not iterative)")
    options = {"boundary": boundary, "keep": keep, **smoothing_options}
    options.update({name: value for name, value in (("iterations", iterations), ("weights", weights),
                                                    ("callback", callback)) if name in accepted})
    unknown = sorted(name for name in options if name not in accepted)
    if unknown:
        raise ParameterError(f"{', '.join(unknown)} do{'es' if len(unknown) == 1 else ''} not apply to "
                             f"sharpening with method={method!r}")
    smoothed, smoothing_report = cast("tuple[Mesh, SmoothingReport]",  # what return_report=True returns
                                      smoother(mesh, return_report=True, **options))
    x = mesh.vertices
    positions = x + strength * (x - smoothed.vertices)
    result = smoothed.copy_with(vertices=positions)   # the smoother dropped the stale normals
    if not return_report:
        return result
    closed = smoothing_report.volume_before is not None
    report = SmoothingReport(
        method="sharpen", iterations=smoothing_report.iterations, moved_vertices=smoothing_report.moved_vertices,
        volume_before=float(mesh.volume) if closed else None, volume_after=float(result.volume) if closed else None,
        seconds=time.perf_counter() - started,
        details={"strength": strength, "smoothing": method, **smoothing_report.details})
    return result, report


def spectral_sharpen(mesh: Mesh, *, band: tuple[int, int] | None = None, gain: float = 2.0, modes: int = 100,
                     harmonics: ManifoldHarmonics | None = None, weights: str = "cotan", mass: str = "voronoi",
                     return_report: bool = False) -> Union[Mesh, tuple[Mesh, SpectralReport]]:
    """Spectral enhancement: the manifold-harmonic coefficients of the modes in ``band`` scaled by ``gain``.

    x' = x + (g − 1) Σ_{i ∈ band} c_i φ_i, with c_i = φ_iᵀ M x the coefficients of the
    coordinates on the M-orthonormal eigenvectors of −L φ = λ M φ (B. Vallet, B. Lévy,
    "Spectral geometry processing with manifold harmonics", Computer Graphics Forum 27(2),
    Eurographics 2008, whose filters amplify chosen frequency bands to exaggerate features).
    Modes outside the band, and the part of x beyond the computed modes, are unchanged.

    Parameters
    ----------
    band : (first, last), optional
        Mode numbers (0-based, inclusive).  Default: from ``modes // 4`` to ``modes − 1``, the
        upper three quarters of the computed spectrum (our choice: the shape's mid-scale
        features, above the few modes that carry its overall form).
    gain : float, default 2.0
        g; 1 is the identity, above 1 enhances, between 0 and 1 damps (|g| ≤ :data:`MAX_GAIN`).
    modes : int, default 100
        Eigenpairs to compute (ignored when ``harmonics`` is given).
    harmonics : ManifoldHarmonics, optional
        A basis from :func:`meshforge.spectral.manifold_harmonics`, reused.
    weights, mass, return_report
        As :func:`meshforge.spectral.spectral_filter`.

    Returns
    -------
    Mesh, or (Mesh, SpectralReport)
    """
    from ..spectral import band_gains, manifold_harmonics, spectral_filter

    gain = check_real("gain", gain, minimum=-MAX_GAIN, maximum=MAX_GAIN)
    if harmonics is None:
        harmonics = manifold_harmonics(mesh, modes=modes, weights=weights, mass=mass)
    count = harmonics.modes
    if band is None:
        band = (count // 4, count - 1)
    gains = band_gains(count, band=band, gain=gain)
    result = spectral_filter(mesh, gains=gains, remainder="keep", harmonics=harmonics, return_report=return_report)
    if not return_report:
        return result
    sharpened, report = cast("tuple[Mesh, SpectralReport]", result)  # what return_report=True returns
    details = {"band": [int(b) for b in band], "gain": gain, **report.details}
    return sharpened, dataclasses.replace(report, filter="enhance", details=details)
