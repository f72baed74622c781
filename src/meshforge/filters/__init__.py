"""Mesh filters beside smoothing: sharpening (unsharp masking, spectral band enhancement), and
polygon filters that change the topology: truncate every vertex, bevel (chamfer) edges.

>>> from meshforge import shapes, filters
>>> truncated_cube = filters.truncate(shapes.cube(), fraction=1 / (2 + 2 ** 0.5))
>>> beveled = filters.bevel(shapes.cube(), width=0.2)

Truncate and bevel take a manifold, consistently oriented polygon mesh and return a new polygon mesh that is
again manifold, consistently oriented, and closed when the input is, with the same Euler
characteristic.  See ``docs/filters.md`` for the constructions, parameters and benchmarks, and
``docs/spectral.md`` for sharpening.

==========================  ================================================================
``truncate``                cut every vertex at a fraction of its edges (Conway's t; a at 1/2)
``bevel``                   chamfer every edge, or those above a dihedral angle
``sharpen``                 unsharp masking x + s (x - S(x)) with any smoother
``spectral_sharpen``        scale the coefficients of a band of manifold harmonics
==========================  ================================================================
"""

from ._bevel import BevelReport, bevel
from ._sharpen import sharpen, spectral_sharpen
from ._truncate import truncate

__all__ = ["truncate", "bevel", "BevelReport", "sharpen", "spectral_sharpen"]
