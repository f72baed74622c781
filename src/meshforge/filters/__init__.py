"""Mesh filters beside smoothing: sharpening (unsharp masking, spectral band enhancement).

See docs/spectral.md for sharpening.
"""

from ._sharpen import sharpen, spectral_sharpen

__all__ = [
    "sharpen",
    "spectral_sharpen",
]
