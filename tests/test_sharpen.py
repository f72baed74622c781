"""meshforge.filters.sharpen (unsharp masking) and spectral_sharpen (band enhancement).

Oracles: Fourier modes of a torus grid (exact growth factor 1 + sλk of one unsharp step), the
closed-form residual (sλ)²K²x of undoing it with the explicit step, the exact inverse by the
implicit step, and orthogonality of the manifold harmonics for the spectral filter.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import meshforge as mf
from meshforge import shapes
from meshforge.errors import ParameterError
from meshforge.filters import sharpen, spectral_sharpen
from meshforge.smoothing import implicit_fairing, laplacian_smoothing, taubin
from meshforge.spectral import manifold_harmonics

from test_spectral import bumpy, torus_grid


def umbrella_K(mesh: mf.Mesh) -> sp.csr_array:
    """K = I − D⁻¹W with uniform weights, built from the edge list here (independent of the library)."""
    n = mesh.n_vertices
    e = mesh.edges
    W = sp.coo_array((np.ones(2 * len(e)), (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])), shape=(n, n)).tocsr()
    degree = np.asarray(W.sum(axis=1)).ravel()
    return (sp.eye_array(n) - sp.diags_array(1.0 / degree) @ W).tocsr()


def test_strength_zero_returns_the_input_positions():
    mesh = bumpy(shapes.icosphere(2), 0.01)
    assert np.array_equal(sharpen(mesh, strength=0.0).vertices, mesh.vertices)


def test_unsharp_masking_grows_a_fourier_mode_by_one_plus_s_lambda_k():
    m, n, a, b = 12, 9, 2, 3
    grid = torus_grid(m, n)
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    t1, t2 = 2 * np.pi * a / m, 2 * np.pi * b / n
    mode = np.cos(t1 * i.ravel() + t2 * j.ravel())
    k = 1.0 - (np.cos(t1) + np.cos(t2) + np.cos(t1 + t2)) / 3.0   # eigenvalue of K = I − D⁻¹W
    flat = mf.Mesh(np.column_stack([grid.vertices[:, :2], mode]), grid.faces)
    strength, lam = 1.5, 0.4
    result = sharpen(flat, strength=strength, lam=lam)
    # the mode lives in the z column only; x and y are not modes, so only z is checked
    assert np.allclose(result.vertices[:, 2], (1 + strength * lam * k) * mode, atol=1e-13)


def test_sharpen_then_the_explicit_inverse_step_leaves_exactly_the_second_order_residual():
    # x' = (I + sλK)x, then (I − sλK)x' = x − (sλ)²K²x: "near the input" means within (sλ)²‖K²x‖
    mesh = bumpy(shapes.icosphere(4), 0.002)
    strength, lam = 1.0, 0.5
    sharp = sharpen(mesh, strength=strength, lam=lam)
    back = laplacian_smoothing(sharp, iterations=1, lam=strength * lam)
    K = umbrella_K(mesh)
    expected = mesh.vertices - (strength * lam) ** 2 * (K @ (K @ mesh.vertices))
    assert np.abs(back.vertices - expected).max() < 1e-13
    # on this fine sphere with 0.2% noise that residual stays below a fifth of the mean edge length
    residual = np.linalg.norm(back.vertices - mesh.vertices, axis=1).max()
    assert residual < 0.2 * mesh.edge_lengths.mean()


def test_sharpen_then_the_implicit_step_returns_the_input_to_rounding():
    mesh = bumpy(shapes.icosphere(3), 0.01)
    strength, lam = 2.0, 0.5
    sharp = sharpen(mesh, strength=strength, lam=lam)
    back = implicit_fairing(sharp, time_step=strength * lam, weights="uniform", preserve_volume=False,
                            solver="direct")
    # (I + sλK) has condition number at most 1 + 2sλ = 3: the solve loses no more than a digit
    assert np.abs(back.vertices - mesh.vertices).max() < 1e-13 * mesh.bbox_diagonal


def test_sharpen_on_a_taubin_smoother_uses_its_residual():
    mesh = bumpy(shapes.icosphere(2), 0.01)
    smooth = taubin(mesh, iterations=3)
    result = sharpen(mesh, strength=0.7, method="taubin", iterations=3)
    assert np.allclose(result.vertices, mesh.vertices + 0.7 * (mesh.vertices - smooth.vertices), atol=1e-14)


def test_sharpening_on_taubin_raises_the_roughness_and_keeps_the_volume():
    # Taubin's smoother hardly shrinks, so its residual is detail only: the volume stays within 1%,
    # while on the Laplacian smoother the residual includes its shrinkage and the mesh inflates
    mesh = bumpy(shapes.icosphere(3), 0.005)
    radius_before = np.linalg.norm(mesh.vertices, axis=1).std()
    result, report = sharpen(mesh, strength=1.0, method="taubin", iterations=2, return_report=True)
    assert np.linalg.norm(result.vertices, axis=1).std() > 1.3 * radius_before
    assert abs(report.volume_ratio - 1) < 0.01
    assert report.method == "sharpen" and report.details["strength"] == 1.0
    assert report.details["smoothing"] == "taubin"
    _, laplacian_report = sharpen(mesh, strength=1.0, iterations=2, return_report=True)
    assert laplacian_report.volume_ratio > 1.01


def test_fixed_boundary_vertices_do_not_move():
    grid = mf.Mesh(*_open_grid(8))
    noisy = bumpy(grid, 0.01)
    result = sharpen(noisy, strength=1.0)
    boundary = np.unique(noisy.edges[np.bincount(noisy.corner_edges, minlength=len(noisy.edges)) == 1])
    assert np.array_equal(result.vertices[boundary], noisy.vertices[boundary])
    assert not np.array_equal(result.vertices, noisy.vertices)


def _open_grid(n: int):
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    vertices = np.column_stack([i.ravel(), j.ravel(), np.zeros(n * n)]).astype(float)
    idx = (i[:-1, :-1] * n + j[:-1, :-1]).ravel()
    faces = np.concatenate([np.column_stack([idx, idx + n, idx + n + 1]), np.column_stack([idx, idx + n + 1, idx + 1])])
    return vertices, faces


def test_bad_sharpen_parameters_are_parameter_errors():
    mesh = shapes.icosphere(1)
    for strength in (-1.0, np.nan, np.inf, 1e6):
        with pytest.raises(ParameterError, match="strength"):
            sharpen(mesh, strength=strength)
    with pytest.raises(ParameterError, match="method"):
        sharpen(mesh, method="sharpest")
    with pytest.raises(ParameterError, match="time_step"):
        sharpen(mesh, method="laplacian", time_step=3.0)


def test_input_is_not_changed():
    mesh = bumpy(shapes.icosphere(2), 0.01)
    before = mesh.vertices.copy()
    sharpen(mesh, strength=2.0)
    spectral_sharpen(mesh, modes=20)
    assert np.array_equal(mesh.vertices, before)


# ---------------------------------------------------------------------------------------- spectral
def test_spectral_gain_then_its_inverse_gain_is_the_identity():
    mesh = bumpy(shapes.icosphere(3), 0.01)
    h = manifold_harmonics(mesh, modes=60)
    sharp = spectral_sharpen(mesh, band=(10, 59), gain=3.0, harmonics=h)
    back = spectral_sharpen(sharp, band=(10, 59), gain=1 / 3.0, harmonics=h)
    assert np.abs(back.vertices - mesh.vertices).max() < 1e-12 * mesh.bbox_diagonal


def test_spectral_sharpen_scales_only_the_band():
    mesh = bumpy(shapes.icosphere(3), 0.01)
    h = manifold_harmonics(mesh, modes=40)
    result, report = spectral_sharpen(mesh, band=(5, 19), gain=2.5, harmonics=h, return_report=True)
    before, after = h.coefficients(mesh.vertices), h.coefficients(result.vertices)
    assert np.allclose(after[5:20], 2.5 * before[5:20], atol=1e-12)
    assert np.allclose(after[:5], before[:5], atol=1e-12) and np.allclose(after[20:], before[20:], atol=1e-12)
    # the part of the shape outside the 40 modes is kept
    rest_before = mesh.vertices - h.reconstruct(before)
    rest_after = result.vertices - h.reconstruct(after)
    assert np.allclose(rest_before, rest_after, atol=1e-12)
    assert report.filter == "enhance" and report.details["band"] == [5, 19]


def test_spectral_sharpen_default_band_is_the_upper_three_quarters():
    mesh = bumpy(shapes.icosphere(2), 0.01)
    h = manifold_harmonics(mesh, modes=20)
    assert np.array_equal(spectral_sharpen(mesh, harmonics=h).vertices,
                          spectral_sharpen(mesh, harmonics=h, band=(5, 19)).vertices)


def test_bad_bands_and_gains_are_parameter_errors():
    mesh = shapes.icosphere(2)
    h = manifold_harmonics(mesh, modes=10)
    for band in ((3, 10), (5, 2), (-1, 3), (1.5, 3), "ab", (1,)):
        with pytest.raises(ParameterError, match="band"):
            spectral_sharpen(mesh, band=band, harmonics=h)
    for gain in (np.nan, np.inf, 1e9):
        with pytest.raises(ParameterError, match="gain"):
            spectral_sharpen(mesh, gain=gain, harmonics=h)


# ---------------------------------------------------------------------------------------- invariants
from hypothesis import given, settings, strategies as st  # noqa: E402

_SPHERE = bumpy(shapes.icosphere(2), 0.01)
_K = umbrella_K(_SPHERE)
_HARMONICS = manifold_harmonics(_SPHERE, modes=_SPHERE.n_vertices)


@settings(max_examples=25, deadline=None)
@given(strength=st.floats(0.0, 2.0), lam=st.floats(0.05, 1.0))   # sλ ≤ 2, the explicit step's range
def test_sharpen_then_explicit_inverse_step_leaves_exactly_the_bi_laplacian_term(strength, lam):
    back = laplacian_smoothing(sharpen(_SPHERE, strength=strength, lam=lam), iterations=1, lam=strength * lam)
    expected = _SPHERE.vertices - (strength * lam) ** 2 * (_K @ (_K @ _SPHERE.vertices))
    assert np.abs(back.vertices - expected).max() < 1e-12 * (1 + strength * lam) ** 2


@settings(max_examples=25, deadline=None)
@given(first=st.integers(0, 161), width=st.integers(0, 161), gain=st.floats(0.1, 10.0))
def test_a_band_gain_is_undone_by_its_inverse(first, width, gain):
    band = (first, min(first + width, 161))
    sharp = spectral_sharpen(_SPHERE, band=band, gain=gain, harmonics=_HARMONICS)
    back = spectral_sharpen(sharp, band=band, gain=1.0 / gain, harmonics=_HARMONICS)
    assert np.abs(back.vertices - _SPHERE.vertices).max() < 1e-11 * _SPHERE.bbox_diagonal
