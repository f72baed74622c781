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

from collections.abc import Sequence
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
import scipy.sparse as sp

__all__ = ["Stencil", "Step", "chain_matrices"]


class Stencil:
    """A linear map from ``n_in`` old points to ``n_out`` new points, built block by block."""

    def __init__(self, n_out: int, n_in: int):
        self.n_out = int(n_out)
        self.n_in = int(n_in)
        self._terms: list[tuple[np.ndarray, np.ndarray, np.ndarray | float]] = []

    def dense(self, rows: ArrayLike, cols: ArrayLike | Sequence[ArrayLike],
              weights: ArrayLike | Sequence[ArrayLike | float]) -> Stencil:
        """Rows ``rows`` (m,) get ``sum_j weights[j] * X[cols[j]]`` over k terms.

        ``cols`` is an (m, k) array or a sequence of k arrays of length m (no stacking
        needed); ``weights`` likewise an (m, k) array, k per-row arrays or k scalars, one
        scalar for all, or — with one term per row — an (m,) array.  Terms of all blocks add up.
        """
        rows = np.asarray(rows)
        if not len(rows):
            return self
        if isinstance(cols, (list, tuple)):
            columns = [np.asarray(c) for c in cols]
        else:
            cols = np.asarray(cols)
            columns = [cols] if cols.ndim == 1 else [cols[:, j] for j in range(cols.shape[1])]
        if isinstance(weights, (list, tuple)) and len(weights) == len(columns):
            per_column = list(weights)
        else:
            w = np.asarray(weights, dtype=np.float64)
            if len(columns) == 1:
                per_column = [w]
            elif w.ndim == 0:
                per_column = [w] * len(columns)
            elif w.ndim == 2:
                per_column = [w[:, j] for j in range(w.shape[1])]
            else:
                per_column = list(w)
        for c, w in zip(columns, per_column):
            self._terms.append((rows, c, w))
        return self

    def scattered(self, rows: ArrayLike, cols: ArrayLike, weights: NDArray[np.float64] | float) -> Stencil:
        """Add ``weights[i] * X[cols[i]]`` to row ``rows[i]`` for every i (rows may repeat)."""
        rows = np.asarray(rows)
        if len(rows):
            self._terms.append((rows, np.asarray(cols), weights))
        return self

    def apply(self, X: np.ndarray) -> np.ndarray:
        """``S @ X`` for ``X`` of shape (n_in,) or (n_in, d)."""
        return cast("NDArray[np.float64]", self.coo() @ np.asarray(X, dtype=np.float64))  # scipy: Any

    def coo(self) -> sp.coo_array:
        """All terms as one COO matrix (duplicates not summed: scipy's COO product adds them)."""
        if not self._terms:
            return sp.coo_array((self.n_out, self.n_in))
        index = np.int32 if max(self.n_out, self.n_in) < 2**31 - 1 else np.int64
        rows = np.concatenate([r for r, _, _ in self._terms]).astype(index, copy=False)
        cols = np.concatenate([c for _, c, _ in self._terms]).astype(index, copy=False)
        vals = np.concatenate([np.broadcast_to(np.asarray(w, dtype=np.float64), r.shape) for r, _, w in self._terms])
        return sp.coo_array((vals, (rows, cols)), shape=(self.n_out, self.n_in))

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


def chain_matrices(matrices: list[sp.csr_array]) -> sp.csr_array:
    """``S_k @ … @ S_1`` for the per-level matrices ``[S_1, …, S_k]``."""
    total = matrices[0]
    for m in matrices[1:]:
        total = m @ total
    return sp.csr_array(total)
