"""Bilateral mesh denoising (Fleishman, Drori & Cohen-Or 2003), vectorised over k-ring neighbourhoods."""

from __future__ import annotations

import time

from collections.abc import Callable
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
import scipy.sparse as sp

from ..mesh import Mesh
from ._common import Stencil, check_iterations, finish, Smoothed
from ..errors import ParameterError, check_real

__all__ = ["bilateral_denoising"]


def bilateral_denoising(mesh: Mesh, *, iterations: int = 3, sigma_c: float | None = None,
                        sigma_s: float | None = None, rings: int = 2, boundary: str = "fixed", keep: ArrayLike | None = None,
                        callback: Callable[[int], object] | None = None, return_report: bool = False) -> Smoothed:
    """Move each vertex along its normal by a bilateral average of its neighbours' heights.

    S. Fleishman, I. Drori, D. Cohen-Or, "Bilateral mesh denoising", ACM TOG 22(3)
    (SIGGRAPH 2003).  For vertex v with normal n and neighbours q_i with ‖v − q_i‖ < ρ = 2σ_c::

        t_i = ‖v − q_i‖,   h_i = ⟨n, q_i − v⟩,
        w_i = exp(−t_i² / 2σ_c²) · exp(−h_i² / 2σ_s²),
        v̂ = v + n · Σ w_i h_i / Σ w_i

    The closeness weight w_c smooths; the similarity weight w_s ignores neighbours far off the
    tangent plane (across a feature), so edges and corners survive.  n is the area-weighted
    normal of the neighbourhood: the sum of the vertex vector areas (each vertex's share of its
    faces' area normals) of v and its neighbours within ρ.  All positions are updated at once.

    Neighbourhoods: the paper takes every vertex within ρ; here the candidates are the
    ``rings``-ring (default 2) and those within ρ are kept, so with the default σ_c (the mean
    edge length, ρ = 2 edges) hardly any neighbour is missed.  Raise ``rings`` for larger σ_c.

    Parameters
    ----------
    iterations : int, default 3
        The paper applies the filter a few times (about 1–5).
    sigma_c : float, optional
        Closeness width in length units; default the mean edge length.  The paper lets the user
        pick it (as the radius of the region to smooth).
    sigma_s : float, optional
        Similarity width.  The paper uses the standard deviation of the offsets h in a region
        the user picks; the default here is the median over all vertices of the per-vertex
        standard deviation of h in the input (a region-free stand-in, robust to features).
    rings : int, default 2
    boundary : {"fixed", "smooth"}, default "fixed"
        Vertex normals are meaningless along a curve, so ``"along"`` is not offered.
    keep, callback, return_report
        As :func:`meshforge.smoothing.laplacian_smoothing`.
    """
    iterations = check_iterations(iterations)
    if boundary == "along":
        raise ParameterError("bilateral denoising moves vertices along their normals: boundary must be 'fixed' or 'smooth'")
    if int(rings) != rings or rings < 1:
        raise ParameterError(f"rings must be a positive integer, got {rings}")
    started = time.perf_counter()
    stencil = Stencil(mesh, "uniform", boundary=boundary, keep=keep)
    free = stencil.free
    if sigma_c is None:
        sigma_c = float(mesh.edge_lengths.mean()) if len(mesh.edges) else 1.0
    sigma_c = check_real("sigma_c", sigma_c, minimum=0, exclusive=True, maximum=1e150)  # it is squared
    if sigma_s is not None:
        sigma_s = check_real("sigma_s", sigma_s, minimum=0, exclusive=True, maximum=1e150)
    rows, cols = _ring_pairs(stencil, int(rings))
    radius2 = (2.0 * sigma_c) ** 2
    x = np.array(mesh.vertices)
    n_vertices = mesh.n_vertices
    corner_share = np.repeat(1.0 / mesh.face_degrees, mesh.face_degrees)[:, None]
    for i in range(iterations):
        offsets = x[cols] - x[rows]
        t2 = np.einsum("ij,ij->i", offsets, offsets)
        inside = t2 < radius2
        normals = _neighbourhood_normals(mesh, x, rows[inside], cols[inside], corner_share)
        h = np.einsum("ij,ij->i", offsets, normals[rows])
        if sigma_s is None:
            sigma_s = _median_offset_deviation(rows[inside], h[inside], n_vertices)
        if not sigma_s > 0:   # a noise-free (planar) input: nothing to smooth against
            sigma_s = np.sqrt(np.finfo(float).tiny)  # its square stays > 0: h = 0 weighs 1, not 0/0
        w = np.where(inside, np.exp(-t2 / (2.0 * sigma_c**2) - h * h / (2.0 * sigma_s**2)), 0.0)
        total = np.bincount(rows, weights=w, minlength=n_vertices)
        shift = np.divide(np.bincount(rows, weights=w * h, minlength=n_vertices), total,
                          out=np.zeros(n_vertices), where=total > 0)
        x[free] += normals[free] * shift[free, None]
        if callback is not None:
            callback(i + 1)
    return finish(mesh, x, method="bilateral", iterations=iterations, stencil_free=stencil.n_free,
                  closed=stencil.closed, started=started, return_report=return_report,
                  details={"sigma_c": sigma_c, "sigma_s": float(sigma_s) if sigma_s is not None else None,
                           "rings": int(rings)})


def _ring_pairs(stencil: Stencil, rings: int) -> tuple[NDArray[np.intp], NDArray[np.int64]]:
    """(rows, cols): every ordered pair of distinct vertices at most ``rings`` edges apart, row-sorted."""
    op = stencil.op
    ones = np.ones(len(op.lo))
    reach = op.matrix(ones, ones, np.ones(op.n))      # I + A
    power = reach
    for _ in range(rings - 1):
        power = power @ reach
    power = sp.csr_array(power)
    power.sort_indices()
    rows = np.repeat(np.arange(op.n), np.diff(power.indptr))
    cols = power.indices.astype(np.int64)
    distinct = rows != cols
    return rows[distinct], cols[distinct]


def _neighbourhood_normals(mesh: Mesh, x: np.ndarray, rows: np.ndarray, cols: np.ndarray,
                           corner_share: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit normals from the vertex vector areas of each vertex and its neighbours (rows → cols)."""
    current = mesh.copy_with(vertices=x, vertex_attributes={}, corner_attributes={})
    corner_areas = np.repeat(current.face_vector_areas, mesh.face_degrees, axis=0) * corner_share
    vertex_areas = np.stack([np.bincount(mesh.face_indices, weights=corner_areas[:, k], minlength=mesh.n_vertices)
                             for k in range(3)], axis=1)
    summed = vertex_areas.copy()
    for k in range(3):
        summed[:, k] += np.bincount(rows, weights=vertex_areas[cols, k], minlength=mesh.n_vertices)
    length = np.linalg.norm(summed, axis=1, keepdims=True)
    return cast("NDArray[np.float64]",  # np.linalg.norm is typed as returning Any
                np.divide(summed, length, out=np.zeros_like(summed), where=length > 0))


def _median_offset_deviation(rows: np.ndarray, h: np.ndarray, n_vertices: int) -> float:
    count = np.bincount(rows, minlength=n_vertices)
    has = count > 1
    if not has.any():
        return 0.0
    mean = np.bincount(rows, weights=h, minlength=n_vertices)[has] / count[has]
    mean2 = np.bincount(rows, weights=h * h, minlength=n_vertices)[has] / count[has]
    return float(np.median(np.sqrt(np.maximum(mean2 - mean * mean, 0.0))))
