"""The :class:`VoxelGrid` record: occupancy (and optionally signed distances) on a regular grid."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import os
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import MeshIOError, ParameterError

__all__ = ["VoxelGrid", "grid_frame"]


@dataclass(frozen=True)
class VoxelGrid:
    """Voxels of a solid: ``occupancy[i, j, k]`` is True when the centre
    ``origin + voxel_size · (i, j, k)`` is inside.

    ``distance`` (optional, float32, same shape) is the signed distance from each centre to the
    surface that was voxelized, negative inside, exact within ``band`` voxels of the surface and
    clamped to ±``band · voxel_size`` beyond.  ``method`` names how the occupancy was decided.
    """

    occupancy: NDArray[np.bool_]
    origin: NDArray[np.float64]
    voxel_size: float
    distance: NDArray[np.float32] | None = None
    band: float | None = None
    method: str = ""
    details: dict[str, object] = field(default_factory=dict, compare=False)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.occupancy.shape

    @property
    def filled(self) -> int:
        """Number of occupied voxels."""
        return int(np.count_nonzero(self.occupancy))

    @property
    def volume(self) -> float:
        """Occupied voxels × voxel volume."""
        return self.filled * self.voxel_size ** 3

    @property
    def transform(self) -> np.ndarray:
        """(4, 4) matrix taking voxel indices (i, j, k, 1) to world coordinates."""
        matrix = np.eye(4)
        matrix[:3, :3] *= self.voxel_size
        matrix[:3, 3] = self.origin
        return matrix

    def centres(self, index: slice | int = slice(None)) -> NDArray[np.float64]:
        """World positions of the voxel centres of the planes ``index`` along the first axis, (M, 3)."""
        nx, ny, nz = self.shape
        i = np.arange(nx)[index]
        i = np.atleast_1d(i)
        grid = np.stack(np.meshgrid(i, np.arange(ny), np.arange(nz), indexing="ij"), axis=-1).reshape(-1, 3)
        centres: NDArray[np.float64] = self.origin + self.voxel_size * grid
        return centres

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the grid as ``.npz``: the occupancy bit-packed (one bit per voxel), the frame, the
        distances (float32) when present.  Written atomically."""
        from ..io import atomic_write

        arrays: dict[str, NDArray[Any] | np.generic] = {"occupancy_bits": np.packbits(self.occupancy, axis=None), "shape": np.array(self.shape),
                  "origin": np.asarray(self.origin, np.float64), "voxel_size": np.float64(self.voxel_size),
                  "method": np.array(self.method)}
        if self.distance is not None:
            arrays["distance"] = self.distance.astype(np.float32)
            arrays["band"] = np.float64(self.band)
        with atomic_write(path) as stream:
            np.savez_compressed(stream, **arrays)  # type: ignore[arg-type]  # the stub types **kwds as allow_pickle

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> VoxelGrid:
        """Read a grid written by :meth:`save`."""
        try:
            data = np.load(path, allow_pickle=False)
        except (ValueError, OSError, EOFError) as error:
            raise MeshIOError(path, f"not a meshforge voxel grid (.npz): {error}") from None
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise MeshIOError(path, "not a meshforge voxel grid: a .npy array, not an .npz archive")
        with data:
            try:
                shape = tuple(int(n) for n in data["shape"])
                if len(shape) != 3 or min(shape) < 1:
                    raise ValueError(f"bad shape {shape}")
                bits = np.unpackbits(data["occupancy_bits"], count=int(np.prod(shape)))
                occupancy = bits.astype(bool).reshape(shape)
                distance = data["distance"] if "distance" in data else None
                band = float(data["band"]) if "band" in data else None
                origin = np.asarray(data["origin"], np.float64).reshape(3)
                voxel_size = float(data["voxel_size"])
                method = str(data["method"]) if "method" in data else ""
            except (KeyError, ValueError, TypeError) as error:
                raise MeshIOError(path, f"not a meshforge voxel grid (.npz with occupancy_bits, shape, origin, "
                                        f"voxel_size): {error}") from None
        if not (np.isfinite(voxel_size) and voxel_size > 0 and np.isfinite(origin).all()):
            raise MeshIOError(path, f"bad grid frame: origin {origin.tolist()}, voxel size {voxel_size}")
        if distance is not None and distance.shape != shape:
            raise MeshIOError(path, f"distance shape {distance.shape} differs from the grid's {shape}")
        return cls(occupancy, origin, voxel_size, distance, band, method)


def grid_frame(bounds: ArrayLike, *, voxel_size: float | None = None, resolution: int | None = None,
               padding: int = 2) -> tuple[NDArray[np.float64], float, tuple[int, ...]]:
    """``(origin, voxel_size, shape)`` of a grid of cubic voxels covering ``bounds`` (2, 3).

    With ``resolution`` N the longest side of the box holds N voxels; with ``voxel_size`` h the
    box is cut into voxels of side h.  The voxels are centred on the box and ``padding`` empty
    voxels are added on every side (room for a closing and for a closed marching-cubes surface).
    """
    bounds = np.asarray(bounds, np.float64)
    if bounds.shape != (2, 3) or not np.isfinite(bounds).all() or (bounds[1] < bounds[0]).any():
        raise ParameterError(f"bounds must be finite [[xmin, ymin, zmin], [xmax, ymax, zmax]], got {bounds.tolist()}")
    if (voxel_size is None) == (resolution is None):
        raise ParameterError("give one of voxel_size (a length) and resolution (voxels along the longest side)")
    if not (isinstance(padding, (int, np.integer)) and 0 <= padding <= 1024):
        raise ParameterError(f"padding must be an integer in [0, 1024] (voxels), got {padding!r}")
    extent = bounds[1] - bounds[0]
    if resolution is not None:
        if not (isinstance(resolution, (int, np.integer)) and 1 <= resolution <= 4096):
            raise ParameterError(f"resolution must be an integer in [1, 4096], got {resolution!r}")
        longest = float(extent.max())
        voxel_size = longest / resolution if longest > 0 else 1.0
    assert voxel_size is not None  # given, or set from resolution above
    voxel_size = float(voxel_size)
    if not (math.isfinite(voxel_size) and voxel_size > 0):
        raise ParameterError(f"voxel_size must be a positive length, got {voxel_size}")
    longest = float(extent.max())
    if longest > 0 and voxel_size > 1000 * longest:
        raise ParameterError(f"voxel_size {voxel_size:g} is more than 1000 times the longest side {longest:g} of the "
                             f"box: choose a voxel size below {longest:g}")
    cells = np.maximum(np.ceil(extent / voxel_size - 1e-9).astype(np.int64), 1)
    shape = cells + 2 * padding
    if int(np.prod(shape)) > 4096 ** 3 or shape.max() > 8192:
        raise ParameterError(f"voxel_size {voxel_size:g} gives a {tuple(int(n) for n in shape)} grid: too many "
                             f"voxels; use a larger voxel_size or a smaller resolution")
    centre = 0.5 * (bounds[0] + bounds[1])
    origin = centre - 0.5 * voxel_size * (shape - 1)
    return origin, voxel_size, tuple(int(n) for n in shape)
