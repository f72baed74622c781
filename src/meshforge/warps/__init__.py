"""Warps: affine maps (rotate, scale, translate, mirror), Barr's twist, taper and bend, and free-form deformation.

>>> import meshforge as mf
>>> from meshforge import shapes, warps
>>> bar = shapes.cylinder()
>>> twisted = warps.twist(bar, angle=90, axis="z")
>>> bent = warps.bend(bar, angle=60, axis="z", toward="x")
>>> lattice = warps.FFDLattice.around(bar, degree=(2, 2, 2))
>>> bulged = warps.ffd(bar, lattice.displaced(0.0))

Every warp is a per-vertex map x ↦ F(x) evaluated on all vertices at once (numpy); the faces
are kept, normal attributes follow the inverse transpose of the map's Jacobian, and a map that
reverses orientation (a mirror, a negative scale) reverses every face so that outward normals
stay outward.  A zero amount (twist, taper, bend by 0; an undisplaced lattice) is the identity.

==========================  ================================================================
``affine``                  x ↦ A x + b (3 x 3, 3 x 4 or 4 x 4 matrix)
``rotate``                  Rodrigues rotation about an axis through a centre
``scale``                   uniform or per-axis scale about a centre
``translate``               x ↦ x + b
``mirror``                  Householder reflection in a plane
``twist``                   Barr 1984: cross-sections turned by θ = k (z − z₀)
``taper``                   Barr 1984: cross-sections scaled by r = 1 + a (z − z₀)
``bend``                    Barr 1984: a region bent into a circular arc, rigid beyond it
``FFDLattice``, ``ffd``     Sederberg & Parry 1986: trivariate Bernstein lattice
``apply_point_map``         any map with its Jacobian: positions, normals, tangents, orientation
==========================  ================================================================

See ``docs/warps.md`` for the formulas, parameters, defaults and benchmarks.
"""

from ._affine import affine, mirror, rotate, rotation_matrix, scale, translate
from ._apply import PointMap, apply_point_map
from ._barr import bend, taper, twist
from ._ffd import FFDLattice, ffd

__all__ = ["affine", "rotate", "scale", "translate", "mirror", "rotation_matrix", "twist", "taper", "bend",
           "FFDLattice", "ffd", "apply_point_map", "PointMap"]
