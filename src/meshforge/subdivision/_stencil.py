"""Sparse stencils: the linear map of one subdivision step, applied directly or as a matrix.

A subdivision step computes every new point as a fixed weighted sum of old points.  A
:class:`Stencil` holds those sums as *blocks*: a dense block gives each of ``m`` rows exactly
``k`` terms (edge points: two endpoints and two wings), a scattered block gives rows any
number of terms (vertex points: one term per incident edge).  :meth:`Stencil.apply` stacks
the blocks into one COO matrix and multiplies (scipy's COO product needs no sort and adds
duplicates: measured 10x faster here than gathers plus ``bincount``);
:meth:`Stencil.matrix` is the same COO matrix converted to CSR, so the matrix ``S`` a user
gets (``new = S @ old``) is exactly the map the positions went through.

:class:`Step` chains an optional *pre* stencil (face points of Catmull-Clark, √3) in front of
the main one: ``new = main @ [old; pre @ old]``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["Stencil", "Step", "chain_matrices"]


class Stencil:
    """A linear map from ``n_in`` old points to ``n_out`` new points, built block by block."""

    def __init__(self, n_out: int, n_in: int):
        self.n_out = int(n_out)
        self.n_in = int(n_in)
        self._dense: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._scattered: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []

    def dense(self, rows, cols, weights) -> "Stencil":
        """Rows ``rows`` (m,) get ``sum_j weights[:, j] * X[cols[:, j]]``; ``cols`` is (m, k).

        ``weights`` is (m, k) or (k,) (the same weights for every row); with a 1-D ``cols``
        (one term per row) it is (m,) or a scalar.  Terms of all blocks add up.
        """
        rows = np.asarray(rows)
        cols = np.asarray(cols)
        weights = np.asarray(weights, dtype=np.float64)
        if cols.ndim == 1:  # one term per row: weights are per row (or one scalar)
            cols = cols[:, None]
            weights = weights.reshape(-1, 1)
        weights = np.broadcast_to(weights, cols.shape)
        if len(rows):
            self._dense.append((rows, cols, weights))
        return self

    def scattered(self, rows, cols, weights) -> "Stencil":
        """Add ``weights[i] * X[cols[i]]`` to row ``rows[i]`` for every i (rows may repeat)."""
        rows = np.asarray(rows)
        if len(rows):
            weights = np.broadcast_to(np.asarray(weights, dtype=np.float64), rows.shape)
            self._scattered.append((rows, np.asarray(cols), weights))
        return self

    def apply(self, X: np.ndarray) -> np.ndarray:
        """``S @ X`` for ``X`` of shape (n_in,) or (n_in, d)."""
        return self.coo() @ np.asarray(X, dtype=np.float64)

    def coo(self) -> sp.coo_array:
        """The blocks as one COO matrix (duplicates not summed: scipy's COO product adds them)."""
        rows, cols, vals = [], [], []
        for r, c, w in self._dense:
            rows.append(np.repeat(r, c.shape[1]) if c.shape[1] > 1 else r)
            cols.append(c.ravel())
            vals.append(w.ravel())
        for r, c, w in self._scattered:
            rows.append(r)
            cols.append(c)
            vals.append(w)
        if not rows:
            return sp.coo_array((self.n_out, self.n_in))
        index = np.int32 if max(self.n_out, self.n_in) < 2**31 - 1 else np.int64
        rows = np.concatenate(rows).astype(index, copy=False)
        cols = np.concatenate(cols).astype(index, copy=False)
        return sp.coo_array((np.concatenate(vals), (rows, cols)), shape=(self.n_out, self.n_in))

    def matrix(self) -> sp.csr_array:
        """The (n_out, n_in) CSR matrix of this stencil (duplicates summed, zeros removed)."""
        matrix = self.coo().tocsr()
        matrix.sum_duplicates()
        matrix.eliminate_zeros()
        return matrix


class Step:
    """One subdivision step: ``new = main @ [old; pre @ old]`` (``pre`` may be ``None``)."""

    def __init__(self, main: Stencil, pre: Stencil | None = None):
        self.main = main
        self.pre = pre

    def apply(self, X: np.ndarray) -> np.ndarray:
        if self.pre is None:
            return self.main.apply(X)
        return self.main.apply(np.concatenate([X, self.pre.apply(X)]))

    def matrix(self) -> sp.csr_array:
        if self.pre is None:
            return self.main.matrix()
        n = self.pre.n_in
        extend = sp.vstack([sp.identity(n, format="csr"), self.pre.matrix()], format="csr")
        return sp.csr_array(self.main.matrix() @ extend)


def chain_matrices(matrices: list) -> sp.csr_array:
    """``S_k @ … @ S_1`` for the per-level matrices ``[S_1, …, S_k]``."""
    total = matrices[0]
    for m in matrices[1:]:
        total = m @ total
    return sp.csr_array(total)
