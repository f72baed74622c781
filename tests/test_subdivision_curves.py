"""Chaikin corner cutting and the 4-point scheme against scipy's B-splines and polynomials."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import BSpline

from meshforge.subdivision import chaikin, four_point


def periodic_quadratic_bspline(P: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Closed uniform quadratic B-spline of control polygon P; the curve passes through the edge
    midpoint (P_k + P_{k+1})/2 at parameter k + 1 (scipy evaluates it, de Boor)."""
    n = len(P)
    ext = np.concatenate([P, P[:2]])
    knots = np.arange(-1.0, n + 4.0)
    return BSpline(knots, ext, 2)(np.mod(s - 1.0, n) + 1.0)


def test_closed_chaikin_converges_to_the_quadratic_bspline_of_the_polygon():
    rng = np.random.default_rng(0)
    P = rng.normal(size=(7, 2))
    previous = np.inf
    for levels in (1, 2, 4, 6):
        Q = chaikin(P, closed=True, levels=levels)
        assert len(Q) == 7 * 2**levels
        # every refined polygon is a control polygon of the same spline: its edge midpoints lie on
        # the curve, at the knots 1 + i / 2^levels (the Greville abscissae shift by 2^-(levels+1))
        mids = 0.5 * (Q + np.roll(Q, -1, axis=0))
        expected = periodic_quadratic_bspline(P, 1.0 + np.arange(len(Q)) / 2**levels)
        assert np.abs(mids - expected).max() < 1e-13, levels
        # and the polygon itself closes in on the curve, by 1/4 per level
        greville = 1.0 - 0.5 / 2**levels + np.arange(len(Q)) / 2**levels
        gap = np.linalg.norm(Q - periodic_quadratic_bspline(P, greville), axis=1).max()
        assert gap < previous / 3.9
        previous = gap
    assert previous < 1e-3


def test_open_chaikin_keeps_the_end_points_and_the_cuts():
    P = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]])
    Q = chaikin(P)
    assert len(Q) == 2 * (len(P) - 1)
    assert np.array_equal(Q[0], P[0]) and np.array_equal(Q[-1], P[-1])
    assert np.allclose(Q[1:-1], [[0.75, 0], [1, 0.25], [1, 0.75], [1.25, 1]])
    Q3, S = chaikin(P, levels=3, return_matrix=True)
    assert np.abs(S @ P - Q3).max() < 1e-15 and np.abs(S.sum(axis=1) - 1).max() < 1e-15


def test_four_point_interpolates_and_reproduces_cubics():
    x = np.linspace(-1, 2, 9)
    def f(t):
        return 0.5 * t**3 - t * t + 0.25 * t - 2
    P = np.column_stack([x, f(x)])
    Q = four_point(P)
    assert np.array_equal(Q[::2], P)
    inner = Q[3:-3:2]  # new points with a full 4-point stencil
    assert np.abs(inner[:, 1] - f(inner[:, 0])).max() < 1e-14
    ends = Q[[1, -2]]  # quadratic end conditions: exact on quadratics, not on cubics
    def g(t):
        return 2 * t * t - t + 1
    Qg = four_point(np.column_stack([x, g(x)]))
    assert np.abs(Qg[[1, -2], 1] - g(Qg[[1, -2], 0])).max() < 1e-14
    assert np.abs(ends[:, 1] - f(ends[:, 0])).max() > 1e-4


def test_closed_four_point_and_tension():
    th = 2 * np.pi * np.arange(8) / 8
    circle = np.column_stack([np.cos(th), np.sin(th)])
    Q = four_point(circle, closed=True, levels=3)
    assert len(Q) == 64
    assert np.abs(np.linalg.norm(Q, axis=1) - 1).max() < 1e-2
    assert np.array_equal(Q[::8], circle)
    flat = four_point(circle, closed=True, tension=0.0)  # w = 0 is the midpoint rule
    assert np.allclose(flat[1::2], 0.5 * (circle + np.roll(circle, -1, axis=0)))


@pytest.mark.parametrize("scheme", [chaikin, four_point])
def test_curve_errors(scheme):
    with pytest.raises(ValueError):
        scheme(np.zeros((1, 2)))
    with pytest.raises(ValueError):
        scheme(np.zeros((2, 2)), closed=True)
    with pytest.raises(ValueError):
        scheme(np.zeros((4, 2)), levels=-1)
