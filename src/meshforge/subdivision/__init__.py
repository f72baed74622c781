"""Subdivision surfaces: Loop, Catmull-Clark, Doo-Sabin, √3, butterfly and more, with boundaries, creases and limit positions.

>>> import meshforge as mf
>>> from meshforge import shapes, subdivision
>>> smooth = subdivision.catmull_clark(mf.data.load("spot_control"), levels=2)
>>> fine, S = subdivision.loop(shapes.icosahedron(), levels=3, return_matrix=True)

Every scheme is a free function taking a :class:`~meshforge.Mesh` and keyword-only parameters
with the papers' defaults; it returns a new mesh (the input is never changed) and, with
``return_matrix=True``, the sparse subdivision matrix ``S`` (``new = S @ old``, the product of
the per-level matrices).  Float vertex attributes go through the same masks, corner attributes
(face-varying UVs) through the linear rule inside each face, face attributes are copied.

==========================  ================================================================
``loop``                    Loop 1987 (triangles; Loop's or Warren's β; creases; boundaries)
``loop_limit``              positions on the Loop limit surface (limit masks)
``catmull_clark``           Catmull & Clark 1978 (any polygons → quads; creases; boundaries)
``catmull_clark_limit``     positions on the Catmull-Clark limit surface
``doo_sabin``               Doo & Sabin 1978 (dual; n-gon weights; Chaikin boundary)
``sqrt3``                   Kobbelt 2000 √3 (face points, relaxation, flips; ternary boundary)
``butterfly``               modified butterfly, Zorin et al. 1996 (interpolating)
``midpoint``                linear 1-to-4 (triangles) or linear quad split (polygons)
``tri_to_quad``             one Catmull-Clark split without smoothing
``quad_to_tri``             diagonal split or centre fan
``phong``                   Phong tessellation, Boubekeur & Alexa 2008
``chaikin``, ``four_point`` curve schemes (open polylines and closed polygons)
==========================  ================================================================

See ``docs/subdivision.md`` for masks, rules, defaults, citations and benchmarks.
"""

from collections.abc import Callable
from typing import Any

from ..mesh import Mesh
from .butterfly import butterfly
from .catmull_clark import catmull_clark, catmull_clark_limit
from .curves import chaikin, four_point
from .doo_sabin import doo_sabin
from .linear import midpoint, quad_to_tri, tri_to_quad
from .loop import loop, loop_limit
from .phong import phong
from .sqrt3 import sqrt3

SCHEMES: dict[str, Callable[..., Mesh | tuple[Mesh, Any]]] = {
    "loop": loop,
    "catmull-clark": catmull_clark,
    "doo-sabin": doo_sabin,
    "sqrt3": sqrt3,
    "butterfly": butterfly,
    "midpoint": midpoint,
    "phong": phong,
}
"""Surface schemes by their command-line name (``meshforge subdivide --scheme``)."""

__all__ = [
    "loop",
    "loop_limit",
    "catmull_clark",
    "catmull_clark_limit",
    "doo_sabin",
    "sqrt3",
    "butterfly",
    "midpoint",
    "tri_to_quad",
    "quad_to_tri",
    "phong",
    "chaikin",
    "four_point",
    "SCHEMES",
]
