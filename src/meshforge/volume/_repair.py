"""Volumetric repair: voxelize → morphology → marching cubes → smoothing → simplification."""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

from collections.abc import Callable
from typing import cast

import numpy as np

from ..errors import ParameterError
from ..mesh import Mesh
from ._grid import VoxelGrid
from ._marching import marching_cubes
from ._morphology import closing, dilate, gaussian_filter, opening
from ._voxelize import voxelize

__all__ = ["repair_volumetric", "VolumetricRepairResult", "isosurface", "DEFAULT_RESOLUTION"]

SHELL = 0.75
"""Default shell radius (voxels)."""

SHELL_CLEARANCE = 2.0
"""The shell is added only farther than this (voxels) from the voxelized solid."""

MAX_RADIUS = 64
"""Largest closing, opening or shell radius, in voxels."""

DEFAULT_RESOLUTION = 128
"""Voxels along the longest side when neither voxel_size nor resolution is given."""


@dataclass(frozen=True)
class VolumetricRepairResult:
    """What :func:`repair_volumetric` did and how far the result lies from the input."""

    voxel_size: float
    grid_shape: tuple[int, ...]
    method: str
    filled_voxels: int
    marching_cubes_faces: int
    faces: int
    closed: bool
    manifold: bool
    hausdorff_input_to_result: float
    """Largest distance from the input surface (area samples and vertices) to the result."""
    hausdorff_result_to_input: float
    """Largest distance from the result to the input (large where holes were capped)."""
    hausdorff: float
    """The symmetric Hausdorff distance (the larger of the two)."""
    seconds: float

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def repair_volumetric(mesh: Mesh, *, voxel_size: float | None = None, resolution: int | None = None,
                      method: str = "winding", close: float = 1.0, open: float = 0.0,
                      shell: float | None = None, filter: bool = True, target_faces: int | None = None,
                      smoothing_iterations: int = 10, measure: bool = True,
                      progress: Callable[[str, int, int], object] | None = None
                      ) -> tuple[Mesh, VolumetricRepairResult]:
    """A watertight, manifold, outward-oriented surface of the solid a damaged mesh bounds.

    The steps of F. S. Nooruddin, G. Turk, "Simplification and Repair of Polygonal Models Using
    Volumetric Techniques", IEEE TVCG 9(2):191–205, 2003: (1) voxelize (:func:`voxelize`, by
    default with generalized winding numbers, |w| > ½); (2) morphology on the distance map:
    closing by ``close`` voxels then opening by ``open`` voxels; (3) the 3×3×3 Gaussian filter
    and marching cubes at level ½ (everywhere manifold by construction); (4) Taubin λ|μ
    smoothing of the voxel staircase (G. Taubin, SIGGRAPH 95); (5) quadric-error decimation back
    to ``target_faces`` (M. Garland, P. Heckbert, SIGGRAPH 97), stopping before a collapse
    whose quadric error exceeds half a voxel.  Smoothing comes before the
    decimation so that the quadrics see the surface, not the stairs.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh with any defects (holes, double walls, self-intersections, flipped
        parts, non-manifold edges).  Polygons are triangulated first.
    voxel_size : float, optional
        Voxel edge in length units.  Default: the longest side / ``resolution``.
    resolution : int, optional
        Voxels along the longest side (default 128 when ``voxel_size`` is not given).
    method : {"winding", "parity", "stabbing"}, default "winding"
        How voxels are classified (see :func:`voxelize`; parity and stabbing vote over 3 axes).
    close, open : float, default 1.0, 0.0
        Radii of the closing and the opening, in voxels (0 skips the step).
    shell : float, optional
        Also fill the voxels within ``shell`` voxels of the input surface that lie more than
        two voxels from the voxelized solid, so that open sheets (single range scans) and parts
        thinner than a voxel become thin solids and every part of the input lies within about
        ``shell + 1`` voxels of the result, without thickening the walls of the solid.
        Default 0.75 (it adds nothing to a solid whose parts are all thicker than a voxel).
    filter : bool, default True
        The 3×3×3 Gaussian filter before marching cubes (it moves the surface, never changes
        which voxel centres are inside: see :func:`isosurface`).
    target_faces : int, optional
        Faces of the result; default the input's face count (no decimation when the marching-
        cubes surface already has fewer).
    smoothing_iterations : int, default 10
        Taubin iterations (0 skips smoothing).
    measure : bool, default True
        Measure the Hausdorff distances (Metro sampling, :func:`surface_distance`).
    progress : callable, optional
        Called as ``progress(step_name, done, total)``.

    Returns
    -------
    (Mesh, VolumetricRepairResult)
    """
    from ..decimation import decimate
    from ..smoothing import taubin

    start = time.perf_counter()
    for name, value in (("close", close), ("open", open), ("shell", 0.0 if shell is None else shell)):
        if not (np.isfinite(value) and 0 <= value <= MAX_RADIUS):
            raise ParameterError(f"{name} must be a radius in voxels in [0, {MAX_RADIUS}], got {value!r}")
    if target_faces is not None and not (isinstance(target_faces, (int, np.integer)) and target_faces >= 4):
        raise ParameterError(f"target_faces must be an integer >= 4, got {target_faces!r}")
    if not (isinstance(smoothing_iterations, (int, np.integer)) and smoothing_iterations >= 0):
        raise ParameterError(f"smoothing_iterations must be a non-negative integer, got {smoothing_iterations!r}")
    if voxel_size is None and resolution is None:
        resolution = DEFAULT_RESOLUTION
    if not mesh.is_triangle_mesh:
        mesh = mesh.triangulate()
    if mesh.n_faces == 0:
        raise ParameterError("the mesh has no faces: there is no solid to repair")
    report = progress or (lambda step, done, total: None)
    padding = int(np.ceil(max(close, shell or 0.0))) + 3
    grid = voxelize(mesh, voxel_size=voxel_size, resolution=resolution, method=method, padding=padding,
                    progress=lambda done, total: report("voxelize", done, total))
    occupancy = grid.occupancy
    if shell is None:
        shell = SHELL
    if shell > 0:  # only where no solid is near: the shell must not thicken the solid's walls
        extra = surface_shell(mesh, grid, shell) & ~dilate(occupancy, SHELL_CLEARANCE)
        occupancy = occupancy | extra
        del extra

    if close > 0:
        occupancy = closing(occupancy, close)
    if open > 0:
        occupancy = opening(occupancy, open)
    report("morphology", 1, 1)
    solid = VoxelGrid(occupancy, grid.origin, grid.voxel_size, method=grid.method)
    surface = isosurface(solid, filter=filter, progress=lambda done, total: report("marching cubes", done, total))
    if surface.n_faces == 0:
        raise ParameterError(f"the voxelized solid is empty at voxel size {grid.voxel_size:g}: use a smaller "
                             f"voxel_size, a larger shell, or method='stabbing'")
    mc_faces = surface.n_faces
    if smoothing_iterations:
        surface = cast(Mesh, taubin(surface, iterations=int(smoothing_iterations)))  # no report asked for
        report("smoothing", 1, 1)
    target = int(target_faces if target_faces is not None else mesh.n_faces)
    if surface.n_faces > target:
        surface, _ = decimate(surface, target_faces=target, max_error=0.5 * grid.voxel_size,
                              progress=lambda faces: report("decimate", max(0, surface.n_faces - faces),
                                                            surface.n_faces - target))
    from ..analysis import analyze

    topology = analyze(surface)
    forward = backward = float("nan")
    if measure:
        from ..geometry.distance import surface_distance

        distances = surface_distance(mesh, surface)
        assert distances.b_to_a is not None  # a symmetric measure
        forward, backward = distances.a_to_b.hausdorff, distances.b_to_a.hausdorff
    result = VolumetricRepairResult(
        voxel_size=grid.voxel_size, grid_shape=grid.shape, method=grid.method, filled_voxels=int(occupancy.sum()),
        marching_cubes_faces=mc_faces, faces=surface.n_faces, closed=topology.closed, manifold=topology.manifold,
        hausdorff_input_to_result=forward, hausdorff_result_to_input=backward, hausdorff=max(forward, backward),
        seconds=time.perf_counter() - start)
    return surface, result


def isosurface(grid: VoxelGrid, *, level: float | None = None, filter: bool = True,
               progress: Callable[[int, int], object] | None = None) -> Mesh:
    """The surface of a :class:`VoxelGrid` by marching cubes, in world coordinates.

    With signed distances (``grid.distance``) the surface is their zero set (``level``,
    default 0); otherwise it is the level ``level`` (default ½) of the occupancy, after the
    3×3×3 Gaussian filter unless ``filter=False`` (then a staircase through voxel-face centres).
    The filtered values are clamped to [9/16, 1] at occupied centres and to [0, 7/16] at empty
    ones: the filter rounds the stairs but never changes which centres are inside, so parts one
    voxel thin survive (unclamped, a one-voxel wall peaks at ½ and vanishes).
    The grid is padded by one empty voxel so the surface is closed.
    """
    if grid.distance is not None:
        values = np.pad(grid.distance, 1,  # a grid with distances has its band
                        constant_values=np.float32(grid.band * grid.voxel_size))  # type: ignore[operator]
        return marching_cubes(values, level=0.0 if level is None else level, inside="below",
                              origin=grid.origin - grid.voxel_size, voxel_size=grid.voxel_size, progress=progress)
    occupancy = np.pad(grid.occupancy, 1)
    if filter:
        values = gaussian_filter(occupancy)
        np.maximum(values, np.float32(9 / 16), out=values, where=occupancy)
        np.minimum(values, np.float32(7 / 16), out=values, where=~occupancy)
    else:
        values = occupancy.astype(np.float32)
    return marching_cubes(values, level=0.5 if level is None else level, inside="above",
                          origin=grid.origin - grid.voxel_size, voxel_size=grid.voxel_size, progress=progress)


def surface_shell(mesh: Mesh, grid: VoxelGrid, radius: float) -> np.ndarray:
    """Voxels whose centre lies within ``radius`` voxels of the mesh surface (exact distances
    from the BVH, evaluated on the voxels near the surface samples)."""
    from ..geometry.spatial import BVH
    from ._voxelize import QUERY_CHUNK, surface_voxels

    h = grid.voxel_size
    candidates = dilate(surface_voxels(mesh, grid.origin, h, grid.shape), float(np.ceil(radius)))
    shell = np.zeros(grid.shape, bool)
    index = np.flatnonzero(candidates)
    bvh = BVH.of(mesh)
    for start in range(0, len(index), QUERY_CHUNK):
        part = index[start:start + QUERY_CHUNK]
        points = np.stack(np.unravel_index(part, grid.shape), axis=1) * h + grid.origin
        shell.reshape(-1)[part] = bvh.closest_point(points)[0] <= radius * h
    return shell



