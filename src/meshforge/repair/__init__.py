"""Model repair: a clean, manifold, oriented face list from whatever a file held; holes and
self-intersections.

>>> import meshforge as mf
>>> from meshforge import repair
>>> fixed, report = repair.repair(mf.load("part.stl"))      # clean → split_nonmanifold → orient
>>> cut, split = repair.split_nonmanifold(mesh)              # cut into an oriented 2-manifold
>>> repair.weld(cut, split)                                  # … and back: equals mesh

- :func:`clean` — merge duplicate vertices (exact or within a distance), drop degenerate,
  duplicate faces and unreferenced vertices;
- :func:`split_nonmanifold` — cut non-manifold (and inconsistent) edges and give every fan of a
  vertex its own vertex, without moving or dropping anything (Guéziec et al. 2001, the cut);
- :func:`weld` — merge the copies again;
- :func:`repair` — the three steps above plus :func:`meshforge.orientation.orient`;
- :func:`holes` — the boundary loops, with their size and whether they are an open surface's border;
- :func:`fill_holes` — Liepa's triangulate, refine and fair (Liepa 2003), with
  :func:`minimum_weight_triangulation` the (max dihedral, area) programme it starts from;
- :func:`self_intersections` — the face pairs that cross; :func:`remove_self_intersections` cuts
  them out and fills the holes.

Every function returns a new mesh and a report record with ``to_dict()``; inputs are never
changed.  Definitions, parameters and the benchmarks: docs/repair.md, docs/holes.md.
"""

from ._clean import CleanReport, clean
from ._holes import FillResult, Hole, fill_holes, holes
from ._repair import RepairReport, repair
from ._self_intersections import SelfIntersectionResult, remove_self_intersections, self_intersections
from ._split import SplitReport, split_nonmanifold, weld
from ._triangulation import minimum_weight_triangulation

__all__ = ["CleanReport", "FillResult", "Hole", "RepairReport", "SplitReport", "clean", "fill_holes", "holes",
           "minimum_weight_triangulation", "remove_self_intersections", "repair", "SelfIntersectionResult",
           "self_intersections", "split_nonmanifold", "weld"]
