"""Distance between two surfaces, measured as Metro does (Cignoni, Rocchini, Scopigno 1998).

Mesh A is sampled (area-uniform random points, plus its vertices), each sample's distance to
surface B is found exactly with B's :class:`~meshforge.geometry.spatial.BVH`, and the samples
are reduced to the maximum (the one-sided Hausdorff distance e(A, B)), the mean and the RMS:

    e(A, B) = max_{p ∈ A} d(p, B),   mean = (1/|A|) ∫_A d(p, B) dA,   RMS = sqrt((1/|A|) ∫_A d² dA).

The integrals are estimated by the area-uniform samples only (vertices are not area-uniform and
would bias them); vertices feed the maximum only, where they catch the usual worst places
(corners, the tips of a simplified mesh).  Sampling can only under-estimate the Hausdorff
distance, by at most about one sample spacing.

The symmetric figures combine both directions over the union of the two surfaces:
Hausdorff = max(e(A, B), e(B, A)); mean = (|A| mean_AB + |B| mean_BA) / (|A| + |B|);
RMS = sqrt((|A| RMS_AB² + |B| RMS_BA²) / (|A| + |B|)), i.e. the integrals over A ∪ B.
Relative figures divide by the bounding-box diagonal of A (the PyMeshLab/Metro convention).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Callable, Union

import numpy as np
from numpy.typing import NDArray

from ..mesh import Mesh
from .spatial import BVH
from ..errors import ParameterError

MAX_SAMPLES = 1 << 28
"""The most area-uniform samples one direction takes (points, faces, distances and the random draws: about 14 GiB)."""

__all__ = ["DirectedDistance", "DistanceReport", "sample_surface", "surface_distance", "METRO_SAMPLES_PER_FACE"]

METRO_SAMPLES_PER_FACE = 10
"""Metro's default total sample count is "approx. 10× the face number"."""

DistanceFunction = Callable[[np.ndarray], np.ndarray]
_CHUNK = 1 << 20


@dataclass(frozen=True)
class DirectedDistance:
    """Distance figures of one direction (or of both combined): absolute, and relative to the diagonal."""

    hausdorff: float
    mean: float
    rms: float
    hausdorff_relative: float
    mean_relative: float
    rms_relative: float
    samples: int
    """Area-uniform samples (they give the mean and RMS)."""
    vertex_samples: int
    """Vertices sampled in addition (they count for the Hausdorff distance only)."""
    area: float
    """Area of the sampled surface."""

    def to_dict(self) -> dict[str, float | int]:
        return asdict(self)


@dataclass(frozen=True)
class DistanceReport:
    """Metro figures between surfaces A and B.

    ``a_to_b`` samples A and measures the distance to B; ``b_to_a`` the reverse and
    ``symmetric`` both combined (both ``None`` for a one-sided measure).  ``diagonal`` is the
    bounding-box diagonal of A that the relative figures divide by.
    """

    a_to_b: DirectedDistance
    b_to_a: DirectedDistance | None
    symmetric: DirectedDistance | None
    diagonal: float

    @property
    def overall(self) -> DirectedDistance:
        """The symmetric figures when measured, else A → B."""
        return self.symmetric if self.symmetric is not None else self.a_to_b

    def to_dict(self) -> dict[str, object]:
        return {
            "diagonal": self.diagonal,
            "a_to_b": self.a_to_b.to_dict(),
            "b_to_a": None if self.b_to_a is None else self.b_to_a.to_dict(),
            "symmetric": None if self.symmetric is None else self.symmetric.to_dict(),
        }


def sample_surface(mesh: Mesh, *, count: int | None = None, density: float | None = None,
                   seed: int = 0) -> tuple[NDArray[np.float64], NDArray[np.int32]]:
    """Area-uniform random points on a triangle mesh.

    A face is drawn with probability A_f / Σ A, then a point uniformly in it:
    p = (1 − √r₁) a + √r₁ (1 − r₂) b + √r₁ r₂ c with r₁, r₂ uniform in [0, 1) (Osada et al. 2002).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.
    count : int, optional
        Number of points.  Default: ``density × area`` when ``density`` is given, else
        10 × the number of faces (Metro's default).
    density : float, optional
        Points per unit area (Metro's ``-a``); ignored when ``count`` is given.
    seed : int, default 0
        Seed of the random generator: the same seed gives the same points.

    Returns
    -------
    points : (count, 3) float64
    face_ids : (count,) int32
        The face each point lies on.  Both are empty for a mesh without area.
    """
    triangles = mesh.triangles
    areas = mesh.face_areas
    total = float(areas.sum()) if len(areas) else 0.0
    if count is None:
        count = math.ceil(density * total) if density is not None else METRO_SAMPLES_PER_FACE * len(triangles)
    count = int(count)
    if not 0 <= count <= MAX_SAMPLES:
        raise ParameterError(f"the sample count must be in 0..{MAX_SAMPLES:,} (about {MAX_SAMPLES * 56 >> 30} GiB of "
                             f"points and distances), got {count:,}; pass fewer samples or a smaller density")
    if int(seed) != seed or seed < 0:
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    if count == 0 or not total > 0:
        return np.zeros((0, 3)), np.zeros(0, np.int32)
    rng = np.random.default_rng(seed)
    cumulative = np.cumsum(areas)
    faces = np.searchsorted(cumulative, rng.random(count) * cumulative[-1], side="right")
    faces = np.minimum(faces, len(areas) - 1).astype(np.int32)
    r1 = np.sqrt(rng.random(count))
    r2 = rng.random(count)
    corners = triangles[faces]
    points = (1.0 - r1)[:, None] * mesh.vertices[corners[:, 0]]
    points += (r1 * (1.0 - r2))[:, None] * mesh.vertices[corners[:, 1]]
    points += (r1 * r2)[:, None] * mesh.vertices[corners[:, 2]]
    return points, faces


def surface_distance(
    a: Mesh,
    b: Union[Mesh, DistanceFunction],
    *,
    samples: int | None = None,
    include_vertices: bool = True,
    symmetric: bool = True,
    seed: int = 0,
) -> DistanceReport:
    """Metro distance between triangle meshes ``a`` and ``b``: Hausdorff, mean and RMS.

    See the module notes for the definitions.

    Parameters
    ----------
    a : Mesh
        The surface sampled first (its bounding-box diagonal scales the relative figures).
    b : Mesh or callable
        The other surface, or a function mapping (N, 3) points to their (N,) distances to an
        analytic surface (e.g. ``lambda p: abs(np.linalg.norm(p, axis=1) - 1)`` for the unit
        sphere); a function allows only ``symmetric=False``.
    samples : int, optional
        Area-uniform samples per direction; default 10 × the faces of the sampled mesh (Metro).
    include_vertices : bool, default True
        Also measure from every vertex used by a face (for the Hausdorff distance).
    symmetric : bool, default True
        Also measure B → A and combine both directions.
    seed : int, default 0
        Seed of the sampling (B → A uses ``seed + 1``).

    Returns
    -------
    DistanceReport
    """
    if callable(b) and not isinstance(b, Mesh):
        if symmetric:
            raise ParameterError("a distance function cannot be sampled: pass symmetric=False")
        distance_to_b = b
    else:
        distance_to_b = _distance_to(b)
    diagonal = a.bbox_diagonal
    a_to_b = _directed(a, distance_to_b, samples, include_vertices, seed, diagonal)
    if not symmetric:
        return DistanceReport(a_to_b, None, None, diagonal)
    assert isinstance(b, Mesh), "a distance function was refused above when symmetric"
    b_to_a = _directed(b, _distance_to(a), samples, include_vertices, seed + 1, diagonal)
    return DistanceReport(a_to_b, b_to_a, _combine(a_to_b, b_to_a, diagonal), diagonal)


def _distance_to(mesh: Mesh) -> DistanceFunction:
    bvh = BVH.of(mesh)

    def distances(points: np.ndarray) -> np.ndarray:
        # in chunks: closest_point also returns (Q, 3) points and weights that are not needed here
        parts = [bvh.closest_point(points[i : i + _CHUNK])[0] for i in range(0, len(points), _CHUNK)]
        return np.concatenate(parts) if parts else np.zeros(0)

    return distances


def _directed(mesh: Mesh, distance_to: DistanceFunction, samples: int | None, include_vertices: bool, seed: int,
              diagonal: float) -> DirectedDistance:
    points, _ = sample_surface(mesh, count=samples, seed=seed)
    vertices = mesh.vertices[np.unique(mesh.triangles)] if include_vertices else np.zeros((0, 3))
    d = np.asarray(distance_to(np.concatenate([points, vertices])), dtype=np.float64)
    area_d, vertex_d = d[: len(points)], d[len(points):]
    hausdorff = float(d.max()) if len(d) else math.nan
    mean = float(area_d.mean()) if len(area_d) else math.nan
    rms = float(np.sqrt(np.mean(area_d**2))) if len(area_d) else math.nan
    return _figures(hausdorff, mean, rms, len(area_d), len(vertex_d), mesh.area, diagonal)


def _combine(ab: DirectedDistance, ba: DirectedDistance, diagonal: float) -> DirectedDistance:
    sampled = [x for x in (ab, ba) if x.samples]  # a surface without area has no samples
    area = sum(x.area for x in sampled)
    mean = sum(x.area * x.mean for x in sampled) / area if sampled else math.nan
    rms = math.sqrt(sum(x.area * x.rms**2 for x in sampled) / area) if sampled else math.nan
    hausdorff = max((x.hausdorff for x in (ab, ba) if not math.isnan(x.hausdorff)), default=math.nan)
    return _figures(hausdorff, mean, rms, ab.samples + ba.samples, ab.vertex_samples + ba.vertex_samples,
                    ab.area + ba.area, diagonal)


def _figures(hausdorff: float, mean: float, rms: float, samples: int, vertex_samples: int, area: float,
             diagonal: float) -> DirectedDistance:
    scale = 1.0 / diagonal if diagonal > 0 else math.nan
    return DirectedDistance(
        hausdorff=hausdorff, mean=mean, rms=rms,
        hausdorff_relative=hausdorff * scale, mean_relative=mean * scale, rms_relative=rms * scale,
        samples=int(samples), vertex_samples=int(vertex_samples), area=float(area),
    )
