"""Remeshing: isotropic (Botsch & Kobbelt 2004) and curvature-adaptive (Dunyach et al. 2013).

Both run the same loop — split long edges, collapse short ones, flip toward valence 6,
tangential relaxation, projection onto the input — on the editing core (:mod:`meshforge.editing`)
with sharp edges, corners and boundaries kept as features.  See ``docs/remeshing.md``.
"""

from ._isotropic import RemeshingResult, adaptive, isotropic

__all__ = ["isotropic", "adaptive", "RemeshingResult"]
