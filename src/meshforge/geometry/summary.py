"""Summary geometry of a mesh: area, volume, bounding box, edge lengths, zero-area faces."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..mesh import Mesh

__all__ = ["GeometrySummary", "geometry_summary"]


@dataclass(frozen=True)
class GeometrySummary:
    area: float
    volume: float | None
    bbox_min: tuple[float, ...]  # (x, y, z)
    bbox_max: tuple[float, ...]
    bbox_diagonal: float
    edge_length_min: float
    edge_length_mean: float
    edge_length_max: float
    edge_length_std: float
    zero_area_faces: int

    def to_dict(self) -> dict[str, object]:
        return asdict(self)


def geometry_summary(mesh: Mesh, *, closed: bool) -> GeometrySummary:
    """Area, volume (only when ``closed``: for open meshes a volume means nothing), bounding box,
    edge-length statistics and the number of faces with zero area (relative tolerance 1e-12 of
    the squared bounding-box diagonal)."""
    lengths = mesh.edge_lengths[mesh.edges[:, 0] != mesh.edges[:, 1]] if mesh.n_faces else np.zeros(0)
    stats = (
        (float(lengths.min()), float(lengths.mean()), float(lengths.max()), float(lengths.std()))
        if len(lengths) else (0.0, 0.0, 0.0, 0.0)
    )
    tolerance = 1e-12 * max(mesh.bbox_diagonal, np.finfo(float).tiny) ** 2
    low, high = mesh.bounds
    return GeometrySummary(
        area=mesh.area,
        volume=mesh.volume if closed else None,
        bbox_min=tuple(float(x) for x in low),
        bbox_max=tuple(float(x) for x in high),
        bbox_diagonal=mesh.bbox_diagonal,
        edge_length_min=stats[0],
        edge_length_mean=stats[1],
        edge_length_max=stats[2],
        edge_length_std=stats[3],
        zero_area_faces=int(np.count_nonzero(mesh.face_areas <= tolerance)),
    )
