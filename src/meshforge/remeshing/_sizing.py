"""The sizing field of adaptive remeshing: edge lengths from the curvature, bounded in how fast they grow.

Dunyach et al. (2013) set the target length at a vertex from the largest absolute principal
curvature κ and the approximation error ε: a chord of length L of a circle of radius 1/κ stays
within ε of the arc when L = √(6ε/κ − 3ε²) (their Eq. 1).  Two things that equation does not
cover are handled here:

- **Feature lines.**  The principal curvatures at a crease vertex measure the crease itself (a
  dihedral angle over a vertex area), not the surface: on fandisk they drove the sizing to its
  lower bound along every crease, next to flat faces at the upper bound.  A vertex on a feature
  line takes the curvature of the line instead — the turning angle over the mean of its two
  segments — and the chord formula of a planar curve, L = √(8ε/κ − 4ε²); corners take the
  smallest sizing of their lines.  The surfaces on each side still refine the line through the
  gradation bound.
- **Gradation.**  A sizing that jumps (5x across one edge) leaves triangles of 2° between the
  sizes: the field is bounded by h(u) ≤ h(v) + g · |u − v| along every edge (g = 0.5: neighbouring
  edges differ by at most 1.5x), the usual size gradation of mesh generators (e.g. Persson, "Mesh
  size functions for implicit geometries and PDE-based gradient limiting", 2006).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..mesh import Mesh

__all__ = ["curvature_sizing", "graded", "line_turns"]

GRADATION = 0.5
"""The sizing grows by at most this times the distance: h(u) ≤ h(v) + g · |u − v|."""
MAX_GRADATION_SWEEPS = 200
"""Sweeps of the edge-wise bound (each carries the bound one edge further)."""


def curvature_sizing(mesh: Mesh, feature: NDArray[np.bool_], error: float, low: float, high: float,
                     *, gradation: float = GRADATION) -> NDArray[np.float64]:
    """(V,) target edge lengths: Dunyach et al.'s chord bound from the surface curvature off the
    feature lines, from the line's curvature on them (``feature``: (E,) bool over ``mesh.edges``),
    clamped to [low, high], then :func:`graded`."""
    from ..geometry.curvature import principal_curvatures

    curvature = principal_curvatures(mesh)
    kappa = np.maximum(np.abs(curvature.k1), np.abs(curvature.k2))
    kappa = np.where(np.isfinite(kappa), kappa, 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        sizing = np.sqrt(np.maximum(6.0 * error / kappa - 3.0 * error * error, 0.0))
    sizing = np.where(np.isfinite(sizing), sizing, high)
    if feature.any():
        sizing = _on_lines(mesh, feature, error, sizing, high)
    return graded(mesh, np.clip(sizing, low, high), gradation=gradation)


def line_turns(mesh: Mesh, feature: NDArray[np.bool_]) -> tuple[NDArray[np.int32], NDArray[np.float64],
                                                                  NDArray[np.float64]]:
    """The vertices on exactly two feature edges (V',), the angle in radians by which the line turns
    there (0 where a segment has no length), and the mean length of their two segments."""
    ends = mesh.edges[feature]
    count = np.bincount(ends.ravel(), minlength=mesh.n_vertices)
    vertex = ends.ravel()
    other = ends[:, ::-1].ravel()
    two = count[vertex] == 2
    order = np.argsort(vertex[two], kind="stable")
    v = vertex[two][order][::2]
    neighbours = other[two][order].reshape(-1, 2)
    points = mesh.vertices
    incoming = points[v] - points[neighbours[:, 0]]
    outgoing = points[neighbours[:, 1]] - points[v]
    a = np.linalg.norm(incoming, axis=1)
    b = np.linalg.norm(outgoing, axis=1)
    norms = a * b
    with np.errstate(divide="ignore", invalid="ignore"):
        cosine = np.einsum("ij,ij->i", incoming, outgoing) / norms
    turn = np.arccos(np.clip(np.where(norms > 0, cosine, 1.0), -1.0, 1.0))
    return v, turn, 0.5 * (a + b)


def _on_lines(mesh: Mesh, feature: NDArray[np.bool_], error: float, sizing: NDArray[np.float64],
              high: float) -> NDArray[np.float64]:
    """Line vertices sized by the line's curvature (turning angle / mean segment length)."""
    ends = mesh.edges[feature]
    count = np.bincount(ends.ravel(), minlength=mesh.n_vertices)
    on_line = count > 0
    out = sizing.copy()
    out[on_line] = high
    v, turn, segment = line_turns(mesh, feature)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = turn / segment
        length = np.sqrt(np.maximum(8.0 * error / kappa - 4.0 * error * error, 0.0))
    out[v] = np.where(np.isfinite(length), length, high)
    # Corners (on ≠ 2 line edges): the smallest sizing of the line vertices next to them.
    corner = on_line & (count != 2)
    if corner.any():
        nearest = np.full(mesh.n_vertices, np.inf)
        np.minimum.at(nearest, ends[:, 0], out[ends[:, 1]])
        np.minimum.at(nearest, ends[:, 1], out[ends[:, 0]])
        out[corner] = np.minimum(nearest[corner], high)
    return out


def graded(mesh: Mesh, sizing: NDArray[np.float64], *, gradation: float = GRADATION) -> NDArray[np.float64]:
    """The largest field below ``sizing`` with h(u) ≤ h(v) + ``gradation`` · |u − v| on every edge:
    sweeps of the edge-wise bound until nothing changes (each sweep carries it one edge further)."""
    edges = mesh.edges
    if len(edges) == 0:
        return sizing.copy()
    length = mesh.edge_lengths
    u, w = edges[:, 0], edges[:, 1]
    out = sizing.astype(np.float64, copy=True)
    for _ in range(MAX_GRADATION_SWEEPS):
        before = out.copy()
        np.minimum.at(out, u, out[w] + gradation * length)
        np.minimum.at(out, w, out[u] + gradation * length)
        if np.array_equal(out, before):
            break
    return out
