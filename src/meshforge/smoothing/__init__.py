"""Mesh smoothing and fairing: explicit Laplacian family, implicit, global least squares, bilateral.

Every smoother is a free function ``f(mesh, *, ...) -> Mesh`` with keyword-only parameters and
the papers' defaults; boundary vertices stay fixed unless ``boundary="smooth"`` or ``"along"``,
``keep`` pins any other vertices, and ``return_report=True`` also returns a
:class:`SmoothingReport` (iterations, volume before/after, parameters used).  Inputs are never
changed.  See docs/smoothing.md for the formulas, the defaults and measurements.

==========================================  =====================================================
function                                    method
==========================================  =====================================================
:func:`laplacian_smoothing`                 x ← x + λ U(x) (the umbrella operator)
:func:`taubin`                              λ|μ (Taubin 1995)
:func:`tangential_smoothing`                x ← x + λ (I − nnᵀ) U(x) (Botsch & Kobbelt 2004's relaxation)
:func:`hc_laplacian`                        HC (Vollmer, Mencl & Müller 1999)
:func:`pushback_smoothing`                  Laplacian step minus its 1-ring average (HC's simpler relative)
:func:`implicit_fairing`                    backward Euler + volume rescaling (Desbrun et al. 1999)
:func:`global_laplacian_smoothing`          least squares with barycenter/anchor rows (Ji et al. 2005)
:func:`bilateral_denoising`                 Fleishman, Drori & Cohen-Or 2003
:func:`fair`                                Δ^k x = 0 on given vertices (Liepa's U², order 2)
==========================================  =====================================================
"""

from collections.abc import Callable

from ._common import BOUNDARY_MODES, Smoothed, SmoothingReport
from .bilateral import bilateral_denoising
from .explicit import (
    hc_laplacian,
    laplacian_smoothing,
    pushback_smoothing,
    tangential_smoothing,
    taubin,
)
from .fairing import fair
from .global_ls import global_laplacian_smoothing
from .implicit import implicit_fairing

METHODS: dict[str, Callable[..., Smoothed]] = {
    "laplacian": laplacian_smoothing,
    "taubin": taubin,
    "tangential": tangential_smoothing,
    "hc": hc_laplacian,
    "pushback": pushback_smoothing,
    "implicit": implicit_fairing,
    "global": global_laplacian_smoothing,
    "bilateral": bilateral_denoising,
}
"""Smoother by the name the command line uses (``meshforge smooth --method``)."""

__all__ = [
    "BOUNDARY_MODES",
    "METHODS",
    "SmoothingReport",
    "laplacian_smoothing",
    "taubin",
    "tangential_smoothing",
    "hc_laplacian",
    "pushback_smoothing",
    "implicit_fairing",
    "global_laplacian_smoothing",
    "bilateral_denoising",
    "fair",
]
