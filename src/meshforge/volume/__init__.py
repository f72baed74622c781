"""Volumes: voxelization, morphology, marching cubes and volumetric repair.

==================  ===========================================================================
``_voxelize``       :func:`voxelize`: parity count, ray stabbing, majority votes over 3 or 13
                    directions, generalized winding numbers; optional signed distances
``_morphology``     :func:`dilate`, :func:`erode`, :func:`closing`, :func:`opening` by exact
                    Euclidean distance maps; the 3×3×3 :func:`gaussian_filter`
``_marching``       :func:`marching_cubes`: welded, manifold, outward surfaces of a level set
``_tables``         the marching-cubes case table, derived from the cube
``_repair``         :func:`repair_volumetric` (Nooruddin & Turk 2003), :func:`isosurface`
``_grid``           the :class:`VoxelGrid` record and its ``.npz`` file
==================  ===========================================================================
"""

from ._grid import VoxelGrid, grid_frame
from ._marching import marching_cubes
from ._morphology import closing, dilate, erode, gaussian_filter, opening
from ._repair import VolumetricRepairResult, isosurface, repair_volumetric, surface_shell
from ._voxelize import DIRECTIONS, METHODS, voxelize

__all__ = ["VoxelGrid", "grid_frame", "voxelize", "METHODS", "DIRECTIONS", "dilate", "erode", "closing",
           "opening", "gaussian_filter", "marching_cubes", "isosurface", "repair_volumetric",
           "VolumetricRepairResult", "surface_shell"]
