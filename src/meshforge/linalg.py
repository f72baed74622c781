"""Sparse solvers for the symmetric positive definite systems of geometry processing.

Smoothing, fairing, deformation and spectral processing all solve systems like
(M − t L) X = b or (L M⁻¹ L) X = b with one sparse matrix and the three coordinates as
right-hand sides, often many times with the same matrix.  Two tools:

- :func:`factorize` — one sparse LU factorisation (SuperLU through scipy), returned as a solve
  function; symmetric systems use SuperLU's symmetric mode (minimum-degree ordering of
  AᵀA + A, diagonal pivots), which kept the factors about 2x smaller than the default COLAMD
  ordering on the smoothing systems measured (docs/smoothing.md);
  with ``triangular=True`` the factors are held as CSR triangular matrices and solved by one numba
  kernel for all right-hand-side columns at once, permutations applied in the same pass (no
  SuperLU call per solve: 2x faster for the many small three-column back-substitutions of
  iterative methods, ARAP's global step on bunny.obj);
- :class:`SPDSolver` — repeated solves with one SPD matrix: the factorisation, or conjugate
  gradients with a Jacobi preconditioner on all right-hand-side columns at once, warm-started,
  falling back to the factorisation when CG does not converge.

A singular matrix raises :class:`~meshforge.errors.SolverError` (typically a connected part
with no fixed vertex: a Laplacian then knows positions only up to a translation).

References: Y. Saad, *Iterative Methods for Sparse Linear Systems*, 2nd ed., SIAM 2003
(preconditioned CG, §9.2); J. W. Demmel, S. C. Eisenstat, J. R. Gilbert, X. S. Li,
J. W. H. Liu, "A supernodal approach to sparse partial pivoting", SIAM J. Matrix Anal. Appl.
20(3), 1999 (SuperLU).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._numba import kernel
from .errors import ParameterError, SolverError

if TYPE_CHECKING:
    from scipy.sparse import sparray, spmatrix  # no type information: Any to mypy

Solve = Callable[[NDArray[np.float64]], NDArray[np.float64]]
"""``b ↦ A⁻¹ b`` for (n,) or (n, k) right-hand sides: what :func:`factorize` returns."""

__all__ = ["factorize", "lu_solve", "SPDSolver", "SOLVERS", "DIRECT_LIMIT", "CG_TOLERANCE"]

SOLVERS = ("auto", "direct", "cg")
"""The ``solver`` choices of :class:`SPDSolver`."""
DIRECT_LIMIT = 5_000
"""Default for ``solver="auto"``: factorise systems of at most this many unknowns, CG above."""
CG_TOLERANCE = 1e-10
"""CG stops when every column's residual is at most this times its right-hand side's norm."""


def factorize(matrix: sparray | spmatrix | ArrayLike, *, symmetric: bool, what: str = "solve",
              triangular: bool = False) -> Solve:
    """A solve function ``b ↦ A⁻¹ b`` for the sparse square ``matrix`` A, factorised once (SuperLU).

    P_r A P_c = L U; a solve is x = P_c U⁻¹ L⁻¹ P_r b.

    Parameters
    ----------
    matrix : scipy sparse matrix or array, (n, n)
    symmetric : bool
        A is symmetric: use SuperLU's symmetric mode (minimum-degree ordering of AᵀA + A, no
        off-diagonal pivoting).
    what : str
        What is being solved, for the error message.
    triangular : bool, default False
        Hold L and U as CSR matrices and solve with one numba kernel (forward and back
        substitution, both permutations, all columns in one pass) instead of SuperLU's solve:
        for many repeated solves with few columns, where SuperLU's per-call overheads and copies
        dominate.

    Returns
    -------
    callable
        ``solve(b)`` for (n,) or (n, k) right-hand sides.

    Raises
    ------
    SolverError
        The matrix is singular.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    matrix = sp.csc_matrix(matrix)
    try:
        if symmetric:
            lu = spla.splu(matrix, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True})
        else:
            lu = spla.splu(matrix)
    except RuntimeError as error:  # "Factor is exactly singular"
        raise SolverError(f"{what}: the sparse system is singular ({error}); "
                          "fix at least one vertex per connected component") from None
    if not triangular:
        solve: Solve = lu.solve
        return solve
    return _triangular_solve(lu.L, lu.U, lu.perm_r, lu.perm_c)


def _triangular_solve(lower: Any, upper: Any, perm_r: NDArray[np.integer[Any]],
                      perm_c: NDArray[np.integer[Any]]) -> Solve:
    """``b ↦ P_c U⁻¹ L⁻¹ P_r b`` with L (lower) and U (upper) triangular, as one kernel call."""
    import scipy.sparse as sp

    lower, upper = sp.csr_array(lower), sp.csr_array(upper)
    lower.sort_indices()
    upper.sort_indices()
    n = lower.shape[0]
    rows = np.arange(n)
    # sorted CSR rows: L's diagonal is its row's last entry, U's its first (SuperLU stores both)
    last, first = lower.indptr[1:] - 1, upper.indptr[:-1]
    if (n and (np.any(np.diff(lower.indptr) == 0) or np.any(np.diff(upper.indptr) == 0)
               or not np.array_equal(lower.indices[last], rows) or not np.array_equal(upper.indices[first], rows))):
        raise SolverError("factorize: a triangular factor has no stored diagonal")   # pragma: no cover
    arrays = (lower.indptr.astype(np.int64), lower.indices.astype(np.int32), lower.data.astype(np.float64),
              upper.indptr.astype(np.int64), upper.indices.astype(np.int32), upper.data.astype(np.float64),
              np.asarray(perm_r, dtype=np.int64), np.asarray(perm_c, dtype=np.int64))

    def solve(rhs: NDArray[np.float64]) -> NDArray[np.float64]:
        b = np.asarray(rhs, dtype=np.float64)
        columns = b.reshape(n, -1)
        k = columns.shape[1]
        if k == 3:
            out = np.empty((n, 3))
            lu_solve(*arrays, np.ascontiguousarray(columns), out, np.empty((n, 3)))
            return out.reshape(b.shape)
        padded = np.zeros((n, -(-k // 3) * 3))          # other counts: three columns at a time
        padded[:, :k] = columns
        result = np.empty_like(padded)
        work = np.empty((n, 3))
        for start in range(0, padded.shape[1], 3):
            block = np.ascontiguousarray(padded[:, start:start + 3])
            out = np.empty((n, 3))
            lu_solve(*arrays, block, out, work)
            result[:, start:start + 3] = out
        solved: NDArray[np.float64] = result[:, :k].reshape(b.shape)
        return solved

    return solve


@kernel
def lu_solve(lower_indptr: NDArray[np.int64], lower_indices: NDArray[np.int32], lower_data: NDArray[np.float64],
             upper_indptr: NDArray[np.int64], upper_indices: NDArray[np.int32], upper_data: NDArray[np.float64],
             perm_r: NDArray[np.int64], perm_c: NDArray[np.int64], b: NDArray[np.float64],
             out: NDArray[np.float64], work: NDArray[np.float64]) -> None:
    """``out`` ← P_c U⁻¹ L⁻¹ P_r ``b`` for (n, 3) ``b``, L and U as sorted CSR triangles (the diagonal
    last in each row of L, first in each row of U): row i of P_r b is b[j] with perm_r[j] = i,
    row i of P_c y is y[perm_c[i]].  ``work``: (n, 3) buffer.  Three columns (x, y, z) held as
    scalars in the inner loops: 1.7x faster than a loop over k columns; other column counts are
    solved three at a time."""
    n = b.shape[0]
    for i in range(n):
        work[perm_r[i], 0], work[perm_r[i], 1], work[perm_r[i], 2] = b[i, 0], b[i, 1], b[i, 2]
    for i in range(n):                              # forward substitution, L y = P_r b
        end = lower_indptr[i + 1] - 1
        _eliminate(lower_indices, lower_data, lower_indptr[i], end, work, i, lower_data[end])
    for i in range(n - 1, -1, -1):                  # back substitution, U z = y
        start = upper_indptr[i]
        _eliminate(upper_indices, upper_data, start + 1, upper_indptr[i + 1], work, i, upper_data[start])
    for i in range(n):
        out[i, 0], out[i, 1], out[i, 2] = work[perm_c[i], 0], work[perm_c[i], 1], work[perm_c[i], 2]


@kernel(inner=True)
def _eliminate(indices: NDArray[np.int32], data: NDArray[np.float64], start: int, end: int,
               work: NDArray[np.float64], i: int, diagonal: float) -> None:
    """Row i of a triangular solve: work[i] ← (work[i] − Σ_p data[p] work[indices[p]]) / diagonal over
    the entries start ≤ p < end (the row's off-diagonal part), the three columns as scalars."""
    s0, s1, s2 = work[i, 0], work[i, 1], work[i, 2]
    for p in range(start, end):
        j, value = indices[p], data[p]
        s0 -= value * work[j, 0]
        s1 -= value * work[j, 1]
        s2 -= value * work[j, 2]
    work[i, 0], work[i, 1], work[i, 2] = s0 / diagonal, s1 / diagonal, s2 / diagonal


class SPDSolver:
    """Repeated solves with one symmetric positive definite matrix, all right-hand-side columns at once.

    ``solver="direct"``: one SuperLU factorisation (:func:`factorize`), reused by every
    :meth:`solve`.  ``"cg"``: conjugate gradients with a Jacobi (diagonal) preconditioner on
    all columns together, warm-started from ``x0``, to a residual of :data:`CG_TOLERANCE`
    relative to the right-hand side; if that fails within 10·√n + 100 steps it falls back to
    the factorisation (and keeps it for later solves).  ``"auto"`` picks direct up to
    ``direct_limit`` unknowns (and for non-symmetric systems), CG above: each caller sets the
    limit it measured, since the crossover depends on how many CG steps its systems need
    (docs/smoothing.md: 30–35 for the global least-squares normal equations, 50–130 for the
    implicit cotan system of an irregular scan).

    Parameters
    ----------
    matrix : scipy sparse matrix or array, (n, n)
    solver : {"auto", "direct", "cg"}, default "auto"
    what : str
        What is being solved, for error messages.
    symmetric : bool, default True
        False for a non-symmetric matrix (always factorised then).
    direct_limit : int, default :data:`DIRECT_LIMIT`

    Attributes
    ----------
    method : str
        "direct" or "cg", as chosen (becomes "direct" after a CG fallback).
    iterations : list of int
        CG steps of each CG solve.
    """

    def __init__(self, matrix: sparray | spmatrix | ArrayLike, *, solver: str = "auto", what: str = "solve",
                 symmetric: bool = True, direct_limit: int = DIRECT_LIMIT) -> None:
        import scipy.sparse as sp

        if solver not in SOLVERS:
            raise ParameterError(f"unknown solver {solver!r}; choose one of {', '.join(SOLVERS)}")
        self.matrix = sp.csr_array(matrix)
        self.what = what
        self.symmetric = symmetric
        n = self.matrix.shape[0]
        self.method = solver if solver != "auto" else ("direct" if n <= direct_limit or not symmetric else "cg")
        self._direct: Solve | None = None
        self.iterations: list[int] = []
        if self.method == "direct":
            self._direct = factorize(self.matrix, symmetric=symmetric, what=what)
        else:
            diagonal = self.matrix.diagonal()
            if not np.all(diagonal > 0):
                raise SolverError(f"{what}: the matrix is not positive definite (non-positive diagonal)")
            self._inverse_diagonal = 1.0 / diagonal
            self._max_steps = int(10 * np.sqrt(n)) + 100

    def solve(self, rhs: np.ndarray, x0: np.ndarray | None = None) -> np.ndarray:
        """A⁻¹ ``rhs`` for an (n, k) right-hand side (``x0``: the CG start, e.g. the previous solution)."""
        if self.method == "cg":
            x = self._cg(rhs, x0)
            if x is not None:
                return x
            self.method = "direct"   # did not converge: fall back, and stay there for later solves
            self._direct = factorize(self.matrix, symmetric=self.symmetric, what=self.what)
        assert self._direct is not None, "the direct method always has its factorisation"
        return self._direct(rhs)

    def _cg(self, b: NDArray[np.float64], x0: ArrayLike | None) -> NDArray[np.float64] | None:
        A, dinv = self.matrix, self._inverse_diagonal[:, None]
        x = np.zeros_like(b) if x0 is None else np.array(x0, dtype=float)
        r = b - A @ x
        b_norm = np.linalg.norm(b, axis=0)
        tolerance = CG_TOLERANCE * np.maximum(b_norm, max(b_norm.max(), np.finfo(float).tiny))
        z = dinv * r
        p = z.copy()
        rz = np.einsum("ij,ij->j", r, z)
        for step in range(self._max_steps + 1):
            if np.all(np.linalg.norm(r, axis=0) <= tolerance):
                self.iterations.append(step)
                return x
            Ap = A @ p
            pAp = np.einsum("ij,ij->j", p, Ap)
            alpha = np.divide(rz, pAp, out=np.zeros_like(rz), where=pAp > 0)
            x += alpha * p
            r -= alpha * Ap
            z = dinv * r
            rz_next = np.einsum("ij,ij->j", r, z)
            beta = np.divide(rz_next, rz, out=np.zeros_like(rz), where=rz > 0)
            rz = rz_next
            p = z + beta * p
        return None
