"""Spectral mesh processing: manifold harmonics, low-pass filtering and compression, heat kernel signature.

The eigenfunctions of the Laplace-Beltrami operator are the Fourier basis of a surface.  On a
mesh they are the eigenvectors of the generalised problem −L φ = λ M φ (L the cotangent
Laplacian, M the lumped mass matrix), M-orthonormal (Vallet & Lévy 2008).  Projecting the
coordinates on the first k of them compresses and low-pass filters the shape (Karni & Gotsman
2000); scaling chosen bands of coefficients enhances detail
(:func:`meshforge.filters.spectral_sharpen`); the heat kernel built from them gives a
multi-scale descriptor (Sun, Ovsjanikov & Guibas 2009).  See docs/spectral.md.

==========================================  =====================================================
function                                    what
==========================================  =====================================================
:func:`manifold_harmonics`                  the k smallest eigenpairs (:class:`ManifoldHarmonics`)
:func:`low_pass`                            reconstruction from the first k modes (a Mesh)
:func:`spectral_filter`                     any per-mode gains g_i (a Mesh)
:func:`band_gains`                          gains for one band of modes
:func:`heat_kernel_signature`               HKS(x, t) at every vertex and time
==========================================  =====================================================
"""

from ._descriptors import heat_kernel_signature, heat_kernel_times
from ._filters import REMAINDERS, SpectralReport, band_gains, low_pass, spectral_filter
from ._harmonics import (
    DENSE_LIMIT,
    MASSES,
    MAX_BASIS_ENTRIES,
    METHODS,
    OPERATORS,
    ManifoldHarmonics,
    manifold_harmonics,
    spectral_operators,
)

__all__ = [
    "DENSE_LIMIT",
    "MASSES",
    "MAX_BASIS_ENTRIES",
    "METHODS",
    "OPERATORS",
    "REMAINDERS",
    "ManifoldHarmonics",
    "SpectralReport",
    "band_gains",
    "heat_kernel_signature",
    "heat_kernel_times",
    "low_pass",
    "manifold_harmonics",
    "spectral_filter",
    "spectral_operators",
]
