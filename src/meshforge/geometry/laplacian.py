"""Sparse mesh Laplacians and mass matrices (scipy CSR), built vectorised from the edge list.

Every operator here is assembled from one (E,) array of edge weights ``w_ij`` on
:attr:`Mesh.edges`; the weighted adjacency is W (W_ij = w_ij, zero diagonal) and the weighted
degree D = diag(Σ_j w_ij).

====================  ============================================  ========================================
``weights``           w_ij                                          meshes
====================  ============================================  ========================================
``"uniform"``         1 (the umbrella operator)                     any polygon mesh
``"inverse-length"``  1 / ‖x_j − x_i‖ (Fujiwara, scale-dependent)   any polygon mesh
``"gaussian"``        exp(−‖x_j − x_i‖² / σ²), σ = mean edge         any polygon mesh
``"cotan"``           ½ (cot α_ij + cot β_ij)                        triangles (else NotTriangleMeshError)
====================  ============================================  ========================================

**Sign convention.**  Every Laplacian is *negative* semi-definite (cotan: when unclamped or
``nonnegative``, see the clamp below), the geometric sign of libigl's ``cotmatrix`` and PMP's ``laplace_matrix``: ``(L x)_i`` points from ``x_i`` towards its
neighbours, so a smoothing step is ``x + λ L x``.

- ``normalization=None``: L = W − D (symmetric, rows sum to 0).  With cotan weights this is the
  FEM stiffness matrix, and M⁻¹ L x is the mean-curvature normal −2H n (Meyer et al. 2003).
- ``"random-walk"``: L = D⁻¹ W − I, the row-normalised umbrella operator
  U(x_i) = Σ_j w_ij (x_j − x_i) / Σ_j w_ij (Taubin 1995; Kobbelt et al. 1998).  Spectral graph theory writes the
  positive form K = I − D⁻¹ W (Taubin's K, eigenvalues in [0, 2] for positive weights); ours is −K.
- ``"symmetric"``: L = D^{-1/2} W D^{-1/2} − I, similar to the random-walk form (same eigenvalues).

Vertices of weighted degree 0 (isolated vertices) have an all-zero row in every form.

**Cotangent clamp (PMP).**  pmp-library's ``clamp_cot`` limits every cotangent to ±19.1, the
cotangent of 3°: angles are treated as if they lay in [3°, 177°], so a sliver triangle cannot
give an unbounded weight.  ``clamp=True`` (default) does the same; ``clamp=False`` gives the raw
cotangents.  A triangle whose doubled area is not above the smallest normal float contributes
nothing (PMP skips it too).  ``nonnegative=True`` additionally sets negative edge weights to 0
(edges opposite two angles summing to more than 180°), which PMP's ``laplace_matrix(clamp=true)``
does for explicit smoothing and its fairing does with ``max(0, cotan)``: it keeps
``D⁻¹ W`` a convex average.  Both clamps cost the cotan operator its linear precision where
they cut, and clamped cotangents of a triangle with an angle above 177° make that triangle's
stiffness matrix indefinite: solvers that need a definite matrix use ``clamp=False`` (as PMP's
implicit smoothing does) or ``nonnegative=True`` (always semi-definite).  docs/laplacian.md
has the details.

**Mass matrices** (:func:`vertex_areas`, :func:`mass_matrix`): ``"barycentric"`` gives each
corner 1/k of its face's area (any polygon mesh); ``"voronoi"`` is the mixed Voronoi area of
Meyer, Desbrun, Schröder & Barr, "Discrete differential-geometry operators for triangulated
2-manifolds" (VisMath 2002/2003): the Voronoi region of a non-obtuse triangle, and area/2 at an
obtuse corner and area/4 at the other two corners of an obtuse triangle (triangles only).  Both
partition each face's area among its corners, so they sum to the surface area.  The areas need
no clamp (a sliver's tiny angle multiplies its short opposite edge), so ``clamp=False`` is
their default; ``clamp=True`` gives PMP's ``voronoi_area_mixed``, which clamps the cotangents
of the non-obtuse case and then sums to less than the area where a non-obtuse triangle has an
angle under 3° (curvature uses it, to pair with the clamped Laplacian as PMP does).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypedDict, cast

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, DTypeLike, NDArray

from .._numba import kernel

if TYPE_CHECKING:
    from typing_extensions import Unpack
from ..errors import NotTriangleMeshError, ParameterError
from ..mesh import Mesh

__all__ = [
    "WEIGHTS",
    "NORMALIZATIONS",
    "COT_CLAMP",
    "edge_weights",
    "cotangent_weights",
    "adjacency_matrix",
    "laplacian",
    "vertex_areas",
    "mass_matrix",
    "boundary_edges",
    "EdgeOperator",
]

WEIGHTS = ("uniform", "inverse-length", "gaussian", "cotan")
NORMALIZATIONS = (None, "random-walk", "symmetric")
COT_CLAMP = 19.1
"""PMP's ``clamp_cot`` bound: cot 3° = 19.08, so clamped angles lie in [3°, 177°]."""

_TINY = np.finfo(np.float64).tiny


def edge_weights(mesh: Mesh, weights: str = "uniform", *, sigma: float | None = None, clamp: bool = True,
                 nonnegative: bool = False) -> np.ndarray:
    """(E,) weight of every edge of :attr:`Mesh.edges` (see the module docstring).

    Parameters
    ----------
    weights : {"uniform", "inverse-length", "gaussian", "cotan"}
    sigma : float, optional
        Width of the Gaussian weights in length units; default the mean edge length.
    clamp : bool
        Cotan only: clamp cotangents to ±19.1 (angles in [3°, 177°]) as PMP does.
    nonnegative : bool
        Set negative weights (possible only for cotan) to 0.

    Zero-length edges get the inverse-length weight of an edge 1e-12 × the mean edge length
    long (large but finite) instead of infinity.
    """
    if weights == "cotan":
        w = cotangent_weights(mesh, clamp=clamp)
        return np.maximum(w, 0.0) if nonnegative else w
    if weights not in WEIGHTS:
        raise ParameterError(f"unknown weights {weights!r}; choose one of {', '.join(WEIGHTS)}")
    n_edges = len(mesh.edges)
    if weights == "uniform":
        return np.ones(n_edges)
    lengths = mesh.edge_lengths
    mean = float(lengths.mean()) if n_edges else 1.0
    if weights == "inverse-length":
        return 1.0 / np.maximum(lengths, 1e-12 * mean if mean > 0 else _TINY)
    if sigma is None:
        sigma = mean
    if not sigma > 0:
        raise ParameterError(f"sigma must be positive, got {sigma}")
    return np.exp(-((lengths / sigma) ** 2))


def cotangent_weights(mesh: Mesh, *, clamp: bool = True) -> NDArray[np.float64]:
    """(E,) cotangent weights ½ (cot α + cot β) of the angles opposite each edge (one angle on the boundary).

    Raises :class:`NotTriangleMeshError` for polygon meshes (call ``mesh.triangulate()`` first).
    Edges of more than two triangles (non-manifold) sum all their opposite angles.
    """
    triangles = _triangles(mesh, "the cotan Laplacian")
    weights: NDArray[np.float64] = _cotan_edge_weights(_frozen(mesh.vertices, np.float64), _frozen(triangles, np.int32),
                                        _frozen(mesh.corner_edges, np.int32), len(mesh.edges),
                                        COT_CLAMP if clamp else np.inf)
    return weights


class EdgeWeightOptions(TypedDict, total=False):
    """The keywords :func:`adjacency_matrix` passes on to :func:`edge_weights`."""

    sigma: float | None
    clamp: bool
    nonnegative: bool


def adjacency_matrix(mesh: Mesh, weights: str = "uniform", **options: Unpack[EdgeWeightOptions]) -> sp.csr_array:
    """(V, V) symmetric weighted adjacency W; ``options`` as :func:`edge_weights`.

    The diagonal is zero, stored explicitly (the pattern every operator here shares).
    """
    op = EdgeOperator(mesh.n_vertices, mesh.edges)
    w = edge_weights(mesh, weights, **options)
    return op.matrix(w, w, np.zeros(mesh.n_vertices))


def laplacian(mesh: Mesh, weights: str = "cotan", *, normalization: str | None = None,
              sigma: float | None = None, clamp: bool = True, nonnegative: bool = False) -> sp.csr_array:
    """(V, V) sparse Laplacian, negative semi-definite (see the module docstring for the forms).

    Parameters
    ----------
    mesh : Mesh
        Any polygon mesh for the uniform, inverse-length and Gaussian weights; triangles for cotan.
    weights : {"cotan", "uniform", "inverse-length", "gaussian"}
    normalization : {None, "random-walk", "symmetric"}
        None: L = W − D.  "random-walk": D⁻¹W − I (the umbrella operator).  "symmetric":
        D^{-1/2} W D^{-1/2} − I.
    sigma, clamp, nonnegative
        As :func:`edge_weights`.

    Returns
    -------
    scipy.sparse.csr_array
        Canonical CSR (sorted indices, a stored diagonal in every row).

    Examples
    --------
    >>> from meshforge import shapes
    >>> L = laplacian(shapes.icosphere(2), "uniform", normalization="random-walk")
    >>> abs(L.sum(axis=1)).max() < 1e-12
    True
    """
    if normalization not in NORMALIZATIONS:
        raise ParameterError(f"unknown normalization {normalization!r}; choose None, 'random-walk' or 'symmetric'")
    w = edge_weights(mesh, weights, sigma=sigma, clamp=clamp, nonnegative=nonnegative)
    op = EdgeOperator(mesh.n_vertices, mesh.edges)
    degree = op.row_sums(w, w)
    if normalization is None:
        return op.matrix(w, w, -degree)
    has = degree != 0
    if normalization == "random-walk":
        inv = np.divide(1.0, degree, out=np.zeros_like(degree), where=has)
        return op.matrix(w, w, -has.astype(float), row_scale=inv)
    positive = degree > 0  # D^{-1/2} needs positive degrees; other rows stay zero
    inv_sqrt = np.divide(1.0, np.sqrt(degree, where=positive, out=np.ones_like(degree)),
                         out=np.zeros_like(degree), where=positive)
    scaled = w * inv_sqrt[op.lo] * inv_sqrt[op.hi]
    return op.matrix(scaled, scaled, -positive.astype(float))


def vertex_areas(mesh: Mesh, kind: str = "voronoi", *, clamp: bool = False) -> NDArray[np.float64]:
    """(V,) area associated with each vertex: ``"voronoi"`` (mixed, Meyer et al.) or ``"barycentric"``.

    Both sum to the surface area (faces of zero area add nothing).  ``"voronoi"`` needs
    triangles.  ``clamp=True`` limits the cotangents of its non-obtuse case to ±19.1 as PMP's
    ``voronoi_area_mixed`` does; the areas then sum to less than the surface area wherever a
    non-obtuse triangle has an angle under 3° (see the module docstring).
    """
    if kind == "barycentric":
        share = np.repeat(mesh.face_areas / np.maximum(mesh.face_degrees, 1), mesh.face_degrees)
        return cast("NDArray[np.float64]",  # numpy types bincount as integer even with float weights
                    np.bincount(mesh.face_indices, weights=share, minlength=mesh.n_vertices))
    if kind != "voronoi":
        raise ParameterError(f"unknown mass matrix kind {kind!r}; choose 'voronoi' or 'barycentric'")
    triangles = _triangles(mesh, "the Voronoi (mixed) mass matrix")
    areas: NDArray[np.float64] = _mixed_voronoi_areas(_frozen(mesh.vertices, np.float64), _frozen(triangles, np.int32),
                                      mesh.n_vertices, COT_CLAMP if clamp else np.inf)
    return areas


def mass_matrix(mesh: Mesh, kind: str = "voronoi", *, clamp: bool = False) -> sp.csr_array:
    """(V, V) diagonal lumped mass matrix diag(:func:`vertex_areas`) as CSR."""
    return sp.diags_array(vertex_areas(mesh, kind, clamp=clamp), format="csr")


def boundary_edges(mesh: Mesh) -> NDArray[np.bool_]:
    """(E,) bool: the edge is used by exactly one face corner (works for non-manifold meshes too)."""
    return cast("NDArray[np.bool_]", np.bincount(mesh.corner_edges, minlength=len(mesh.edges)) == 1)  # __eq__: Any


class EdgeOperator:
    """The sparsity pattern of W + diag: one CSR slot per (vertex, neighbour) and per diagonal.

    Built once per edge list (sorted unique (lo, hi) pairs, as :attr:`Mesh.edges`) in one
    pass; :meth:`matrix` then fills it with any per-row edge weights in O(nnz).
    ``upper[e]`` / ``lower[e]`` / ``diagonal[v]`` are the positions in ``data`` of the entries
    (lo, hi), (hi, lo) of edge e and (v, v).  Smoothers use it to build step matrices whose
    rows differ (fixed vertices, boundary curves) without rebuilding the pattern.
    """

    def __init__(self, n_vertices: int, edges: ArrayLike) -> None:
        pairs = np.asarray(edges)
        self.n = int(n_vertices)
        if 2 * len(pairs) + self.n >= np.iinfo(np.int32).max:
            raise ParameterError("operator too large for 32-bit sparse indices")
        self.lo = np.ascontiguousarray(pairs[:, 0], dtype=np.int32)
        self.hi = np.ascontiguousarray(pairs[:, 1], dtype=np.int32)
        slots: tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]] = _edge_slots(self.lo, self.hi, self.n)
        self.indptr, self.indices, self.upper, self.lower, self.diagonal = slots

    @property
    def nnz(self) -> int:
        return len(self.indices)

    def data(self, upper_weights: ArrayLike, lower_weights: ArrayLike, diagonal: ArrayLike,
             row_scale: ArrayLike | None = None) -> NDArray[np.float64]:
        """The ``data`` array of :meth:`matrix` (one pass over the slots)."""
        n_edges = len(self.lo)
        scale = np.ones(self.n) if row_scale is None else row_scale
        data: NDArray[np.float64] = _fill_slots(self.upper, self.lower, self.diagonal, self.lo, self.hi,
                                 _values(upper_weights, n_edges), _values(lower_weights, n_edges),
                                 _values(scale, self.n), _values(diagonal, self.n), self.nnz)
        return data

    def matrix(self, upper_weights: ArrayLike, lower_weights: ArrayLike, diagonal: ArrayLike,
               row_scale: ArrayLike | None = None) -> sp.csr_array:
        """CSR matrix with (lo, hi) = ``s[lo] · upper_weights[e]``, (hi, lo) = ``s[hi] · lower_weights[e]``
        and (v, v) = ``diagonal[v]``, where s = ``row_scale`` (default 1): per-row scaling for free."""
        matrix = sp.csr_array((self.data(upper_weights, lower_weights, diagonal, row_scale), self.indices,
                               self.indptr), shape=(self.n, self.n))
        matrix.has_sorted_indices = True
        matrix.has_canonical_format = True
        return matrix

    def row_sums(self, upper_weights: ArrayLike, lower_weights: ArrayLike) -> NDArray[np.float64]:
        """(V,) Σ over each row's off-diagonal entries."""
        return cast("NDArray[np.float64]",  # numpy types bincount as integer even with float weights
                    np.bincount(self.lo, weights=upper_weights, minlength=self.n)
                    + np.bincount(self.hi, weights=lower_weights, minlength=self.n))


def _values(values: ArrayLike, count: int) -> NDArray[np.float64]:
    """``values`` as a writable C float64 array of ``count`` entries (one kernel signature)."""
    array = np.asarray(values, dtype=np.float64)
    if array.shape == (count,) and array.flags.c_contiguous and array.flags.writeable:
        return array
    out = np.empty(count)
    out[...] = array
    return out


def _triangles(mesh: Mesh, what: str) -> NDArray[np.int32]:
    if mesh.n_faces and not mesh.is_triangle_mesh:
        raise NotTriangleMeshError(
            f"{what} needs a triangle mesh, but faces have degrees "
            f"{', '.join(map(str, np.unique(mesh.face_degrees)))}; call mesh.triangulate() first "
            "(or use weights 'uniform', 'inverse-length' or 'gaussian', which work on any polygon mesh)"
        )
    return mesh.faces


def _frozen(values: ArrayLike, dtype: DTypeLike) -> NDArray[Any]:
    """A read-only C-contiguous view (copy only if needed): kernels see one array type, one signature."""
    array: NDArray[Any] = np.ascontiguousarray(values, dtype=dtype).view()
    array.flags.writeable = False
    return array


@kernel
def _edge_slots(lo: NDArray[np.int32], hi: NDArray[np.int32], n_vertices: int) -> tuple[NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32], NDArray[np.int32]]:
    """CSR pattern of W + I for sorted edges: row r holds its lower neighbours (edges with
    hi == r, met in ascending lo order because the edges are sorted), the diagonal, then its
    upper neighbours (lo == r, ascending hi): canonical column order without a sort."""
    n_edges = lo.shape[0]
    indptr = np.zeros(n_vertices + 1, np.int32)
    n_lower = np.zeros(n_vertices, np.int32)
    for e in range(n_edges):
        n_lower[hi[e]] += 1
        indptr[lo[e] + 1] += 1
        indptr[hi[e] + 1] += 1
    for v in range(n_vertices):
        indptr[v + 1] += indptr[v] + 1
    diagonal = np.empty(n_vertices, np.int32)
    lower_fill = np.empty(n_vertices, np.int32)
    upper_fill = np.empty(n_vertices, np.int32)
    indices = np.empty(indptr[n_vertices], np.int32)
    for v in range(n_vertices):
        lower_fill[v] = indptr[v]
        diagonal[v] = indptr[v] + n_lower[v]
        upper_fill[v] = diagonal[v] + 1
        indices[diagonal[v]] = v
    upper = np.empty(n_edges, np.int32)
    lower = np.empty(n_edges, np.int32)
    for e in range(n_edges):
        a, b = lo[e], hi[e]
        upper[e] = upper_fill[a]
        indices[upper_fill[a]] = b
        upper_fill[a] += 1
        lower[e] = lower_fill[b]
        indices[lower_fill[b]] = a
        lower_fill[b] += 1
    return indptr, indices, upper, lower, diagonal


@kernel
def _fill_slots(upper: NDArray[np.int32], lower: NDArray[np.int32], diagonal: NDArray[np.int32], lo: NDArray[np.int32], hi: NDArray[np.int32], upper_weights: NDArray[np.float64],
                lower_weights: NDArray[np.float64], row_scale: NDArray[np.float64], diagonal_values: NDArray[np.float64], nnz: int) -> NDArray[np.float64]:
    data = np.empty(nnz)
    for e in range(lo.shape[0]):
        data[upper[e]] = row_scale[lo[e]] * upper_weights[e]
        data[lower[e]] = row_scale[hi[e]] * lower_weights[e]
    for v in range(diagonal.shape[0]):
        data[diagonal[v]] = diagonal_values[v]
    return data


# Per-triangle kernels: one pass, no (F, 3, 3) temporaries; measured 5-10x faster than the same
# formulas in numpy on 1.3M triangles (0.1 s against 0.5-1.0 s), which is most of the assembly.

@kernel
def _cotan_edge_weights(vertices: NDArray[np.float64], triangles: NDArray[np.int32], corner_edges: NDArray[np.int32], n_edges: int, bound: float) -> NDArray[np.float64]:
    weights = np.zeros(n_edges)
    for f in range(triangles.shape[0]):
        cot0, cot1, cot2, double_area = _triangle_cotangents(vertices, triangles[f, 0], triangles[f, 1],
                                                             triangles[f, 2], bound)
        if double_area > _TINY:
            # corner k's edge runs from corner k to corner k+1; its opposite angle is at corner k+2
            weights[corner_edges[3 * f]] += 0.5 * cot2
            weights[corner_edges[3 * f + 1]] += 0.5 * cot0
            weights[corner_edges[3 * f + 2]] += 0.5 * cot1
    return weights


@kernel
def _mixed_voronoi_areas(vertices: NDArray[np.float64], triangles: NDArray[np.int32], n_vertices: int, bound: float) -> NDArray[np.float64]:
    areas = np.zeros(n_vertices)
    for f in range(triangles.shape[0]):
        a, b, c = triangles[f, 0], triangles[f, 1], triangles[f, 2]
        cot_a, cot_b, cot_c, double_area = _triangle_cotangents(vertices, a, b, c, bound)
        if double_area <= _TINY:
            continue
        area = 0.5 * double_area
        if cot_a < 0.0 or cot_b < 0.0 or cot_c < 0.0:   # obtuse: half the area to the obtuse corner
            areas[a] += area * (0.5 if cot_a < 0.0 else 0.25)
            areas[b] += area * (0.5 if cot_b < 0.0 else 0.25)
            areas[c] += area * (0.5 if cot_c < 0.0 else 0.25)
        else:   # Voronoi region: (|ab|² cot c + |ac|² cot b) / 8 at a, and so on
            ab = _distance2(vertices, a, b)
            bc = _distance2(vertices, b, c)
            ca = _distance2(vertices, c, a)
            areas[a] += (ab * cot_c + ca * cot_b) / 8.0
            areas[b] += (bc * cot_a + ab * cot_c) / 8.0
            areas[c] += (ca * cot_b + bc * cot_a) / 8.0
    return areas


@kernel(inner=True)
def _triangle_cotangents(vertices: NDArray[np.float64], a: int, b: int, c: int, bound: float) -> tuple[float, float, float, float]:
    """Cotangents at corners a, b, c (clamped to ±bound) and the doubled area |(b−a) × (c−a)|."""
    ux, uy, uz = vertices[b, 0] - vertices[a, 0], vertices[b, 1] - vertices[a, 1], vertices[b, 2] - vertices[a, 2]
    vx, vy, vz = vertices[c, 0] - vertices[a, 0], vertices[c, 1] - vertices[a, 1], vertices[c, 2] - vertices[a, 2]
    wx, wy, wz = vx - ux, vy - uy, vz - uz   # c − b
    cx, cy, cz = uy * vz - uz * vy, uz * vx - ux * vz, ux * vy - uy * vx
    double_area = np.sqrt(cx * cx + cy * cy + cz * cz)
    if double_area <= _TINY:
        return 0.0, 0.0, 0.0, double_area
    cot_a = (ux * vx + uy * vy + uz * vz) / double_area
    cot_b = -(ux * wx + uy * wy + uz * wz) / double_area
    cot_c = (vx * wx + vy * wy + vz * wz) / double_area
    return (min(max(cot_a, -bound), bound), min(max(cot_b, -bound), bound), min(max(cot_c, -bound), bound),
            double_area)


@kernel(inner=True)
def _distance2(vertices: NDArray[np.float64], i: int, j: int) -> float:
    dx, dy, dz = vertices[i, 0] - vertices[j, 0], vertices[i, 1] - vertices[j, 1], vertices[i, 2] - vertices[j, 2]
    distance2: float = dx * dx + dy * dy + dz * dz
    return distance2
