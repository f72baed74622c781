"""Bounding-volume hierarchy over the triangles of a mesh, with batched queries.

:class:`BVH` is built once per mesh (``BVH.of(mesh)``, cached) and answers arrays of queries,
each with one numba kernel.  One module per idea:

==================  ===========================================================================
``_build``          top-down binned-SAH build (Wald 2007), node boxes, the traversal stack
``_wide``           the 4-wide ray layout collapsed from the binary tree (Wald et al. 2008)
``_closest``        :meth:`BVH.closest_point`: exact point–triangle distance (Ericson 2005)
``_rays``           :meth:`BVH.ray_first_hit`, :meth:`BVH.ray_hit_count`, the crossings behind
                    :meth:`BVH.contains`: watertight tests with exact edge signs (Woop et al. 2013)
``_winding``        :meth:`BVH.winding_number`, :meth:`BVH.contains`: generalized winding numbers
                    (Jacobson et al. 2013) with the far-field expansion of Barill et al. 2018
``_occupancy``      the occupancy grid of :meth:`BVH.contains` on closed meshes: cells no
                    triangle's box reaches take their component's exact winding number
``_overlaps``       :meth:`BVH.overlapping_pairs`: intersecting triangle pairs, one tree or two
``_bvh``            the :class:`BVH` object that ties them together
==================  ===========================================================================

Everything is float64; the one exact predicate is the sign of the ray tests' 2-D edge
functions.  Each module states its tolerances: closest points are exact up to rounding; a ray
through a shared edge or vertex crosses the surface there exactly once, so ray parity and
:meth:`BVH.contains` on closed meshes are exact away from the surface; far-field winding
numbers (β = 2) differ from exact by at most ~1e-2; overlapping pairs are triangles within
``tolerance × bbox diagonal`` of each other, judged beyond the elements they share.

Every node covers a contiguous range of the reordered triangles, which the queries and the
winding-number moments use.  The ray kernels read a 4-wide copy: one 128-byte row per wide node
with its four children's float32 boxes (rounded outwards, structure of arrays) and references, in
pre-order; ``contains`` reads a binary one (one 64-byte row per internal node), which its
comparison-only axis rays walk faster, and its occupancy grid.  Each is made by the first query
that reads it (closest points, winding numbers and triangle pairs need none).  (A linear BVH, split at the highest differing Morton bit, built a little faster on
``skull.obj`` but answered closest-point queries ~12% slower; queries dominate.)
"""

from ._bvh import BVH, PARALLEL_THRESHOLD, RAY_PARALLEL_THRESHOLD

__all__ = ["BVH", "PARALLEL_THRESHOLD", "RAY_PARALLEL_THRESHOLD"]
