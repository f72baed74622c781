"""Surface deformation by Laplacian editing: handles move, the surface follows with its detail.

>>> import meshforge as mf
>>> from meshforge import deformation
>>> edited = deformation.laplacian_edit(mesh, handles={12: (0.0, 0.1, 0.3)}, anchors=fixed, method="arap")
>>> deformer = deformation.Deformer(mesh, handles=[12], anchors=fixed, method="arap")   # factorise once …
>>> frames = [deformer.deform([p]) for p in path]                                        # … solve per position

- :func:`laplacian_edit` — naive δ-preservation, Sorkine et al. 2004's implicit similarity
  transforms (``"lse"``) and as-rigid-as-possible (``"arap"``, Sorkine & Alexa 2007);
- :class:`Deformer` — the same, factorised once for a handle and anchor set (interactive use);
- :func:`region_of_interest` — the vertices within k rings or a distance of the handles;
- :func:`detail_transfer` — move the high-pass detail (δ of a mesh minus δ of its smoothed
  base) onto another base of the same connectivity (coating, multiresolution editing);
- :func:`blend` — interpolate two same-connectivity shapes' δ, or solve a seam with each
  side's own δ;
- :func:`fair` — membrane / thin-plate filling by a zero right-hand side, L x = 0 or L² x = 0
  on chosen vertices (the one implementation, :func:`meshforge.smoothing.fair`).

Formulas, parameters and benchmarks: docs/deformation.md.
"""

from ..smoothing import fair
from ._constraints import region_of_interest
from ._editing import CONSTRAINTS, METHODS, DeformationReport, Deformer, laplacian_edit
from ._arap import ENERGIES
from ._transfer import blend, detail_transfer, local_frames

__all__ = ["CONSTRAINTS", "ENERGIES", "METHODS", "DeformationReport", "Deformer", "blend", "detail_transfer", "fair",
           "laplacian_edit", "local_frames", "region_of_interest"]
