"""Curve subdivision: Chaikin corner cutting (1974) and the Dyn-Levin-Gregory 4-point scheme (1987)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Union

import numpy as np
from numpy.typing import ArrayLike, NDArray
import scipy.sparse as sp

from ._driver import check_levels
from ._stencil import Stencil, chain_matrices
from ..errors import ParameterError

__all__ = ["chaikin", "four_point", "four_point_weights"]


def chaikin(points: ArrayLike, *, closed: bool = False, levels: int = 1,
            return_matrix: bool = False) -> Union[NDArray[np.float64], tuple[NDArray[np.float64], sp.csr_array]]:
    """Chaikin corner cutting: every edge ``(P_i, P_{i+1})`` gives ``3/4 P_i + 1/4 P_{i+1}`` and
    ``1/4 P_i + 3/4 P_{i+1}``; the old points are dropped.

    A closed polygon converges to the uniform quadratic B-spline with the polygon as control
    points (each refined polygon is a control polygon of the same spline, so its edge midpoints
    lie on the curve).  An open polyline keeps its two end points: the first and last edges are
    cut at their inner end only, so n points become 2(n - 1) and the limit is the quadratic
    B-spline clamped at the ends.

    G. Chaikin, *An algorithm for high-speed curve generation*, Computer Graphics and Image
    Processing 3(4):346–349, 1974.

    Parameters
    ----------
    points : (n, d) array_like
        Polyline or polygon vertices (any dimension d).
    closed : bool, default False
        Treat the points as a closed polygon (the last connects to the first).
    levels : int, default 1
    return_matrix : bool, default False
        Also return the sparse matrix ``S`` with ``new = S @ points``.
    """
    return _curve(points, closed, levels, return_matrix, _chaikin_step, minimum=2)


def four_point(points: ArrayLike, *, closed: bool = False, levels: int = 1, tension: float = 1.0 / 16.0,
               return_matrix: bool = False) -> Union[NDArray[np.float64], tuple[NDArray[np.float64], sp.csr_array]]:
    """The interpolating 4-point scheme: old points stay, each edge gets
    ``(1/2 + w)(P_i + P_{i+1}) - w (P_{i-1} + P_{i+2})`` — ``(-1, 9, 9, -1)/16`` at the default
    ``w = 1/16`` (C¹ limit for ``0 < w < (√5 - 1)/8``; cubic precision at 1/16).

    Open ends use the quadratic extrapolation ``P_{-1} = 3P_0 - 3P_1 + P_2``, which gives
    ``(3/8, 3/4, -1/8)`` on the end segments at ``w = 1/16`` (quadratic precision).

    N. Dyn, D. Levin, J. Gregory, *A 4-point interpolatory subdivision scheme for curve
    design*, Computer Aided Geometric Design 4(4):257–268, 1987.
    """
    return _curve(points, closed, levels, return_matrix, lambda n, c: _four_point_step(n, c, tension), minimum=2)


def four_point_weights(prev_exists: ArrayLike, next_exists: ArrayLike, tension: float = 1.0 / 16.0) -> NDArray[np.float64]:
    """(m, 4) weights on ``(prev, p0, p1, next)`` of the 4-point rule with quadratic end conditions.

    Where ``prev`` is missing its weight is 0 and the ghost ``3p0 - 3p1 + next`` is folded into
    the others (and symmetrically for ``next``); with both missing the rule is the midpoint.
    Used by the curve scheme and by the butterfly's boundary edges.
    """
    w = float(tension)
    prev_exists = np.asarray(prev_exists, dtype=bool)
    next_exists = np.asarray(next_exists, dtype=bool)
    out = np.empty((len(prev_exists), 4))
    out[:] = (-w, 0.5 + w, 0.5 + w, -w)
    only_next = ~prev_exists & next_exists
    only_prev = prev_exists & ~next_exists
    out[only_next] = (0.0, 0.5 - 2 * w, 0.5 + 4 * w, -2 * w)
    out[only_prev] = (-2 * w, 0.5 + 4 * w, 0.5 - 2 * w, 0.0)
    out[~prev_exists & ~next_exists] = (0.0, 0.5, 0.5, 0.0)
    return out


# ---------------------------------------------------------------------- steps
def _curve(points: ArrayLike, closed: bool, levels: int, return_matrix: bool, step: Callable[[int, bool], Stencil], *,
           minimum: int) -> Union[NDArray[np.float64], tuple[NDArray[np.float64], sp.csr_array]]:
    levels = check_levels(levels)
    P = np.asarray(points, dtype=np.float64)
    if P.ndim != 2:
        raise ParameterError(f"points must have shape (n, d), got {P.shape}")
    if len(P) < minimum + (1 if closed else 0):
        raise ParameterError(f"need at least {minimum + (1 if closed else 0)} points, got {len(P)}")
    matrices: list[sp.csr_array] = []
    n = len(P)
    for _ in range(levels):
        stencil = step(n, bool(closed))
        P = stencil.apply(P)
        n = stencil.n_out
        if return_matrix:
            matrices.append(stencil.matrix())
    if not return_matrix:
        return P
    return P, (chain_matrices(matrices) if matrices else sp.identity(len(P), format="csr"))


def _chaikin_step(n: int, closed: bool) -> Stencil:
    i = np.arange(n if closed else n - 1)
    pairs = np.stack([i, (i + 1) % n], axis=1)
    w_q = np.tile((0.75, 0.25), (len(i), 1))
    w_r = np.tile((0.25, 0.75), (len(i), 1))
    if not closed:  # keep the end points: the end edges are cut at their inner end only
        w_q[0] = (1.0, 0.0)
        w_r[-1] = (0.0, 1.0)
    return Stencil(2 * len(i), n).dense(2 * i, pairs, w_q).dense(2 * i + 1, pairs, w_r)


def _four_point_step(n: int, closed: bool, tension: float) -> Stencil:
    m = n if closed else n - 1  # number of edges
    i = np.arange(m)
    p0, p1 = i, (i + 1) % n
    prev, nxt = (i - 1) % n, (i + 2) % n
    if closed:
        has_prev = has_next = np.ones(m, dtype=bool)
    else:
        has_prev, has_next = i > 0, i + 2 < n
    weights = four_point_weights(has_prev, has_next, tension)
    cols = np.stack([np.where(has_prev, prev, p0), p0, p1, np.where(has_next, nxt, p1)], axis=1)
    n_out = n + m
    stencil = Stencil(n_out, n)
    stencil.dense(2 * np.arange(n), np.arange(n), 1.0)  # old points at even positions
    stencil.dense(2 * i + 1, cols, weights)
    return stencil
