"""Triangle and mesh quality: angles, aspect ratio, roundness, radius ratio, Q, valence, edge lengths.

Per-triangle measures (l_min ≤ l_max the shortest and longest edge, A the area, s the half
perimeter, r = A/s the inradius, R = l₁l₂l₃/(4A) the circumradius); equilateral values in
brackets:

- :func:`triangle_quality` Q = (6/√3) · A / (s · l_max) (Frey & Borouchaki) [1]; 0.7174 for the
  right isoceles triangle, 0 for degenerate ones;
- :func:`radius_ratio` 2r/R = 8A² / (s · l₁l₂l₃) [1], 0 for degenerate triangles;
- :func:`aspect_ratio` the longest edge over the shortest altitude, normalised so that the
  equilateral triangle gives 1: (√3/2) · l_max / (2A / l_max) = √3 l_max² / (4A) [1], ∞ for
  degenerate triangles;
- :func:`roundness` R / l_min, the circumradius over the shortest edge [1/√3 ≈ 0.577, not 1:
  the equilateral triangle's R is l/√3], ∞ for degenerate triangles;
- :func:`triangle_angles` the corner angles, atan2(|u × v|, u · v): exact near 0° and 180°.

Degenerate triangles (zero area, repeated or coincident vertices) give the limits above and no
floating-point warnings.  :func:`mesh_quality` gathers the statistics that remeshing papers
report (Botsch & Kobbelt 2004; Wang et al. 2019): Q min/mean, angle extremes and shares, the
valence histogram and the share of regular vertices (valence 6 inside, 4 on the boundary),
V_567, and edge-length statistics relative to a target length.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass
from typing import Any, SupportsFloat, cast

import numpy as np
from numpy.typing import NDArray

from ..mesh import Mesh
from ..errors import ParameterError

__all__ = [
    "QualityReport",
    "mesh_quality",
    "quality_section",
    "triangle_angles",
    "triangle_quality",
    "radius_ratio",
    "aspect_ratio",
    "roundness",
    "vertex_valences",
    "boundary_vertices",
]

_Q_SCALE = 6.0 / np.sqrt(3.0)


def _sides(mesh: Mesh) -> np.ndarray:
    """(F, 3) edge lengths of each triangle, side k from corner k to corner k+1 (cached on the mesh:
    every measure below needs them)."""
    n_faces = len(mesh.triangles)
    return mesh._cached("triangle_sides", lambda: mesh.edge_lengths[mesh.corner_edges].reshape(n_faces, 3))


def _ratio(numerator: np.ndarray, denominator: np.ndarray, *, where_zero: float) -> np.ndarray:
    """numerator / denominator, with ``where_zero`` where the denominator is not positive."""
    out = np.full(np.broadcast(numerator, denominator).shape, where_zero, dtype=np.float64)
    np.divide(numerator, denominator, out=out, where=denominator > 0)
    return out


def triangle_quality(mesh: Mesh) -> np.ndarray:
    """(F,) Q = (6/√3) · A / (s · l_max): 1 for equilateral, 0 for degenerate triangles."""
    sides = _sides(mesh)
    half_perimeter = 0.5 * sides.sum(axis=1)
    return _ratio(_Q_SCALE * mesh.face_areas, half_perimeter * sides.max(axis=1), where_zero=0.0)


def radius_ratio(mesh: Mesh) -> np.ndarray:
    """(F,) 2 r_in / R_circ = 8A² / (s · l₁l₂l₃): 1 for equilateral, 0 for degenerate triangles."""
    sides = _sides(mesh)
    half_perimeter = 0.5 * sides.sum(axis=1)
    return _ratio(8.0 * mesh.face_areas**2, half_perimeter * sides.prod(axis=1), where_zero=0.0)


def aspect_ratio(mesh: Mesh) -> np.ndarray:
    """(F,) √3 l_max² / (4A), the longest edge over the shortest altitude normalised to 1 for
    equilateral triangles; ∞ for degenerate ones."""
    longest = _sides(mesh).max(axis=1)
    return _ratio(np.sqrt(3.0) * longest**2, 4.0 * mesh.face_areas, where_zero=np.inf)


def roundness(mesh: Mesh) -> np.ndarray:
    """(F,) circumradius / shortest edge: 1/√3 for equilateral, ∞ for degenerate triangles."""
    sides = _sides(mesh)
    circumradius = _ratio(sides.prod(axis=1), 4.0 * mesh.face_areas, where_zero=np.inf)
    return _ratio(circumradius, sides.min(axis=1), where_zero=np.inf)


def triangle_angles(mesh: Mesh, *, degrees: bool = False) -> NDArray[np.float64]:
    """(F, 3) corner angles; column k is the angle at vertex ``mesh.triangles[:, k]``.

    Computed as atan2(|u × v|, u · v); a corner between coincident points gets 0.
    """
    corners = mesh.vertices[mesh.triangles]
    u = np.roll(corners, -1, axis=1) - corners
    v = np.roll(corners, 1, axis=1) - corners
    angles = np.arctan2(np.linalg.norm(np.cross(u, v), axis=2), np.einsum("fki,fki->fk", u, v))
    return cast("NDArray[np.float64]", np.degrees(angles) if degrees else angles)  # np.linalg.norm: Any


def vertex_valences(mesh: Mesh) -> np.ndarray:
    """(V,) number of distinct edges at each vertex (0 for unreferenced vertices); works for polygons."""
    edges = mesh.edges[mesh.edges[:, 0] != mesh.edges[:, 1]]
    return np.bincount(edges.ravel(), minlength=mesh.n_vertices).astype(np.int32)


def boundary_vertices(mesh: Mesh) -> np.ndarray:
    """(V,) bool: the vertex lies on an edge used by exactly one face corner."""
    uses = np.bincount(mesh.corner_edges, minlength=len(mesh.edges))
    boundary = np.zeros(mesh.n_vertices, bool)
    boundary[mesh.edges[uses == 1].ravel()] = True
    return boundary


@dataclass(frozen=True)
class QualityReport:
    """Quality statistics of a triangle mesh (angles in degrees; shares in [0, 1])."""

    faces: int
    degenerate_faces: int
    """Triangles with Q = 0 (zero area)."""
    q_min: float
    q_mean: float
    radius_ratio_min: float
    radius_ratio_mean: float
    aspect_ratio_max: float
    aspect_ratio_mean: float
    """Over non-degenerate triangles (the aspect ratio of a degenerate one is infinite)."""
    roundness_max: float
    angle_min: float
    angle_max: float
    mean_min_angle: float
    mean_max_angle: float
    share_min_angle_below_30: float
    share_max_angle_above_90: float
    share_max_angle_above_120: float
    vertices: int
    """Vertices used by faces (the valence statistics are over these)."""
    boundary_vertices: int
    regular_vertex_share: float
    """Share of vertices with valence 6 (interior) or 4 (boundary)."""
    valence_567_share: float
    """Share of interior vertices with valence 5, 6 or 7 (V_567 of Wang et al. 2019)."""
    valence_histogram: dict[int, int]
    """{valence: number of vertices}."""
    edge_length_mean: float
    edge_length_std: float
    target_edge_length: float | None = None
    edge_length_mean_relative: float | None = None
    """edge_length_mean / target."""
    edge_length_std_relative: float | None = None
    share_edges_in_band: float | None = None
    """Share of edges with length in [4/5, 4/3] × target (the band of Botsch–Kobbelt remeshing)."""

    def to_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["valence_histogram"] = {str(k): v for k, v in self.valence_histogram.items()}
        return out


def mesh_quality(mesh: Mesh, *, target_edge_length: float | None = None) -> QualityReport:
    """Quality statistics of a triangle mesh (see the module notes for the definitions).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh (``NotTriangleMeshError`` otherwise).
    target_edge_length : float, optional
        When given, edge-length statistics are also reported relative to it.

    Returns
    -------
    QualityReport
        Statistics of an empty mesh are NaN.
    """
    triangles = mesh.triangles
    q = triangle_quality(mesh)
    rr = radius_ratio(mesh)
    aspect = aspect_ratio(mesh)
    angles = triangle_angles(mesh, degrees=True)
    low, high = (angles.min(axis=1), angles.max(axis=1)) if len(triangles) else (np.zeros(0), np.zeros(0))
    finite = aspect[np.isfinite(aspect)]
    lengths = mesh.edge_lengths[mesh.edges[:, 0] != mesh.edges[:, 1]]
    report = dict(
        faces=len(triangles),
        degenerate_faces=int(np.count_nonzero(q == 0)),
        q_min=_stat(np.min, q),
        q_mean=_stat(np.mean, q),
        radius_ratio_min=_stat(np.min, rr),
        radius_ratio_mean=_stat(np.mean, rr),
        aspect_ratio_max=_stat(np.max, aspect),
        aspect_ratio_mean=_stat(np.mean, finite),
        roundness_max=_stat(np.max, roundness(mesh)),
        angle_min=_stat(np.min, low),
        angle_max=_stat(np.max, high),
        mean_min_angle=_stat(np.mean, low),
        mean_max_angle=_stat(np.mean, high),
        share_min_angle_below_30=_stat(np.mean, low < 30.0),
        share_max_angle_above_90=_stat(np.mean, high > 90.0),
        share_max_angle_above_120=_stat(np.mean, high > 120.0),
        **_valence_statistics(mesh),
        edge_length_mean=_stat(np.mean, lengths),
        edge_length_std=_stat(np.std, lengths),
    )
    if target_edge_length is not None:
        target = float(target_edge_length)
        if not target > 0:
            raise ParameterError("target_edge_length must be positive")
        report.update(
            target_edge_length=target,
            edge_length_mean_relative=report["edge_length_mean"] / target,
            edge_length_std_relative=report["edge_length_std"] / target,
            share_edges_in_band=_stat(np.mean, (lengths >= 0.8 * target) & (lengths <= 4.0 / 3.0 * target)),
        )
    return QualityReport(**report)


def quality_section(mesh: Mesh) -> dict[str, object]:
    """The quality part of ``meshforge info``, as a plain dict.

    Triangle meshes get :func:`mesh_quality` (``to_dict()``); other meshes get only what does not
    need triangles (valence and edge-length statistics) and a note.
    """
    if mesh.is_triangle_mesh or mesh.n_faces == 0:
        return mesh_quality(mesh).to_dict()
    valences = _valence_statistics(mesh)
    lengths = mesh.edge_lengths[mesh.edges[:, 0] != mesh.edges[:, 1]]
    return {
        "note": "triangle measures need a triangle mesh (meshforge convert --triangulate)",
        "vertices": valences["vertices"],
        "boundary_vertices": valences["boundary_vertices"],
        "valence_histogram": {str(k): v for k, v in valences["valence_histogram"].items()},
        "edge_length_mean": _stat(np.mean, lengths),
        "edge_length_std": _stat(np.std, lengths),
    }


def _valence_statistics(mesh: Mesh) -> dict[str, Any]:  # the fields of QualityReport, of several types
    """The valence fields of :class:`QualityReport`."""
    valence = vertex_valences(mesh)
    boundary = boundary_vertices(mesh)
    used = valence > 0
    regular = np.where(boundary, valence == 4, valence == 6)[used]
    interior = valence[used & ~boundary]
    values, counts = np.unique(valence[used], return_counts=True)
    return {
        "vertices": int(used.sum()),
        "boundary_vertices": int((boundary & used).sum()),
        "regular_vertex_share": _stat(np.mean, regular),
        "valence_567_share": _stat(np.mean, (interior >= 5) & (interior <= 7)),
        "valence_histogram": {int(v): int(c) for v, c in zip(values, counts)},
    }


def _stat(function: Callable[[NDArray[Any]], SupportsFloat], values: NDArray[Any]) -> float:
    """``function(values)`` as a float, NaN for no values (without numpy's empty-slice warning)."""
    return float(function(values)) if len(values) else float("nan")
