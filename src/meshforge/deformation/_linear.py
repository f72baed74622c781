"""Linear Laplacian editing: δ-preservation (naive) and Sorkine et al.'s implicit similarity transforms.

Both minimise ‖A x − b‖² (+ ω² Σ_soft ‖x_c − u_c‖²) over the unknown vertices, the others
held: naive editing per coordinate with A = L (the row-normalised Laplacian) and b = δ = L V;
the similarity-invariant editor (LSE) in all 3n coordinates at once, with
A = L ⊗ I₃ − T, where the 3×3 blocks of T give T_i(V') δ_i as a linear function of the new
positions of vertex i's closed 1-ring (see :func:`similarity_operator`), and b = 0.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .._numba import kernel
from ..geometry.laplacian import EdgeOperator, edge_weights
from ..linalg import factorize
from ..mesh import Mesh

__all__ = ["delta_operator", "similarity_operator", "LeastSquares"]


def delta_operator(mesh: Mesh, weights: str) -> tuple[sp.csr_array, NDArray[np.float64]]:
    """(L, degree): the row-normalised Laplacian L = D⁻¹W − I, so (L V)_i = Σ_j w_ij (v_j − v_i) / Σ_j w_ij.

    Cotangent weights are clamped as PMP does and negative ones set to 0, which keeps every row a
    convex average (δ stays a difference from a weighted centroid).  Vertices with no positive
    weight have an empty row (``degree`` 0).
    """
    op = EdgeOperator(mesh.n_vertices, mesh.edges)
    w = edge_weights(mesh, weights, nonnegative=True)
    degree = op.row_sums(w, w)
    has = degree > 0
    inverse = np.divide(1.0, degree, out=np.zeros_like(degree), where=has)
    return op.matrix(w, w, -has.astype(float), row_scale=inverse), degree


def similarity_operator(laplacian: sp.csr_array, rest: NDArray[np.float64], deltas: NDArray[np.float64]
                        ) -> tuple[sp.csr_array, NDArray[np.bool_]]:
    """(3n, 3n) sparse T with (T vec(V'))_i = T_i(V') δ_i, and the (n,) bool mask of degenerate 1-rings.

    T_i = s I + [h]× (+ t) is the linearised similarity that best maps the closed 1-ring of
    vertex i (the pattern of row i of ``laplacian``) from ``rest`` to V' in least squares,
    (s, h, t) = (A_iᵀ A_i)⁻¹ A_iᵀ b'_i (Sorkine et al. 2004, eq. 9–10), so T_i δ_i =
    D(δ_i) (A_iᵀ A_i)⁻¹ A_iᵀ b'_i is linear in V'.  The 1-ring is centred on v_i and scaled to
    unit RMS radius first, which reparametrises t and rescales (s, h) without changing T_i δ_i
    and keeps A_iᵀ A_i well conditioned far from the origin.  A 1-ring whose points lie on a
    line (no similarity is determined) is flagged; its rows of T are zero.
    """
    indptr = np.ascontiguousarray(laplacian.indptr, dtype=np.int32)
    indices = np.ascontiguousarray(laplacian.indices, dtype=np.int32)
    blocks, degenerate = _similarity_blocks(indptr, indices, np.ascontiguousarray(rest, dtype=np.float64),
                                            np.ascontiguousarray(deltas, dtype=np.float64))
    n = len(indptr) - 1
    rows_of = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    a = np.arange(3)
    rows = (3 * rows_of[:, None, None] + a[None, :, None]) + np.zeros((1, 1, 3), dtype=np.int64)
    cols = (3 * indices.astype(np.int64)[:, None, None] + a[None, None, :]) + np.zeros((1, 3, 1), dtype=np.int64)
    matrix = sp.csr_array((blocks.ravel(), (rows.ravel(), cols.ravel())), shape=(3 * n, 3 * n))
    return matrix, degenerate.astype(bool)


class LeastSquares:
    """min ‖A_U x_U + A_K x_K − b‖² + ω² ‖x_S − u‖² over x_U, factorised once, solved per (x_K, u).

    ``unknown`` / ``known`` are column indices of A; ``soft`` indexes into ``unknown``.  The
    normal matrix A_Uᵀ A_U + ω² P_Sᵀ P_S is factorised at construction (one SuperLU
    factorisation, symmetric mode); :meth:`solve` then costs two sparse products and one
    back-substitution.
    """

    def __init__(self, matrix: sp.csr_array, rhs: NDArray[np.float64], unknown: NDArray[np.int64], known: NDArray[np.int64],
                 soft: NDArray[np.int64], omega: float, *, what: str) -> None:
        matrix = sp.csc_array(matrix)
        a_unknown = matrix[:, unknown]
        self._a_unknown_t = sp.csr_array(a_unknown.T)
        self._a_known = sp.csr_array(matrix[:, known])
        self._rhs = rhs
        self._soft = soft
        self._omega2 = omega * omega
        normal = sp.csc_array(self._a_unknown_t @ a_unknown)
        if len(soft):
            normal = normal + sp.csc_array((np.full(len(soft), self._omega2), (soft, soft)), shape=normal.shape)
        self._solve = factorize(normal, symmetric=True, what=what)

    def solve(self, known_values: NDArray[np.float64], soft_targets: NDArray[np.float64]) -> NDArray[np.float64]:
        residual = self._rhs - self._a_known @ known_values
        rhs = self._a_unknown_t @ residual
        if len(self._soft):
            np.add.at(rhs, self._soft, self._omega2 * soft_targets)
        return self._solve(rhs)


@kernel
def _similarity_blocks(indptr: NDArray[np.int32], indices: NDArray[np.int32], points: NDArray[np.float64],
                       deltas: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int8]]:
    """The 3×3 blocks D(δ̂_i) (A_iᵀA_i)⁻¹ A_kᵀ for every (i, k) of the pattern; status 1 where degenerate."""
    n = indptr.shape[0] - 1
    blocks = np.zeros((indices.shape[0], 3, 3))
    degenerate = np.zeros(n, np.int8)
    normal = np.empty((7, 7))
    inverse = np.empty((7, 7))
    a = np.empty((3, 7))
    dg = np.empty((3, 7))
    q = np.empty(3)
    for i in range(n):
        start, stop = indptr[i], indptr[i + 1]
        count = stop - start
        radius2 = 0.0
        for slot in range(start, stop):
            k = indices[slot]
            for c in range(3):
                d = points[k, c] - points[i, c]
                radius2 += d * d
        if count < 3 or radius2 <= 0.0:
            degenerate[i] = 1
            continue
        scale = 1.0 / np.sqrt(radius2 / count)
        normal[:, :] = 0.0
        for slot in range(start, stop):
            k = indices[slot]
            for c in range(3):
                q[c] = (points[k, c] - points[i, c]) * scale
            _similarity_rows(q, a)
            for r in range(7):
                for s in range(r, 7):
                    normal[r, s] += a[0, r] * a[0, s] + a[1, r] * a[1, s] + a[2, r] * a[2, s]
        for r in range(7):
            for s in range(r):
                normal[r, s] = normal[s, r]
        if not _spd_inverse(normal, inverse, 1e-10 * count):
            degenerate[i] = 1
            continue
        for c in range(3):
            q[c] = deltas[i, c] * scale
        _similarity_rows(q, a)
        for c in range(3):       # D(δ̂): the linear part of A's rows (no translation)
            a[c, 4] = 0.0
            a[c, 5] = 0.0
            a[c, 6] = 0.0
        for r in range(3):
            for s in range(7):
                total = 0.0
                for m in range(4):
                    total += a[r, m] * inverse[m, s]
                dg[r, s] = total
        for slot in range(start, stop):
            k = indices[slot]
            for c in range(3):
                q[c] = (points[k, c] - points[i, c]) * scale
            _similarity_rows(q, a)
            for r in range(3):
                for c in range(3):
                    total = 0.0
                    for m in range(7):
                        total += dg[r, m] * a[c, m]
                    blocks[slot, r, c] = total
    return blocks, degenerate


@kernel(inner=True)
def _similarity_rows(p: NDArray[np.float64], a: NDArray[np.float64]) -> None:
    """The three rows of A for point p: T p = s p + h × p + t with unknowns (s, h1, h2, h3, tx, ty, tz)."""
    x, y, z = p[0], p[1], p[2]
    a[0, 0], a[0, 1], a[0, 2], a[0, 3], a[0, 4], a[0, 5], a[0, 6] = x, 0.0, z, -y, 1.0, 0.0, 0.0
    a[1, 0], a[1, 1], a[1, 2], a[1, 3], a[1, 4], a[1, 5], a[1, 6] = y, -z, 0.0, x, 0.0, 1.0, 0.0
    a[2, 0], a[2, 1], a[2, 2], a[2, 3], a[2, 4], a[2, 5], a[2, 6] = z, y, -x, 0.0, 0.0, 0.0, 1.0


@kernel(inner=True)
def _spd_inverse(matrix: NDArray[np.float64], inverse: NDArray[np.float64], pivot_floor: float) -> bool:
    """Inverse of a small SPD matrix by Cholesky; False if a pivot is not above ``pivot_floor``."""
    size = matrix.shape[0]
    lower = np.zeros((size, size))
    for j in range(size):
        total = matrix[j, j]
        for m in range(j):
            total -= lower[j, m] * lower[j, m]
        if total <= pivot_floor:
            return False
        lower[j, j] = np.sqrt(total)
        for r in range(j + 1, size):
            value = matrix[r, j]
            for m in range(j):
                value -= lower[r, m] * lower[j, m]
            lower[r, j] = value / lower[j, j]
    for col in range(size):        # solve L Lᵀ x = e_col
        y = np.zeros(size)
        for r in range(size):
            value = 1.0 if r == col else 0.0
            for m in range(r):
                value -= lower[r, m] * y[m]
            y[r] = value / lower[r, r]
        for r in range(size - 1, -1, -1):
            value = y[r]
            for m in range(r + 1, size):
                value -= lower[m, r] * inverse[m, col]
            inverse[r, col] = value / lower[r, r]
    return True
