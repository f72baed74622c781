"""meshforge.spectral: manifold harmonics, low-pass reconstruction, heat kernel signature.

Oracles: the spherical harmonics (eigenvalues l(l+1), multiplicity 2l+1 on the unit sphere, and
the heat kernel's diagonal Σ_l (2l+1)/(4π) e^{−l(l+1)t} by the addition theorem), the graph
Laplacian spectrum of a torus grid in closed form, scipy's dense symmetric-definite solver,
robust-laplacian's and libigl's operators, and invariants (M-orthonormality, Parseval).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

import meshforge as mf
from meshforge import shapes
from meshforge.errors import ParameterError
from meshforge.geometry.laplacian import laplacian, vertex_areas
from meshforge.spectral import (
    DENSE_LIMIT,
    heat_kernel_signature,
    heat_kernel_times,
    low_pass,
    manifold_harmonics,
    spectral_filter,
)

from conftest import shared_mesh


def torus_grid(m: int, n: int, *, R: float = 1.0, r: float = 0.4) -> mf.Mesh:
    """An m×n torus grid, each vertex joined to (±1, 0), (0, ±1), (1, 1), (−1, −1)."""
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    u, v = 2 * np.pi * i.ravel() / m, 2 * np.pi * j.ravel() / n
    vertices = np.column_stack([(R + r * np.cos(v)) * np.cos(u), (R + r * np.cos(v)) * np.sin(u), r * np.sin(v)])
    index = lambda a, b: (a % m) * n + (b % n)  # noqa: E731
    a, b = i.ravel(), j.ravel()
    faces = np.concatenate([np.column_stack([index(a, b), index(a + 1, b), index(a + 1, b + 1)]),
                            np.column_stack([index(a, b), index(a + 1, b + 1), index(a, b + 1)])])
    return mf.Mesh(vertices, faces)


def bumpy(mesh: mf.Mesh, share: float = 0.02, seed: int = 0) -> mf.Mesh:
    rng = np.random.default_rng(seed)
    return mesh.copy_with(vertices=mesh.vertices + share * rng.standard_normal(mesh.vertices.shape))


def same_span(a: np.ndarray, b: np.ndarray, areas: np.ndarray) -> float:
    """Largest principal-angle sine between the column spans of a and b (both M-orthonormal)."""
    overlap = a.T @ (b * areas[:, None])
    singular = np.linalg.svd(overlap, compute_uv=False)
    return float(np.sqrt(max(0.0, 1.0 - singular.min() ** 2)))


# ---------------------------------------------------------------------------------------- eigenpairs
def test_sphere_first_25_eigenvalues_are_l_l_plus_1_with_multiplicity_2l_plus_1_within_2_percent():
    sphere = shapes.icosphere(5)  # 10,242 vertices
    assert sphere.n_vertices >= 10_000
    harmonics = manifold_harmonics(sphere, modes=25)
    assert harmonics.method == "sparse"
    values = harmonics.eigenvalues
    assert abs(values[0]) < 1e-8
    for l in range(1, 5):  # modes l² .. (l+1)² − 1: exactly 2l + 1 of them near l(l+1)
        cluster = values[l * l:(l + 1) ** 2]
        assert len(cluster) == 2 * l + 1
        assert np.all(np.abs(cluster / (l * (l + 1)) - 1) < 0.02), (l, cluster)


def test_eigenvalues_scale_as_one_over_radius_squared():
    unit = manifold_harmonics(shapes.icosphere(3), modes=16).eigenvalues
    double = manifold_harmonics(shapes.icosphere(3, radius=2.0), modes=16).eigenvalues
    assert np.allclose(double * 4.0, unit, rtol=1e-9, atol=1e-9)


def test_basis_is_mass_orthonormal_for_the_dense_and_the_sparse_solver():
    mesh = bumpy(torus_grid(24, 12), 0.01)
    for method in ("dense", "sparse"):
        h = manifold_harmonics(mesh, modes=30, method=method)
        gram = h.basis.T @ (h.basis * h.areas[:, None])
        assert np.abs(gram - np.eye(30)).max() < 1e-10, method


def test_eigenpairs_agree_with_scipy_dense_eigh_on_a_small_mesh():
    mesh = bumpy(torus_grid(30, 12), 0.01)
    stiffness = -laplacian(mesh, "cotan", clamp=False).toarray()
    areas = vertex_areas(mesh, "voronoi")
    reference_values, reference_vectors = la.eigh(stiffness, np.diag(areas))
    for method in ("sparse", "dense"):
        h = manifold_harmonics(mesh, modes=40, method=method)
        assert np.allclose(h.eigenvalues, reference_values[:40], rtol=1e-8, atol=1e-9), method
        # the eigenvalues of this bumpy torus are simple: each vector matches up to sign
        for i in range(1, 40):
            assert same_span(h.basis[:, i:i + 1], reference_vectors[:, i:i + 1], areas) < 1e-6, (method, i)


def test_eigenvectors_satisfy_the_generalized_problem():
    mesh = bumpy(shapes.icosphere(3), 0.01)
    h = manifold_harmonics(mesh, modes=20, method="sparse")
    stiffness = -laplacian(mesh, "cotan", clamp=False)
    residual = stiffness @ h.basis - h.areas[:, None] * h.basis * h.eigenvalues
    assert np.abs(residual).max() < 1e-8 * max(1.0, h.eigenvalues.max())


def test_uniform_weights_give_the_torus_grid_graph_spectrum_in_closed_form():
    m, n = 12, 9
    h = manifold_harmonics(torus_grid(m, n), modes=m * n, weights="uniform")
    a, b = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    t1, t2 = 2 * np.pi * a.ravel() / m, 2 * np.pi * b.ravel() / n
    exact = np.sort(6.0 - 2.0 * (np.cos(t1) + np.cos(t2) + np.cos(t1 + t2)))   # D − W, degree 6
    assert np.allclose(h.eigenvalues, exact, atol=1e-10)
    assert h.mass is None and np.all(h.areas == 1.0)


def test_operator_and_eigenvalues_agree_with_robust_laplacian():
    robust_laplacian = pytest.importorskip("robust_laplacian")
    mesh = shapes.icosphere(3)   # Delaunay: robust-laplacian's intrinsic triangulation is the mesh itself
    L, M = robust_laplacian.mesh_laplacian(np.asarray(mesh.vertices), np.asarray(mesh.faces), mollify_factor=0.0)
    ours = -laplacian(mesh, "cotan", clamp=False)
    assert abs(L - ours).max() < 1e-10
    assert np.allclose(M.diagonal(), vertex_areas(mesh, "barycentric"), atol=1e-12)
    reference = la.eigh(L.toarray(), M.toarray(), eigvals_only=True, subset_by_index=[0, 24])
    h = manifold_harmonics(mesh, modes=25, mass="barycentric", method="sparse")
    assert np.allclose(h.eigenvalues, reference, rtol=1e-8, atol=1e-9)


def test_operator_and_eigenvalues_agree_with_libigl():
    igl = pytest.importorskip("igl")
    mesh = bumpy(shapes.icosphere(3), 0.01)
    V, F = np.asarray(mesh.vertices), np.asarray(mesh.faces, dtype=np.int64)
    L = igl.cotmatrix(V, F)
    ours = -laplacian(mesh, "cotan", clamp=False)
    assert abs(-L - ours).max() < 1e-9
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    assert np.allclose(M.diagonal(), vertex_areas(mesh, "voronoi"), rtol=1e-9)
    reference = la.eigh(-L.toarray(), M.toarray(), eigvals_only=True, subset_by_index=[0, 19])
    assert np.allclose(manifold_harmonics(mesh, modes=20).eigenvalues, reference, rtol=1e-8, atol=1e-9)


def test_polygon_mesh_uses_the_operator_of_its_triangulation():
    quads = mf.data.load("spot_control").triangulate()
    polygons = mf.data.load("spot_control")
    assert not polygons.is_triangle_mesh
    expected = manifold_harmonics(quads, modes=12).eigenvalues
    assert np.allclose(manifold_harmonics(polygons, modes=12).eigenvalues, expected, rtol=1e-10, atol=1e-12)


def test_vertices_without_area_get_zero_basis_rows_and_keep_their_position():
    sphere = shapes.icosphere(2)
    loose = mf.Mesh(np.vstack([sphere.vertices, [[5.0, 5.0, 5.0]]]), sphere.faces)
    h = manifold_harmonics(loose, modes=10)
    assert np.all(h.basis[-1] == 0) and h.areas[-1] == 0
    assert np.allclose(h.eigenvalues, manifold_harmonics(sphere, modes=10).eigenvalues, atol=1e-10)
    smooth = low_pass(loose, modes=4)
    assert np.array_equal(smooth.vertices[-1], [5.0, 5.0, 5.0])


# ---------------------------------------------------------------------------------------- limits
def test_modes_out_of_range_name_the_parameter_and_the_limit():
    mesh = shapes.icosphere(2)   # 162 vertices
    for bad in (0, -3, 163, 2.5, True):
        with pytest.raises(ParameterError, match="modes"):
            manifold_harmonics(mesh, modes=bad)


def test_too_many_modes_for_the_sparse_solver_is_a_parameter_error_naming_size_and_limit():
    big = shapes.icosphere(4)   # 2,562 vertices: above the dense limit
    assert big.n_vertices > DENSE_LIMIT
    with pytest.raises(ParameterError, match=r"modes=2000 on a mesh of 2562 vertices.*at most 1281"):
        manifold_harmonics(big, modes=2000)
    with pytest.raises(ParameterError, match=r"DENSE_LIMIT=2000"):
        manifold_harmonics(big, modes=10, method="dense")


def test_unknown_choices_are_parameter_errors():
    mesh = shapes.icosphere(1)
    for options in ({"weights": "gaussian"}, {"mass": "consistent"}, {"method": "lobpcg"}):
        with pytest.raises(ParameterError):
            manifold_harmonics(mesh, modes=3, **options)


def test_a_mesh_without_area_is_a_parameter_error():
    flat = mf.Mesh(np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]]), np.array([[0, 1, 2]]), allow_degenerate_faces=True)
    with pytest.raises(ParameterError, match="no face of positive area"):
        manifold_harmonics(flat, modes=1)


# ---------------------------------------------------------------------------------------- filters
def test_low_pass_with_all_modes_reconstructs_the_mesh_exactly():
    for mesh in (shapes.icosphere(2), bumpy(torus_grid(16, 8), 0.02)):
        result = low_pass(mesh, modes=mesh.n_vertices)
        assert np.abs(result.vertices - mesh.vertices).max() < 1e-10 * mesh.bbox_diagonal


def test_compression_error_falls_monotonically_with_the_number_of_modes():
    mesh = bumpy(shapes.icosphere(3), 0.02)   # 642 vertices
    h = manifold_harmonics(mesh, modes=mesh.n_vertices)
    areas = vertex_areas(mesh, "voronoi")
    counts = [1, 2, 4, 9, 16, 25, 50, 100, 200, 400, 642]
    m_error, rms = [], []
    for k in counts:
        difference = low_pass(mesh, modes=k, harmonics=h).vertices - mesh.vertices
        m_error.append(np.sqrt(np.sum(areas[:, None] * difference ** 2)))
        rms.append(np.sqrt(np.mean(np.sum(difference ** 2, axis=1))))
    assert np.all(np.diff(m_error) < 0), m_error
    assert np.all(np.diff(rms) < 0), rms
    assert m_error[-1] < 1e-10


def test_low_pass_error_matches_parseval():
    mesh = bumpy(shapes.icosphere(2), 0.03)
    h = manifold_harmonics(mesh, modes=mesh.n_vertices)
    c = h.coefficients(mesh.vertices)
    _, report = low_pass(mesh, modes=30, harmonics=h, return_report=True)
    x = mesh.vertices
    centred = x - (h.areas @ x) / h.areas.sum()
    expected = np.sqrt(np.sum(c[30:] ** 2)) / np.sqrt(np.sum(h.areas[:, None] * centred ** 2))
    assert report.error == pytest.approx(expected, rel=1e-8)
    assert report.filter == "low-pass" and report.modes == 30


def test_low_pass_of_a_sphere_with_one_mode_per_degree_keeps_the_sphere():
    # coordinates are degree-1 spherical harmonics: the first 4 modes reproduce the sphere
    sphere = shapes.icosphere(4)
    result = low_pass(sphere, modes=4)
    radius = np.linalg.norm(result.vertices, axis=1)
    assert np.abs(radius - 1).max() < 0.01


def test_gain_one_with_the_remainder_kept_is_the_identity():
    mesh = bumpy(shapes.icosphere(2), 0.02)
    assert np.allclose(spectral_filter(mesh, gains=1.0, modes=20).vertices, mesh.vertices, atol=1e-13)


def test_gains_scale_exactly_the_coefficients_of_their_modes():
    mesh = bumpy(shapes.icosphere(2), 0.02)
    h = manifold_harmonics(mesh, modes=40)
    gains = np.linspace(0.5, 3.0, 40)
    result = spectral_filter(mesh, gains=gains, harmonics=h)
    assert np.allclose(h.coefficients(result.vertices), gains[:, None] * h.coefficients(mesh.vertices), atol=1e-12)
    by_eigenvalue = spectral_filter(mesh, gains=lambda values: np.exp(-values), harmonics=h)
    expected = spectral_filter(mesh, gains=np.exp(-h.eigenvalues), harmonics=h)
    assert np.array_equal(by_eigenvalue.vertices, expected.vertices)


def test_bad_gains_are_parameter_errors():
    mesh = shapes.icosphere(1)
    h = manifold_harmonics(mesh, modes=5)
    for gains in (np.ones(4), np.array([1, 1, np.nan, 1, 1.0])):
        with pytest.raises(ParameterError, match="gains"):
            spectral_filter(mesh, gains=gains, harmonics=h)
    with pytest.raises(ParameterError, match="remainder"):
        spectral_filter(mesh, gains=1.0, harmonics=h, remainder="some")
    with pytest.raises(ParameterError, match="vertices"):
        spectral_filter(shapes.icosphere(2), gains=1.0, harmonics=h)


def test_input_mesh_is_not_changed():
    mesh = bumpy(shapes.icosphere(2), 0.02)
    before = mesh.vertices.copy()
    low_pass(mesh, modes=10)
    assert np.array_equal(mesh.vertices, before)


# ---------------------------------------------------------------------------------------- heat kernel
def test_heat_kernel_signature_of_the_sphere_matches_the_addition_theorem():
    sphere = shapes.icosphere(4)
    times = np.array([0.1, 0.3, 1.0])
    signature, _ = heat_kernel_signature(sphere, times=times, modes=100)   # up to l = 9
    l = np.arange(60)
    exact = ((2 * l + 1)[:, None] / (4 * np.pi) * np.exp(-np.outer(l * (l + 1), times))).sum(axis=0)
    assert np.allclose(signature.mean(axis=0), exact, rtol=0.01)
    assert np.all(signature.std(axis=0) < 0.01 * exact)   # the same at every point


def test_heat_trace_is_the_area_weighted_integral_of_the_signature():
    mesh = bumpy(shapes.icosphere(3), 0.02)
    h = manifold_harmonics(mesh, modes=50)
    signature, times = heat_kernel_signature(mesh, harmonics=h)
    assert np.allclose(h.areas @ signature, np.exp(-np.outer(np.maximum(h.eigenvalues, 0), times)).sum(axis=0))
    scaled, _ = heat_kernel_signature(mesh, harmonics=h, scaled=True)
    assert np.allclose(h.areas @ scaled, 1.0)


def test_heat_kernel_times_follow_sun_et_al_range():
    values = np.array([0.0, 2.0, 6.0, 12.0])
    times = heat_kernel_times(values, count=100)
    assert len(times) == 100
    assert times[0] == pytest.approx(4 * np.log(10) / 12.0) and times[-1] == pytest.approx(4 * np.log(10) / 2.0)
    assert np.allclose(np.diff(np.log(times)), np.log(times[1] / times[0]))
    with pytest.raises(ParameterError, match="non-zero eigenvalue"):
        heat_kernel_times(np.zeros(3))
    with pytest.raises(ParameterError, match="times"):
        heat_kernel_signature(shapes.icosphere(1), times=[0.1, -1.0], modes=5)


def test_heat_kernel_signature_is_larger_at_the_tips_of_a_shape():
    # a prolate ellipsoid: heat stays longer at the sharply curved poles than on the equator
    sphere = shapes.icosphere(3)
    ellipsoid = sphere.copy_with(vertices=sphere.vertices * (3.0, 1.0, 1.0))
    signature, times = heat_kernel_signature(ellipsoid, modes=60)
    middle = signature[:, len(times) // 2]
    tip, equator = np.argmax(ellipsoid.vertices[:, 0]), np.argmin(np.abs(ellipsoid.vertices[:, 0]))
    assert middle[tip] > 1.5 * middle[equator]


# ---------------------------------------------------------------------------------------- real meshes
def test_bunny_low_pass_error_falls_with_the_modes():
    bunny = mf.load(shared_mesh("bunny.obj"))
    h = manifold_harmonics(bunny, modes=100)
    errors = [low_pass(bunny, modes=k, harmonics=h, return_report=True)[1].error for k in (5, 10, 25, 50, 100)]
    assert np.all(np.diff(errors) < 0)
    assert errors[-1] < 0.05


def test_open_scan_with_unreferenced_vertices_has_harmonics():
    scan = mf.load(shared_mesh("stanford-bunny.obj"))   # 1,113 unreferenced vertices, 5 holes
    h = manifold_harmonics(scan, modes=10)
    assert abs(h.eigenvalues[0]) < 1e-6 and h.eigenvalues[1] > 1e-3
    unused = np.bincount(scan.face_indices, minlength=scan.n_vertices) == 0
    assert np.all(h.basis[unused] == 0)

