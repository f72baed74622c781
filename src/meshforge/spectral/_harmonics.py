"""The manifold harmonics basis: the k smallest eigenpairs of −L φ = λ M φ (Vallet & Lévy 2008).

Steps of :func:`manifold_harmonics`:

1. Assemble the operator pair on the vertices that carry area: the cotangent stiffness matrix
   −L (unclamped, so that it is positive semi-definite) and the lumped mass M (mixed Voronoi
   areas by default), or the combinatorial pair −L = D − W, M = I of Karni & Gotsman 2000.
2. Solve for the k eigenpairs of smallest λ: a dense symmetric solve (LAPACK, in the standard
   form M^{-1/2}(−L)M^{-1/2}) for small meshes, otherwise ARPACK's Lanczos in shift-invert mode about a small negative shift
   σ, with the shifted matrix −L − σM (positive definite) factorised once by
   :func:`meshforge.linalg.factorize`.
3. Sparse only: Rayleigh-Ritz in the span found (M-orthonormalise the vectors, diagonalise the
   k×k projected problem), so the basis is M-orthonormal to rounding inside repeated
   eigenvalues too.  Then fix each vector's sign (its largest entry positive) so runs are
   reproducible.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from typing import TYPE_CHECKING, SupportsIndex

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, SolverError
from ..mesh import Mesh

if TYPE_CHECKING:
    import scipy.sparse as sp

__all__ = ["ManifoldHarmonics", "manifold_harmonics", "OPERATORS", "MASSES", "METHODS", "DENSE_LIMIT",
           "MAX_BASIS_ENTRIES", "spectral_operators"]

OPERATORS = ("cotan", "uniform")
"""``weights``: the cotangent Laplacian with a mass matrix (manifold harmonics) or the graph Laplacian."""
MASSES = ("voronoi", "barycentric")
"""``mass`` for ``weights="cotan"``: the lumped mass matrices of :func:`meshforge.geometry.laplacian.mass_matrix`."""
METHODS = ("auto", "sparse", "dense")
DENSE_LIMIT = 2_000
"""Vertices up to which ``method="auto"`` solves densely (all eigenpairs, O(n³): 2,000 vertices take
about a second) and above which ``method="dense"`` is refused (the n×n matrices grow past 32 MB)."""
SPARSE_SHARE = 0.5
"""Shift-invert Lanczos is asked for at most this share of the eigenpairs (ARPACK needs k < n and
2k + 1 Lanczos vectors; near k = n it costs more than a dense solve)."""
MAX_BASIS_ENTRIES = 300_000_000
"""Largest n × (2k + 1) the sparse solver may hold: ARPACK keeps 2k + 1 Lanczos vectors of length n
(2.4 GB of float64 at this limit)."""


@dataclass(frozen=True)
class ManifoldHarmonics:
    """The first k eigenpairs of −L φ = λ M φ: an M-orthonormal basis of functions on the vertices.

    ``basis[:, i]`` is φ_i (zero on vertices without area: unreferenced vertices, or vertices of
    degenerate faces only), ``eigenvalues[i]`` = λ_i ascending (λ_0 = 0 on each connected
    component), and ``areas`` the diagonal of M, so that basisᵀ diag(areas) basis = I.
    """

    eigenvalues: NDArray[np.float64]
    basis: NDArray[np.float64]
    areas: NDArray[np.float64]
    weights: str
    mass: str | None
    method: str
    """How the eigenpairs were found: "dense" (LAPACK) or "sparse" (shift-invert Lanczos)."""
    seconds: float
    details: dict[str, object] = field(default_factory=dict)

    @property
    def modes(self) -> int:
        return len(self.eigenvalues)

    @property
    def frequencies(self) -> NDArray[np.float64]:
        """ω_i = √λ_i, Vallet & Lévy's frequency of mode i (a length⁻¹ for cotan weights)."""
        return np.sqrt(np.maximum(self.eigenvalues, 0.0))

    def coefficients(self, values: ArrayLike) -> NDArray[np.float64]:
        """The manifold harmonic transform c_i = φ_iᵀ M f of per-vertex ``values`` (V,) or (V, d)."""
        array = np.asarray(values, dtype=np.float64)
        if array.shape[0] != len(self.areas):
            raise ParameterError(f"values must have one row per vertex ({len(self.areas)}), got shape {array.shape}")
        weighted = array * (self.areas if array.ndim == 1 else self.areas[:, None])
        return self.basis.T @ weighted

    def reconstruct(self, coefficients: ArrayLike) -> NDArray[np.float64]:
        """The inverse transform Σ_i c_i φ_i: (k,) or (k, d) coefficients to per-vertex values."""
        array = np.asarray(coefficients, dtype=np.float64)
        if array.shape[0] != self.modes:
            raise ParameterError(f"coefficients must have one row per mode ({self.modes}), "
                                 f"got shape {array.shape}")
        return self.basis @ array

    def to_dict(self) -> dict[str, object]:
        positive = self.eigenvalues[self.eigenvalues > 1e-9 * max(abs(self.eigenvalues[-1]), 1e-300)]
        return {"modes": self.modes, "weights": self.weights, "mass": self.mass, "method": self.method,
                "smallest_eigenvalue": float(self.eigenvalues[0]), "largest_eigenvalue": float(self.eigenvalues[-1]),
                "first_nonzero_eigenvalue": float(positive[0]) if len(positive) else None,
                "seconds": round(self.seconds, 6), **self.details}


def manifold_harmonics(mesh: Mesh, *, modes: int = 100, weights: str = "cotan", mass: str = "voronoi",
                       method: str = "auto") -> ManifoldHarmonics:
    """The ``modes`` eigenpairs of smallest eigenvalue of −L φ = λ M φ, M-orthonormal (manifold harmonics).

    L is the cotangent Laplacian (negative semi-definite, L = W − D) and M the lumped mass
    matrix, so that −M⁻¹L discretises the Laplace-Beltrami operator −Δ and the eigenvectors,
    normalised so that φ_iᵀ M φ_j = δ_ij, sample its eigenfunctions: B. Vallet, B. Lévy,
    "Spectral geometry processing with manifold harmonics", Computer Graphics Forum 27(2)
    (Eurographics 2008).  On the unit sphere λ = l(l + 1) with multiplicity 2l + 1.
    ``weights="uniform"`` gives the basis of the connectivity alone, the graph Laplacian D − W
    with M = I, as in Z. Karni, C. Gotsman, "Spectral compression of mesh geometry",
    SIGGRAPH 2000.

    Parameters
    ----------
    mesh : Mesh
        Polygon faces are fan-triangulated for the cotan operator (the vertices, and so the
        basis, are the mesh's own).  Vertices without area get zero rows.
    modes : int, default 100
        k, the number of eigenpairs (1 ≤ k ≤ the number of vertices with area).
    weights : {"cotan", "uniform"}, default "cotan"
    mass : {"voronoi", "barycentric"}, default "voronoi"
        Lumped mass of the cotan operator: mixed Voronoi areas (Meyer et al. 2003) or a third of
        each triangle's area per corner (ignored for uniform weights, where M = I).
    method : {"auto", "sparse", "dense"}, default "auto"
        "dense": all eigenpairs by LAPACK, up to :data:`DENSE_LIMIT` vertices.  "sparse":
        shift-invert Lanczos (ARPACK) for k at most half the vertices.  "auto": dense up to
        :data:`DENSE_LIMIT` vertices, sparse above.

    Raises
    ------
    ParameterError
        ``modes`` out of range, or more modes than either solver may take on this mesh: a dense
        solve above :data:`DENSE_LIMIT` vertices, or a sparse one past half the vertices or past
        :data:`MAX_BASIS_ENTRIES` (the message names the mesh size and the limit).
    SolverError
        The eigen solver did not converge.
    """
    if weights not in OPERATORS:
        raise ParameterError(f"unknown weights {weights!r} for spectral processing; choose one of {', '.join(OPERATORS)}")
    if weights == "cotan" and mass not in MASSES:
        raise ParameterError(f"unknown mass {mass!r}; choose one of {', '.join(MASSES)}")
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    started = time.perf_counter()
    stiffness, areas = spectral_operators(mesh, weights=weights, mass=mass)
    active = np.flatnonzero(areas > 0)
    n = len(active)
    k = _check_modes(modes, n)
    chosen = _choose_method(method, n, k)
    A = stiffness[active][:, active]
    a = areas[active]
    if chosen == "dense":
        values, vectors = _dense_eigenpairs(A, a, k)
    else:
        values, vectors = _rayleigh_ritz(A, a, *_sparse_eigenpairs(A, a, k, mesh_area=float(a.sum())))
    vectors = _fixed_signs(vectors)
    basis = np.zeros((mesh.n_vertices, k))
    basis[active] = vectors
    return ManifoldHarmonics(eigenvalues=values, basis=basis, areas=areas, weights=weights,
                             mass=mass if weights == "cotan" else None, method=chosen,
                             seconds=time.perf_counter() - started,
                             details={"vertices_with_area": n})


def spectral_operators(mesh: Mesh, *, weights: str = "cotan", mass: str = "voronoi") -> tuple[sp.csr_array, NDArray[np.float64]]:
    """(−L as CSR, (V,) lumped masses): the positive semi-definite pair of :func:`manifold_harmonics`.

    Cotan: the unclamped cotangent stiffness matrix (clamping can make it indefinite) and
    :func:`~meshforge.geometry.laplacian.vertex_areas` of kind ``mass``.  Uniform: D − W and a
    mass of 1 on every vertex with an edge (0 on isolated vertices).
    """
    from ..geometry.laplacian import laplacian, vertex_areas

    if weights == "uniform":
        stiffness = -laplacian(mesh, "uniform")
        areas = (stiffness.diagonal() > 0).astype(np.float64)
        return stiffness.tocsr(), areas
    triangles = mesh if mesh.is_triangle_mesh or not mesh.n_faces else mesh.triangulate()
    stiffness = -laplacian(triangles, "cotan", clamp=False)
    return stiffness.tocsr(), vertex_areas(triangles, mass)


def _check_modes(modes: SupportsIndex | float, n: int) -> int:
    if isinstance(modes, bool) or int(modes) != modes:
        raise ParameterError(f"modes must be a positive integer, got {modes!r}")
    modes = int(modes)
    if n == 0:
        raise ParameterError("the mesh has no face of positive area: it has no manifold harmonics")
    if not 1 <= modes <= n:
        raise ParameterError(f"modes must lie in 1..{n} (the vertices with area), got {modes}")
    return modes


def _choose_method(method: str, n: int, k: int) -> str:
    if method == "auto":
        method = "dense" if n <= DENSE_LIMIT else "sparse"
    if method == "dense":
        if n > DENSE_LIMIT:
            raise ParameterError(
                f"modes={k} with method='dense' needs a dense {n}x{n} eigen solve; the dense solver takes "
                f"at most DENSE_LIMIT={DENSE_LIMIT} vertices (use method='sparse' with modes <= {int(SPARSE_SHARE * n)})")
        return "dense"
    if k > SPARSE_SHARE * n:
        hint = "use method='dense'" if n <= DENSE_LIMIT else f"the dense solver takes at most {DENSE_LIMIT} vertices"
        raise ParameterError(
            f"modes={k} on a mesh of {n} vertices with area: the sparse solver finds at most "
            f"{int(SPARSE_SHARE * n)} (half the vertices); {hint}")
    if n * (2 * k + 1) > MAX_BASIS_ENTRIES:
        raise ParameterError(
            f"modes={k} on a mesh of {n} vertices needs {n * (2 * k + 1):,} Lanczos vector entries "
            f"({8 * n * (2 * k + 1) / 1e9:.1f} GB), past MAX_BASIS_ENTRIES={MAX_BASIS_ENTRIES:,}: "
            f"ask for at most {MAX_BASIS_ENTRIES // n // 2 - 1} modes or decimate the mesh first")
    return "sparse"


def _dense_eigenpairs(A: sp.csr_array, areas: NDArray[np.float64], k: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The k smallest eigenpairs of the pencil (A, diag(areas)) by LAPACK, in the standard form.

    With M diagonal, A φ = λ M φ is S y = λ y for S = M^{-1/2} A M^{-1/2} and φ = M^{-1/2} y, so
    orthonormal y give M-orthonormal φ.  The relatively robust representation driver (evr)
    finds a few eigenpairs, divide and conquer (evd) all of them, each the faster at its end.
    """
    import scipy.linalg as la

    inverse_root = 1.0 / np.sqrt(areas)
    S = A.toarray()
    S *= inverse_root[:, None]
    S *= inverse_root[None, :]
    try:
        if 2 * k < len(areas):
            values, y = la.eigh(S, driver="evr", subset_by_index=[0, k - 1], overwrite_a=True)
        else:
            values, y = la.eigh(S, driver="evd", overwrite_a=True)
            values, y = values[:k], y[:, :k]
    except la.LinAlgError as error:
        raise SolverError(f"manifold harmonics: the dense eigen solve failed ({error})") from None
    return values, y * inverse_root[:, None]


def _sparse_eigenpairs(A: sp.csr_array, areas: NDArray[np.float64], k: int, *, mesh_area: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The k eigenpairs of smallest λ by shift-invert Lanczos about σ < 0 (−L − σM is positive definite).

    σ = −0.01 · 4π / area is a hundredth of the first non-zero eigenvalue of a sphere of the same
    area (Weyl's law puts λ_i near 4π i / area on any surface), so the shift is scale-free, far
    enough from 0 for a well-conditioned factorisation, and much nearer to the wanted eigenvalues
    than to the rest.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from ..linalg import factorize

    M = sp.diags_array(areas, format="csr")
    sigma = -0.01 * 4.0 * np.pi / mesh_area
    solve = factorize((A - sigma * M).tocsc(), symmetric=True, what="manifold harmonics (shift-invert)")
    inverse = spla.LinearOperator(A.shape, matvec=solve, dtype=np.float64)
    rng = np.random.default_rng(0)  # ARPACK's own random start vector differs run to run
    try:
        values, vectors = spla.eigsh(A, k=k, M=M, sigma=sigma, which="LM", OPinv=inverse,
                                     v0=rng.standard_normal(A.shape[0]))
    except spla.ArpackNoConvergence as error:
        raise SolverError(f"manifold harmonics: ARPACK did not converge for {k} modes "
                          f"({len(error.eigenvalues)} converged)") from None
    return values, vectors


def _rayleigh_ritz(A: sp.csr_array, areas: NDArray[np.float64], _values: NDArray[np.float64], vectors: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Eigenpairs of the pencil restricted to span(vectors): an M-orthonormal basis to rounding.

    ARPACK's vectors are M-orthonormal only to its tolerance, and inside a repeated eigenvalue
    (the 2l + 1 harmonics of degree l on a sphere) any rotation of them is as good: projecting
    the problem on their span and solving the k×k problem exactly fixes both.
    """
    import scipy.linalg as la

    gram = vectors.T @ (vectors * areas[:, None])
    try:
        factor = la.cholesky((gram + gram.T) / 2, lower=False)
    except la.LinAlgError:
        raise SolverError("manifold harmonics: the eigenvectors found are linearly dependent") from None
    Q = la.solve_triangular(factor, vectors.T, trans="T", lower=False).T   # Qᵀ M Q = I
    projected = Q.T @ (A @ Q)
    values, rotation = la.eigh((projected + projected.T) / 2)
    return values, Q @ rotation


def _fixed_signs(basis: NDArray[np.float64]) -> NDArray[np.float64]:
    """Each vector with its entry of largest magnitude positive (eigenvectors have no sign of their own)."""
    rows = np.abs(basis).argmax(axis=0)
    return basis * np.where(basis[rows, np.arange(basis.shape[1])] < 0, -1.0, 1.0)
