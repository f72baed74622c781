"""Mesh → voxels: parity count, ray stabbing, majority votes and generalized winding numbers.

Along the three axes the rays through the voxel centres are scan-converted at once (one kernel,
no ray casting): every triangle is projected on the plane across the axis and each ray inside
its projection records the depth of the crossing.  A point exactly on a projected edge or
vertex belongs to exactly one of the triangles meeting there (the top-left rule of
rasterizers, with each edge's function evaluated in one canonical direction so neighbours get
exactly opposite values): a closed surface is crossed an even number of times by every ray.
Other directions (the ten diagonals of the 13-direction vote) cast rays from the voxel centres
with :meth:`BVH.ray_hit_count` and :meth:`BVH.ray_first_hit`; the winding number comes from
:meth:`BVH.winding_number`.  Work is done in slabs of planes: the largest arrays are the
uint8 vote grid and one slab of float64 queries.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._kernels import sort_range
from .._numba import kernel
from ..errors import ParameterError
from ..mesh import Mesh
from ._grid import VoxelGrid, grid_frame
from ._morphology import dilate

__all__ = ["voxelize", "surface_voxels", "METHODS", "DIRECTIONS"]

METHODS = ("winding", "parity", "stabbing")
DIRECTIONS = (1, 3, 13)
QUERY_CHUNK = 1 << 18
"""Voxel centres per BVH query batch (bounds the float64 working arrays)."""

# The 13 directions of the vote: the 3 axes, the 6 face diagonals, the 4 body diagonals.  The
# diagonals are turned by a small irrational amount so that their rays miss mesh edges that lie
# exactly on grid diagonals.
_DIAGONALS = np.array([[1, 1, 0], [1, -1, 0], [1, 0, 1], [1, 0, -1], [0, 1, 1], [0, 1, -1],
                       [1, 1, 1], [1, 1, -1], [1, -1, 1], [1, -1, -1]], np.float64)
_DIAGONALS = _DIAGONALS + 1e-4 * np.array([np.sqrt(2) - 1, np.sqrt(3) - 1.5, np.sqrt(5) - 2.2])


def voxelize(mesh: Mesh, *, voxel_size: float | None = None, resolution: int | None = None,
             method: str = "winding", directions: int = 3, padding: int = 2, bounds: ArrayLike | None = None,
             distance: bool = False, band: float = 3.0, progress: Callable[[int, int], object] | None = None) -> VoxelGrid:
    """Voxels whose centres lie inside the solid bounded by a triangle mesh.

    ``method``:

    - ``"winding"`` — inside where the generalized winding number
      w(q) = Σ_f Ω_f(q) / 4π has |w| > ½ (Jacobson, Kavan, Sorkine-Hornung 2013, "Robust
      inside-outside segmentation using generalized winding numbers"; far field of Barill et al.
      2018).  Robust to holes, double walls, flipped parts and self-intersections; cavities
      bounded by reversed inner shells stay empty.
    - ``"parity"`` — inside where an odd number of crossings precede the centre along a ray
      (parity count); exact for closed, self-intersection-free input, keeps cavities, but a
      double wall reads as empty and a hole streaks along its rays.
    - ``"stabbing"`` — inside between the first and the last crossing of a ray (ray stabbing);
      robust to double walls and (with a vote) holes, but fills cavities.

    Parity and stabbing are decided along ``directions`` rays per voxel and combined by majority
    vote (F. S. Nooruddin, G. Turk, "Simplification and Repair of Polygonal Models Using
    Volumetric Techniques", IEEE TVCG 9(2), 2003).

    Parameters
    ----------
    mesh : Mesh
        A mesh with any defects (polygons are triangulated).
    voxel_size : float, optional
        Edge of a voxel (length units).  Give this or ``resolution``.
    resolution : int, optional
        Voxels along the longest side of the bounding box (or of ``bounds``).
    method : {"winding", "parity", "stabbing"}, default "winding"
    directions : {1, 3, 13}, default 3
        Rays per voxel for parity and stabbing: +x only; the three axes; the axes, the six face
        diagonals and the four body diagonals.  A voxel is inside when more than half agree.
    padding : int, default 2
        Empty voxels added on every side of ``bounds``.
    bounds : (2, 3) array_like, optional
        Box the voxels cover (default: the mesh's bounding box).
    distance : bool, default False
        Also compute ``VoxelGrid.distance``: signed distances to the mesh surface (negative
        inside), exact (closest points on the BVH) within ``band`` voxels of the occupancy's
        boundary, clamped beyond.
    band : float, default 3.0
        Width of the exact band, in voxels.
    progress : callable, optional
        Called as ``progress(done, total)`` as the work advances.

    Returns
    -------
    VoxelGrid
    """
    if method not in METHODS:
        raise ParameterError(f"method must be one of {', '.join(METHODS)}, got {method!r}")
    if directions not in DIRECTIONS:
        raise ParameterError(f"directions must be 1, 3 or 13, got {directions!r}")
    if not (np.isfinite(band) and band > 0):
        raise ParameterError(f"band must be a positive number of voxels, got {band!r}")
    if not mesh.is_triangle_mesh:
        mesh = mesh.triangulate()
    triangles = mesh.triangles
    frame = mesh.bounds if bounds is None else bounds
    if bounds is None and mesh.n_faces == 0:
        raise ParameterError("the mesh has no faces: nothing to voxelize (give bounds= for an empty grid)")
    origin, h, shape = grid_frame(frame, voxel_size=voxel_size, resolution=resolution, padding=padding)
    report: Callable[[int, int], object] = progress or (lambda done, total: None)
    if method == "winding":
        occupancy = _winding(mesh, origin, h, shape, report)
    else:
        votes = np.zeros(shape, np.uint8)
        units = (mesh.vertices - origin) / h
        for axis in range(min(directions, 3)):
            _scan_axis(units, triangles, shape, axis, method == "parity", votes)
            report(axis + 1, directions)
        if directions == 13:
            _vote_rays(mesh, origin, h, shape, method == "parity", votes, report)
        occupancy = votes > directions // 2
        del votes
    grid = VoxelGrid(occupancy, origin, h, method=method, details={"directions": directions})
    if distance:
        grid = VoxelGrid(occupancy, origin, h, _signed_distance(mesh, grid, band), float(band), method,
                         grid.details)
    return grid


# ---------------------------------------------------------------------- winding numbers
BLOCK = 4
"""Edge (in voxels) of the blocks whose winding numbers are interpolated when no surface is near."""


def _winding(mesh: Mesh, origin: NDArray[np.float64], h: float, shape: tuple[int, ...], report: Callable[[int, int], object]) -> NDArray[np.bool_]:
    """|w| > ½ at every voxel centre.  w is harmonic off the surface, so in blocks of BLOCK³
    voxels that no part of the surface comes near it is interpolated (trilinearly) from the
    block corners; it is evaluated exactly in the blocks the surface touches and wherever the
    interpolated value is within 0.2 of ½ (near the rims of holes).  About a tenth of the
    centres are evaluated on a closed scan at 128³."""
    from scipy import ndimage

    from ..geometry.spatial import BVH

    bvh = BVH.of(mesh)
    s = BLOCK
    nx, ny, nz = shape
    blocks = tuple(-(-n // s) for n in shape)
    near = surface_voxels(mesh, origin, h, shape)
    # a block interpolates over the closed cube [s·b, s·(b + 1)]³: it is touched when a surface
    # voxel lies in that cube, i.e. in its own voxels or in the first plane of a next block
    near = ndimage.maximum_filter(near.view(np.uint8), size=2, origin=-1, mode="constant").view(bool)
    padded = np.zeros(tuple(b * s for b in blocks), bool)
    padded[:nx, :ny, :nz] = near
    touched = cast("NDArray[np.bool_]",  # numpy types any(axis=...) as maybe a scalar
                   padded.reshape(blocks[0], s, blocks[1], s, blocks[2], s).any(axis=(1, 3, 5)))
    del padded, near
    lattice = np.stack(np.meshgrid(*(np.arange(b + 1) * s for b in blocks), indexing="ij"), axis=-1)
    corners = bvh.winding_number(lattice.reshape(-1, 3) * h + origin).reshape(lattice.shape[:3])
    occupancy = np.zeros(shape, bool)
    jj, kk = np.meshgrid(np.arange(ny), np.arange(nz), indexing="ij")
    planes = max(s, (QUERY_CHUNK // (ny * nz)) // s * s)
    for start in range(0, nx, planes):
        stop = min(nx, start + planes)
        ii = np.arange(start, stop)[:, None, None]
        exact = touched[ii // s, jj[None] // s, kk[None] // s]
        far = np.flatnonzero(~exact)
        index = np.stack(np.unravel_index(far, exact.shape), axis=0).astype(np.float64)
        index[0] += start
        winding = np.empty(exact.shape)
        flat = winding.reshape(-1)
        flat[far] = ndimage.map_coordinates(corners, index / s, order=1)
        exact.reshape(-1)[far] = np.abs(np.abs(flat[far]) - 0.5) < 0.2
        pick = np.flatnonzero(exact)
        if len(pick):
            i, j, k = np.unravel_index(pick, exact.shape)
            points = np.stack([i + start, j, k], axis=1) * h + origin
            flat[pick] = bvh.winding_number(points)
        occupancy[start:stop] = np.abs(winding) > 0.5
        report(stop, nx)
    return occupancy


def surface_voxels(mesh: Mesh, origin: NDArray[np.float64], h: float, shape: tuple[int, ...]) -> NDArray[np.bool_]:
    """Voxels holding a point of the surface or a 6-neighbour of one (samples ≤ h/4 apart)."""
    from scipy import ndimage

    from ..geometry.distance import sample_surface

    marked = np.zeros(shape, bool)
    limit = np.array(shape) - 1
    count = int(np.ceil(16.0 * mesh.area / h ** 2))
    for start in range(0, count, QUERY_CHUNK):
        points, _ = sample_surface(mesh, count=min(QUERY_CHUNK, count - start), seed=start)
        index = np.clip(np.rint((points - origin) / h).astype(np.int64), 0, limit)
        marked[index[:, 0], index[:, 1], index[:, 2]] = True
    index = np.clip(np.rint((mesh.vertices - origin) / h).astype(np.int64), 0, limit)
    marked[index[:, 0], index[:, 1], index[:, 2]] = True
    dilated: NDArray[np.bool_] = ndimage.binary_dilation(marked)  # scipy: Any to mypy
    return dilated


# ---------------------------------------------------------------------- rays along the axes
def _scan_axis(units: NDArray[np.float64], triangles: NDArray[np.int32], shape: tuple[int, ...], axis: int, parity: bool, votes: NDArray[np.uint8]) -> None:
    """Add this axis's inside verdicts (0/1 per voxel) to ``votes``."""
    b, c = (axis + 1) % 3, (axis + 2) % 3
    n_b, n_c = shape[b], shape[c]
    plane = np.ascontiguousarray(units[:, [b, c, axis]])
    tris = np.ascontiguousarray(triangles, dtype=np.int32)
    counts = np.zeros(n_b * n_c, np.int64)
    _crossings(plane, tris, int(n_b), int(n_c), counts, np.zeros(0), np.zeros(0, np.int64), False)
    offsets = np.zeros(n_b * n_c + 1, np.int64)
    np.cumsum(counts, out=offsets[1:])
    depths = np.empty(int(offsets[-1]))
    _crossings(plane, tris, int(n_b), int(n_c), counts, depths, offsets, True)
    _fill_rays(depths, offsets, np.int64(axis), parity, votes)


@kernel
def _crossings(plane: NDArray[np.float64], triangles: NDArray[np.int32], n_b: int, n_c: int, counts: NDArray[np.int64], depths: NDArray[np.float64], offsets: NDArray[np.int64],
               fill: bool) -> None:
    """Scan-convert every triangle onto the rays through the integer points of the (b, c)
    plane; count the crossings per ray (``fill`` False) or write their depths (``fill`` True)."""
    if fill:
        for r in range(counts.shape[0]):
            counts[r] = 0
    for f in range(triangles.shape[0]):
        i0, i1, i2 = triangles[f, 0], triangles[f, 1], triangles[f, 2]
        x0, y0 = plane[i0, 0], plane[i0, 1]
        x1, y1 = plane[i1, 0], plane[i1, 1]
        x2, y2 = plane[i2, 0], plane[i2, 1]
        area = (x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0)
        if area == 0.0 or area != area:
            continue  # seen edge-on: it crosses no ray
        sign = 1.0 if area > 0 else -1.0
        lo_b = max(int(np.ceil(min(x0, x1, x2))), 0)
        hi_b = min(int(np.floor(max(x0, x1, x2))), n_b - 1)
        lo_c = max(int(np.ceil(min(y0, y1, y2))), 0)
        hi_c = min(int(np.floor(max(y0, y1, y2))), n_c - 1)
        for jb in range(lo_b, hi_b + 1):
            for kc in range(lo_c, hi_c + 1):
                px, py = float(jb), float(kc)
                w0 = sign * _edge_function(x1, y1, x2, y2, px, py)
                w1 = sign * _edge_function(x2, y2, x0, y0, px, py)
                w2 = sign * _edge_function(x0, y0, x1, y1, px, py)
                if not (_covers(w0, x1, y1, x2, y2, sign) and _covers(w1, x2, y2, x0, y0, sign)
                        and _covers(w2, x0, y0, x1, y1, sign)):
                    continue
                ray = jb * n_c + kc
                if fill:
                    total = w0 + w1 + w2
                    depths[offsets[ray] + counts[ray]] = (w0 * plane[i0, 2] + w1 * plane[i1, 2]
                                                          + w2 * plane[i2, 2]) / total
                counts[ray] += 1


@kernel(inner=True)
def _edge_function(ax: float, ay: float, bx: float, by: float, px: float, py: float) -> float:
    """cross(b − a, p − a), evaluated from the lexicographically smaller end so that the same
    edge traversed the other way gives exactly the opposite value."""
    if ax < bx or (ax == bx and ay < by):
        return (bx - ax) * (py - ay) - (by - ay) * (px - ax)
    return -((ax - bx) * (py - by) - (ay - by) * (px - bx))


@kernel(inner=True)
def _covers(w: float, ax: float, ay: float, bx: float, by: float, sign: float) -> bool:
    """Inside of the edge a → b of a counter-clockwise (after ``sign``) triangle: w > 0, or w = 0
    on a top-left edge (exactly one of two triangles sharing the edge takes the point)."""
    if w > 0.0:
        return True
    if w < 0.0:
        return False
    dx, dy = sign * (bx - ax), sign * (by - ay)
    return dy > 0.0 or (dy == 0.0 and dx < 0.0)


@kernel
def _fill_rays(depths: NDArray[np.float64], offsets: NDArray[np.int64], axis: np.int64, parity: bool, votes: NDArray[np.uint8]) -> None:
    """Sort each ray's crossings and add 1 to the votes of the voxels it finds inside."""
    shape = votes.shape
    n_a = shape[axis]
    n_c = shape[(axis + 2) % 3]
    for ray in range(offsets.shape[0] - 1):
        start, stop = offsets[ray], offsets[ray + 1]
        n = stop - start
        if n < 2 and not (parity and n == 1):
            continue
        sort_range(depths, start, stop)  # a ray has few crossings
        jb, kc = ray // n_c, ray % n_c
        if parity:
            for p in range(start, stop, 2):
                first = _first_voxel(depths[p], n_a)
                last = _first_voxel(depths[p + 1], n_a) if p + 1 < stop else n_a
                for t in range(first, last):
                    _add_vote(votes, axis, t, jb, kc)
        else:
            first = _first_voxel(depths[start], n_a)
            last = _first_voxel(depths[stop - 1], n_a)
            for t in range(first, last):
                _add_vote(votes, axis, t, jb, kc)


@kernel(inner=True)
def _first_voxel(depth: float, n: int) -> int:
    """The first voxel centre at or after ``depth`` (centres at integers), clamped to [0, n]."""
    return min(max(int(np.ceil(depth)), 0), n)


@kernel(inner=True)
def _add_vote(votes: NDArray[np.uint8], axis: np.int64, t: int, jb: int, kc: int) -> None:
    if axis == 0:
        votes[t, jb, kc] += 1
    elif axis == 1:
        votes[kc, t, jb] += 1
    else:
        votes[jb, kc, t] += 1


# ---------------------------------------------------------------------- diagonal rays
def _vote_rays(mesh: Mesh, origin: NDArray[np.float64], h: float, shape: tuple[int, ...], parity: bool, votes: NDArray[np.uint8],
               report: Callable[[int, int], object]) -> None:
    from ..geometry.spatial import BVH

    bvh = BVH.of(mesh)
    flat = votes.reshape(-1)
    total = flat.size
    ny, nz = shape[1], shape[2]
    for d, direction in enumerate(_DIAGONALS):
        for start in range(0, total, QUERY_CHUNK):
            index = np.arange(start, min(total, start + QUERY_CHUNK))
            points = np.stack([index // (ny * nz), index // nz % ny, index % nz], axis=1) * h + origin
            rays = np.broadcast_to(direction, points.shape)
            if parity:
                inside = bvh.ray_hit_count(points, rays) % 2 == 1
            else:
                inside = np.isfinite(bvh.ray_first_hit(points, rays)[0])
                inside &= np.isfinite(bvh.ray_first_hit(points, -rays)[0])
            flat[index] += inside
        report(3 + d + 1, 13)


# ---------------------------------------------------------------------- signed distances
def _signed_distance(mesh: Mesh, grid: VoxelGrid, band: float) -> NDArray[np.float32]:
    from ..geometry.spatial import BVH

    occupancy = grid.occupancy
    surface = occupancy ^ ~dilate(~occupancy, 1.0)  # inside voxels with an outside 6-neighbour
    surface |= occupancy ^ dilate(occupancy, 1.0)  # and the outside voxels facing them
    near = dilate(surface, band)
    distance = np.full(grid.shape, band * grid.voxel_size, np.float32)
    index = np.flatnonzero(near)
    bvh = BVH.of(mesh)
    flat = distance.reshape(-1)
    ny, nz = grid.shape[1], grid.shape[2]
    for start in range(0, len(index), QUERY_CHUNK):
        part = index[start:start + QUERY_CHUNK]
        points = np.stack([part // (ny * nz), part // nz % ny, part % nz], axis=1) * grid.voxel_size + grid.origin
        flat[part] = np.minimum(bvh.closest_point(points)[0], band * grid.voxel_size)
    distance[occupancy] *= -1.0
    return distance
