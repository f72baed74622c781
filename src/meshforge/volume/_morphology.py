"""Morphology on occupancy grids by exact Euclidean distance maps.

A dilation by a ball of radius r keeps every voxel within r of the set; an erosion keeps the
voxels farther than r from its complement; closing = erosion ∘ dilation fills gaps and holes
narrower than about 2r, opening = dilation ∘ erosion removes parts thinner than about 2r
(Nooruddin & Turk 2003 run them on a distance map rather than by repeated 3×3×3 steps).  The
distances are scipy.ndimage's exact Euclidean distance transform (Maurer, Qi, Raghavan 2003).
It keeps a float64 map and its feature indices, so the grid goes through it in slabs along the
first axis, each with ``ceil(r)`` planes of overlap: a voxel within r of the set sees that
part of the set inside its slab, so every slab's verdict is exact.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError

__all__ = ["dilate", "erode", "closing", "opening", "gaussian_filter"]

SLAB_VOXELS = 1 << 22
"""About this many voxels per distance-transform slab (~170 MB of scipy's working arrays)."""


def dilate(occupancy: np.ndarray, radius: float) -> np.ndarray:
    """Voxels whose centre lies within ``radius`` voxels (Euclidean) of an occupied centre."""
    occupancy = _check(occupancy, radius)
    if radius == 0 or not occupancy.any():
        return occupancy.copy()
    from scipy import ndimage

    out = np.empty_like(occupancy)
    halo = int(math.ceil(radius))
    nx = occupancy.shape[0]
    planes = max(1, SLAB_VOXELS // max(occupancy[0].size, 1))
    for start in range(0, nx, planes):
        stop = min(nx, start + planes)
        lo, hi = max(0, start - halo), min(nx, stop + halo)
        block = occupancy[lo:hi]
        if block.any():
            # distance from each voxel to the nearest occupied one (the zeros of ~block)
            far = ndimage.distance_transform_edt(~block)
            out[start:stop] = far[start - lo:stop - lo] <= radius
        else:
            out[start:stop] = False
    return out


def erode(occupancy: np.ndarray, radius: float) -> np.ndarray:
    """Voxels farther than ``radius`` voxels from every empty centre (the grid's outside counts as empty)."""
    occupancy = _check(occupancy, radius)
    padded = np.pad(occupancy, 1)  # beyond the grid is outside
    return ~dilate(~padded, radius)[1:-1, 1:-1, 1:-1]


def closing(occupancy: np.ndarray, radius: float) -> np.ndarray:
    """Dilation then erosion by a ball of ``radius`` voxels: fills gaps narrower than ~2·radius."""
    return erode(dilate(occupancy, radius), radius)


def opening(occupancy: np.ndarray, radius: float) -> np.ndarray:
    """Erosion then dilation by a ball of ``radius`` voxels: removes parts thinner than ~2·radius."""
    return dilate(erode(occupancy, radius), radius)


def gaussian_filter(occupancy: np.ndarray) -> np.ndarray:
    """The 3×3×3 binomial (Gaussian, σ² = ½) filter of an occupancy grid, as float32 in [0, 1].

    Weights (1, 2, 1)/4 along each axis; the level ½ of the result runs through the middle of
    the voxel faces between occupied and empty voxels on flat walls, and rounds off the
    staircase corners (Nooruddin & Turk filter the volume this way before marching cubes).
    """
    from scipy import ndimage

    values = np.asarray(occupancy, np.float32)
    weights = np.array([0.25, 0.5, 0.25], np.float32)
    for axis in range(3):
        values = ndimage.correlate1d(values, weights, axis=axis, mode="constant")
    return values


def _check(values: ArrayLike, radius: float) -> NDArray[np.bool_]:
    occupancy = np.asarray(values, bool)
    if occupancy.ndim != 3:
        raise ParameterError(f"occupancy must be a 3-D array, got shape {occupancy.shape}")
    if not (np.isfinite(radius) and radius >= 0):
        raise ParameterError(f"radius must be a non-negative number of voxels, got {radius!r}")
    return occupancy
