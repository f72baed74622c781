"""What every smoother shares: which vertices move, the row-normalised neighbour stencil, the report.

A :class:`Stencil` holds, for every vertex row, the weights of its neighbours (the edges of
:attr:`Mesh.edges`) after the boundary rule and the kept vertices are applied:

- ``boundary="fixed"`` (default): boundary vertices do not move;
- ``"smooth"``: boundary vertices are smoothed with their whole 1-ring like interior vertices
  (the boundary then shrinks inwards);
- ``"along"``: a boundary vertex is smoothed with its two neighbours *on the boundary curve*
  only, i.e. by the 1-D Laplacian of the boundary polygon.  The curve weights are those of the
  chosen surface weights on the boundary edges, except cotan, whose 1-D analogue (the
  piecewise-linear FEM Laplacian of a polygon) is the inverse edge length.  Boundary vertices
  with more than two boundary edges (pinched, non-manifold) stay fixed.

Vertices in ``keep`` (indices or a (V,) bool mask) and vertices whose neighbour weights do not
sum to a positive value (isolated vertices; with raw cotan weights, rare degenerate fans) never
move either.  A boundary edge is an edge used by exactly one
face corner, so none of this needs a manifold mesh.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import SupportsIndex, Union

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError
from ..geometry.laplacian import WEIGHTS, EdgeOperator, edge_weights
from ..mesh import Mesh

__all__ = ["BOUNDARY_MODES", "SmoothingReport", "Stencil", "vertex_mask", "finish", "unconstrained"]

BOUNDARY_MODES = ("fixed", "smooth", "along")


@dataclass(frozen=True)
class SmoothingReport:
    """What a smoother did (returned with the mesh when ``return_report=True``)."""

    method: str
    iterations: int
    """Iterations (or solves) actually done."""
    moved_vertices: int
    """Vertices free to move (not on a fixed boundary, not kept, not isolated)."""
    volume_before: float | None
    volume_after: float | None
    """Signed enclosed volumes; ``None`` unless the mesh is closed (every edge has two faces)."""
    seconds: float
    details: dict[str, object] = field(default_factory=dict)
    """Method-specific values: the parameters used (with defaults resolved), solver, σ …"""

    @property
    def volume_ratio(self) -> float | None:
        """volume_after / volume_before (``None`` for open meshes)."""
        if self.volume_before is None or self.volume_after is None or self.volume_before == 0:
            return None
        return self.volume_after / self.volume_before

    def to_dict(self) -> dict[str, object]:
        out = asdict(self)
        out["volume_ratio"] = self.volume_ratio
        return out


Smoothed = Union[Mesh, "tuple[Mesh, SmoothingReport]"]
"""What a smoother returns: the mesh, or the mesh and its report when ``return_report=True``."""


def vertex_mask(mesh: Mesh, vertices: ArrayLike | None, what: str = "keep") -> NDArray[np.bool_]:
    """(V,) bool from ``None``, vertex indices or a (V,) bool mask."""
    mask = np.zeros(mesh.n_vertices, dtype=bool)
    if vertices is None:
        return mask
    values = np.asarray(vertices)
    if values.dtype == bool:
        if values.shape != (mesh.n_vertices,):
            raise ParameterError(f"{what} mask must have one entry per vertex ({mesh.n_vertices}), got {values.shape}")
        return values.copy()
    if values.size and values.dtype.kind not in "iu":
        raise ParameterError(f"{what} must be vertex indices or a bool mask, got dtype {values.dtype}")
    values = values.astype(np.int64).ravel()
    if values.size and (values.min() < 0 or values.max() >= mesh.n_vertices):
        raise ParameterError(f"{what} holds vertex ids outside 0..{mesh.n_vertices - 1}")
    mask[values] = True
    return mask


def check_weights(weights: str) -> None:
    if weights not in WEIGHTS:
        raise ParameterError(f"unknown weights {weights!r}; choose one of {', '.join(WEIGHTS)}")


def check_iterations(iterations: SupportsIndex | float) -> int:
    if int(iterations) != iterations or iterations < 0:
        raise ParameterError(f"iterations must be a non-negative integer, got {iterations}")
    return int(iterations)


class Stencil:
    """Per-row neighbour weights of a mesh and the step matrices built from them.

    ``upper[e]`` is the weight of edge e in the row of its smaller vertex, ``lower[e]`` in the
    row of its larger vertex (they differ only on ``"along"`` boundary rows); ``row_sums`` their
    sums; ``free`` the vertices that move.  The row-normalised average P = D⁻¹W is a convex
    combination when all weights are non-negative, which is why cotan weights are clamped at 0
    here by default (``nonnegative``), as PMP's explicit smoothing does.
    """

    def __init__(self, mesh: Mesh, weights: str = "uniform", *, boundary: str = "fixed", keep: ArrayLike | None = None,
                 sigma: float | None = None, clamp: bool = True, nonnegative: bool = True) -> None:
        check_weights(weights)
        if boundary not in BOUNDARY_MODES:
            raise ParameterError(f"unknown boundary mode {boundary!r}; choose one of {', '.join(BOUNDARY_MODES)}")
        self.mesh = mesh
        self.weights = weights
        self.boundary = boundary
        edges = mesh.edges
        self.op = EdgeOperator(mesh.n_vertices, edges)
        w = edge_weights(mesh, weights, sigma=sigma, clamp=clamp, nonnegative=nonnegative)
        uses = np.bincount(mesh.corner_edges, minlength=len(edges))
        boundary_edge = uses == 1
        self.closed = bool(len(edges)) and bool(np.all(uses == 2))
        boundary_count = np.bincount(edges[boundary_edge].ravel(), minlength=mesh.n_vertices)
        self.boundary_vertices = boundary_count > 0
        fixed = vertex_mask(mesh, keep)
        upper, lower = w, w
        self.along = np.zeros(mesh.n_vertices, dtype=bool)
        if boundary == "fixed":
            fixed |= self.boundary_vertices
        elif boundary == "along":
            along = boundary_count == 2
            fixed |= self.boundary_vertices & ~along
            self.along = along
            curve = edge_weights(mesh, "inverse-length" if weights == "cotan" else weights, sigma=sigma)
            curve = np.where(boundary_edge, curve, 0.0)
            upper = np.where(along[self.op.lo], curve, w)
            lower = np.where(along[self.op.hi], curve, w)
        self.upper, self.lower = upper, lower
        self.row_sums = self.op.row_sums(upper, lower)
        fixed |= ~(self.row_sums > 0)
        self.free = ~fixed
        self.along &= self.free
        self._inverse_row_sums = np.divide(1.0, self.row_sums, out=np.zeros(mesh.n_vertices), where=self.free)

    @property
    def n_free(self) -> int:
        return int(self.free.sum())

    def step(self, lam: float) -> sp.csr_array:
        """x ↦ x + λ (P x − x) on free rows, x on fixed rows (P = D⁻¹ W, the umbrella average)."""
        scale = lam * self._inverse_row_sums   # 0 on fixed rows
        return self.op.matrix(self.upper, self.lower, 1.0 - lam * self.free, row_scale=scale)

    def average(self) -> sp.csr_array:
        """x ↦ P x on free rows, x on fixed rows (= :meth:`step` with λ = 1)."""
        return self.step(1.0)

    def laplacian(self, *, normalized: bool) -> sp.csr_array:
        """W − D with every row (``normalized=False``), or P − I with the rows of fixed vertices zero."""
        if normalized:
            return self.op.matrix(self.upper, self.lower, -self.free.astype(float), row_scale=self._inverse_row_sums)
        return self.op.matrix(self.upper, self.lower, -self.row_sums)


def volume_or_none(mesh: Mesh, closed: bool) -> float | None:
    return float(mesh.volume) if closed else None




def finish(mesh: Mesh, positions: np.ndarray, *, method: str, iterations: int, stencil_free: int, closed: bool,
           started: float, return_report: bool, details: dict[str, object] | None = None) -> Smoothed:
    """The new mesh and, if asked for, its :class:`SmoothingReport`."""
    result = mesh.moved(positions)
    if not return_report:
        return result
    report = SmoothingReport(
        method=method, iterations=iterations, moved_vertices=int(stencil_free),
        volume_before=volume_or_none(mesh, closed), volume_after=volume_or_none(result, closed),
        seconds=time.perf_counter() - started, details=details or {},
    )
    return result, report


def unconstrained(n_vertices: int, edges: np.ndarray, free: np.ndarray, constrained: np.ndarray) -> bool:
    """True if some connected component has free vertices but no ``constrained`` vertex.

    On such a component a Laplacian system only knows differences of positions, so its matrix
    has the constant vectors in its kernel; SuperLU would not always notice and return a
    meaningless solution instead of failing.
    """
    from scipy.sparse.csgraph import connected_components

    graph = sp.coo_array((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n_vertices, n_vertices))
    _, labels = connected_components(graph, directed=False)
    needs = np.zeros(labels.max() + 1 if len(labels) else 0, dtype=bool)
    needs[labels[free]] = True
    needs[labels[constrained]] = False
    return bool(needs.any())
