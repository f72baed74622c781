"""Marching cubes on a regular grid of samples (Lorensen & Cline 1987), slab by slab.

:func:`marching_cubes` turns the level set ``values == level`` of a 3-D array into a welded,
closed (where the level set does not leave the grid), manifold and outward-oriented triangle
mesh in world coordinates.  The case table (``_tables``) resolves ambiguous faces by keeping
inside corners apart, the same way in both cells sharing the face, so the surface has no holes
and no edge with more than two triangles.

The grid is walked in slabs of planes along the first axis: each slab's kernel numbers the
surface vertices on its edges, interpolates them linearly and emits the triangles, and hands
the vertex numbers of its last plane to the next slab.  Memory is the slab's values in float32
plus three int32 edge-number planes per slab plane, never the whole grid in float64.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._numba import kernel
from ..errors import ParameterError
from ..mesh import Mesh
from ._tables import EDGE_AXIS, EDGE_BASE, cell_tables

__all__ = ["marching_cubes"]

SLAB_VOXELS = 1 << 23
"""About this many samples per slab (bounds the working memory: ~64 MB per slab)."""


def marching_cubes(values: ArrayLike, *, level: float = 0.0, inside: str = "below",
                   origin: ArrayLike = (0.0, 0.0, 0.0), voxel_size: float = 1.0,
                   progress: Callable[[int, int], object] | None = None) -> Mesh:
    """Triangulate the iso-surface ``values == level`` of a 3-D grid of samples.

    A cell (eight neighbouring samples) whose corners are not all on one side holds a piece of
    surface; its vertices sit on the cell edges that change side, at the linear interpolation
    t = (level − v₀) / (v₁ − v₀).  W. E. Lorensen, H. E. Cline, "Marching cubes: A high
    resolution 3D surface construction algorithm", SIGGRAPH 87; ambiguous faces are resolved
    consistently (G. M. Nielson, B. Hamann, "The asymptotic decider: resolving the ambiguity
    in marching cubes", Visualization 91), so the output has no holes and no non-manifold edge.

    Parameters
    ----------
    values : (nx, ny, nz) array_like
        The samples; sample ``[i, j, k]`` sits at ``origin + voxel_size · (i, j, k)``.
        Booleans and integers are read as numbers (an occupancy grid: ``level=0.5``,
        ``inside="above"``).
    level : float, default 0.0
        The iso-value.
    inside : {"below", "above"}, default "below"
        Which side is the solid: ``"below"`` for signed distances (negative inside),
        ``"above"`` for occupancy or density.  Triangles face from inside to outside.
    origin : (3,) array_like, default (0, 0, 0)
        World position of sample ``[0, 0, 0]``.
    voxel_size : float, default 1.0
        Spacing of the samples (the same on the three axes).
    progress : callable, optional
        Called as ``progress(planes_done, planes)`` after each slab.

    Returns
    -------
    Mesh
        Vertices shared between neighbouring cells (welded); a sample exactly at ``level``
        counts as outside, so vertices may coincide with samples but triangles never share
        indices twice.  Empty when the level set misses the grid.
    """
    values = np.asarray(values)
    if values.ndim != 3 or min(values.shape) < 2:
        raise ParameterError(f"values must be a 3-D array with at least 2 samples per axis, got shape {values.shape}")
    if inside not in ("below", "above"):
        raise ParameterError(f"inside must be 'below' or 'above', got {inside!r}")
    if not (np.isfinite(level) and abs(level) <= float(np.finfo(np.float32).max)):
        raise ParameterError(f"level must be a finite float32 value (the samples are float32), got {level}")
    if not (np.isfinite(voxel_size) and voxel_size > 0):
        raise ParameterError(f"voxel_size must be positive, got {voxel_size}")
    origin = np.asarray(origin, np.float64).reshape(3)
    counts, edges = cell_tables()
    nx, ny, nz = values.shape
    planes = max(2, SLAB_VOXELS // max(ny * nz, 1))
    carry_y = np.full((ny - 1, nz), -1, np.int32)
    carry_z = np.full((ny, nz - 1), -1, np.int32)
    vertex_parts: list[NDArray[np.float64]] = []
    triangle_parts: list[NDArray[np.int32]] = []
    n_vertices = 0
    start = 0
    while start < nx - 1:
        stop = min(nx, start + planes)
        slab = np.ascontiguousarray(values[start:stop], dtype=np.float32)
        if not np.isfinite(slab).all():
            raise ParameterError("values hold NaN or infinite samples")
        verts, tris, carry_y, carry_z = _march_slab(
            slab, np.float32(level), inside == "below", start == 0, carry_y, carry_z, np.int64(n_vertices),
            np.float64(start), counts, edges, EDGE_AXIS, EDGE_BASE)
        if n_vertices + len(verts) > np.iinfo(np.int32).max:
            raise ParameterError("the surface has more than 2^31 vertices: use a coarser grid")
        n_vertices += len(verts)
        vertex_parts.append(verts)
        triangle_parts.append(tris)
        start = stop - 1
        if progress is not None:
            progress(start, nx - 1)
    vertices = np.concatenate(vertex_parts) if vertex_parts else np.zeros((0, 3))
    triangles = np.concatenate(triangle_parts) if triangle_parts else np.zeros((0, 3), np.int32)
    vertices *= float(voxel_size)
    vertices += origin
    return Mesh(vertices, triangles)


@kernel
def _march_slab(values: NDArray[np.float32], level: np.float32, below: bool, first: bool, carry_y: NDArray[np.int32], carry_z: NDArray[np.int32],
                vertex_base: np.int64, i_offset: float, counts: NDArray[np.int32], edges: NDArray[np.int32], edge_axis: NDArray[np.int32],
                edge_base: NDArray[np.int32]) -> tuple[NDArray[np.float64], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """One slab: vertices on its sign-changing edges (numbered from ``vertex_base``; plane 0
    comes numbered in ``carry_*`` unless ``first``), then the triangles of its cells."""
    m, ny, nz = values.shape
    inside = np.empty((m, ny, nz), np.bool_)
    for i in range(m):
        for j in range(ny):
            for k in range(nz):
                inside[i, j, k] = values[i, j, k] < level if below else values[i, j, k] > level
    xid = np.full((max(m - 1, 0), ny, nz), -1, np.int32)
    yid = np.full((m, ny - 1, nz), -1, np.int32)
    zid = np.full((m, ny, nz - 1), -1, np.int32)
    if not first:
        yid[0] = carry_y
        zid[0] = carry_z
    n = 0
    for i in range(m):
        for j in range(ny):
            for k in range(nz):
                here = inside[i, j, k]
                if i + 1 < m and here != inside[i + 1, j, k]:
                    xid[i, j, k] = n
                    n += 1
                if i == 0 and not first:
                    continue
                if j + 1 < ny and here != inside[i, j + 1, k]:
                    yid[i, j, k] = n
                    n += 1
                if k + 1 < nz and here != inside[i, j, k + 1]:
                    zid[i, j, k] = n
                    n += 1
    vertices = np.empty((n, 3))
    for i in range(m):
        for j in range(ny):
            for k in range(nz):
                v0 = values[i, j, k]
                if i + 1 < m and xid[i, j, k] >= 0:
                    slot = xid[i, j, k]
                    vertices[slot, 0] = i_offset + i + _fraction(v0, values[i + 1, j, k], level)
                    vertices[slot, 1] = j
                    vertices[slot, 2] = k
                    xid[i, j, k] += vertex_base
                if i == 0 and not first:
                    continue
                if j + 1 < ny and yid[i, j, k] >= 0:
                    slot = yid[i, j, k]
                    vertices[slot, 0] = i_offset + i
                    vertices[slot, 1] = j + _fraction(v0, values[i, j + 1, k], level)
                    vertices[slot, 2] = k
                    yid[i, j, k] += vertex_base
                if k + 1 < nz and zid[i, j, k] >= 0:
                    slot = zid[i, j, k]
                    vertices[slot, 0] = i_offset + i
                    vertices[slot, 1] = j
                    vertices[slot, 2] = k + _fraction(v0, values[i, j, k + 1], level)
                    zid[i, j, k] += vertex_base
    n_triangles = 0
    for i in range(m - 1):
        for j in range(ny - 1):
            for k in range(nz - 1):
                n_triangles += counts[_case(inside, i, j, k)]
    triangles = np.empty((n_triangles, 3), np.int32)
    t = 0
    for i in range(m - 1):
        for j in range(ny - 1):
            for k in range(nz - 1):
                case = _case(inside, i, j, k)
                for r in range(counts[case]):
                    for s in range(3):
                        e = edges[case, r, s]
                        a = edge_axis[e]
                        bi = i + edge_base[e, 0]
                        bj = j + edge_base[e, 1]
                        bk = k + edge_base[e, 2]
                        if a == 0:
                            triangles[t, s] = xid[bi, bj, bk]
                        elif a == 1:
                            triangles[t, s] = yid[bi, bj, bk]
                        else:
                            triangles[t, s] = zid[bi, bj, bk]
                    t += 1
    return vertices, triangles, yid[m - 1].copy(), zid[m - 1].copy()


@kernel(inner=True)
def _case(inside: NDArray[np.bool_], i: int, j: int, k: int) -> int:
    case = 0
    for c in range(8):
        if inside[i + (c & 1), j + (c >> 1 & 1), k + (c >> 2 & 1)]:
            case |= 1 << c
    return case


@kernel(inner=True)
def _fraction(v0: float, v1: float, level: np.float32) -> float:
    t = (level - v0) / (v1 - v0)
    return min(max(t, 0.0), 1.0)  # type: ignore[return-value]  # a float32 to numba, compared with floats
