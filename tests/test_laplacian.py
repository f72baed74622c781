"""Sparse Laplacians and mass matrices against exact values, identities and libigl."""

import numpy as np
import pytest
import scipy.sparse as sp

from meshforge import Mesh, NotTriangleMeshError, shapes
from meshforge.geometry.laplacian import (
    COT_CLAMP,
    WEIGHTS,
    EdgeOperator,
    adjacency_matrix,
    boundary_edges,
    cotangent_weights,
    edge_weights,
    laplacian,
    mass_matrix,
    vertex_areas,
)


def jittered_grid(n=8, amount=0.15, seed=0, tilt=True):
    """A planar triangular lattice (equilateral triangles) with in-plane jitter of ``amount`` × the
    spacing at interior vertices, optionally rotated out of the xy plane; and its interior mask.

    With amount ≤ 0.15 every interior edge keeps a positive cotan weight (a Delaunay mesh), so
    clamping negative weights never applies.
    """
    i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    x = (i + 0.5 * (j % 2)) / n
    y = j * (np.sqrt(3) / 2) / n
    v = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    index = lambda a, b: a * (n + 1) + b
    faces = []
    for a in range(n):
        for b in range(n):
            if b % 2 == 0:
                faces += [[index(a, b), index(a + 1, b), index(a, b + 1)],
                          [index(a + 1, b), index(a + 1, b + 1), index(a, b + 1)]]
            else:
                faces += [[index(a, b), index(a + 1, b), index(a + 1, b + 1)],
                          [index(a, b), index(a + 1, b + 1), index(a, b + 1)]]
    mesh = Mesh(v, faces)
    uses = np.bincount(mesh.corner_edges)
    interior = np.ones(len(v), bool)
    interior[mesh.edges[uses == 1].ravel()] = False
    rng = np.random.default_rng(seed)
    v[interior, :2] += rng.uniform(-amount, amount, (interior.sum(), 2)) / n
    if tilt:
        c, s = np.cos(0.7), np.sin(0.7)
        v = v @ np.array([[1, 0, 0], [0, c, s], [0, -s, c]]) @ np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    return mesh.copy_with(vertices=v), interior


def test_cotan_weights_of_one_right_isoceles_triangle_are_exact():
    # angles 90° at vertex 0, 45° at 1 and 2: cot = 0, 1, 1
    mesh = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    w = dict(zip(map(tuple, mesh.edges.tolist()), cotangent_weights(mesh)))
    assert w[(0, 1)] == pytest.approx(0.5)      # opposite vertex 2 (45°)
    assert w[(0, 2)] == pytest.approx(0.5)      # opposite vertex 1 (45°)
    assert w[(1, 2)] == pytest.approx(0.0, abs=1e-15)   # opposite the right angle


def test_cotan_laplacian_matches_libigl_cotmatrix():
    igl = pytest.importorskip("igl")
    mesh, _ = jittered_grid(10, amount=0.3)
    for m in (mesh, shapes.icosphere(3), shapes.torus()):
        reference = igl.cotmatrix(m.vertices, m.faces.astype(np.int64))
        ours = laplacian(m, "cotan", clamp=False)
        assert abs(ours - reference).max() < 1e-9 * abs(reference).max()


def test_mass_matrices_match_libigl_and_sum_to_the_area():
    igl = pytest.importorskip("igl")
    mesh, _ = jittered_grid(10, amount=0.4)   # has obtuse triangles
    kinds = {"voronoi": igl.MASSMATRIX_TYPE_VORONOI, "barycentric": igl.MASSMATRIX_TYPE_BARYCENTRIC}
    for m in (mesh, shapes.icosphere(3)):
        for kind, code in kinds.items():
            reference = igl.massmatrix(m.vertices, m.faces.astype(np.int64), code).diagonal()
            areas = vertex_areas(m, kind, clamp=False)
            np.testing.assert_allclose(areas, reference, rtol=1e-12, atol=1e-15)
            assert areas.sum() == pytest.approx(m.area, rel=1e-12)


def test_vertex_areas_sum_to_the_surface_area_by_default_even_with_slivers():
    from test_smoothing import sliver_disc

    sliver = Mesh([[0, 0, 0], [1, -np.tan(np.radians(1)), 0], [1, np.tan(np.radians(1)), 0]], [[0, 1, 2]])
    for mesh in (sliver, sliver_disc(), jittered_grid(10, amount=0.4)[0], shapes.icosphere(2)):
        for kind in ("voronoi", "barycentric"):
            assert vertex_areas(mesh, kind).sum() == pytest.approx(mesh.area, rel=1e-12)
            assert mass_matrix(mesh, kind).sum() == pytest.approx(mesh.area, rel=1e-12)
    # PMP's clamped variant loses area exactly where a non-obtuse triangle has an angle under 3 degrees
    assert vertex_areas(sliver, clamp=True).sum() < 0.99 * sliver.area
    assert vertex_areas(shapes.icosphere(2), clamp=True).sum() == pytest.approx(shapes.icosphere(2).area, rel=1e-12)


def test_voronoi_area_of_an_obtuse_triangle_gives_half_to_the_obtuse_corner():
    mesh = Mesh([[0, 0, 0], [4, 0, 0], [2, 0.5, 0]], [[0, 1, 2]])   # obtuse at vertex 2
    areas = vertex_areas(mesh, "voronoi")
    assert areas == pytest.approx([0.25, 0.25, 0.5])   # the triangle's area is 1


def test_cotan_laplacian_has_linear_precision_on_a_planar_mesh():
    mesh, interior = jittered_grid(12, amount=0.4)   # negative weights too: precision holds regardless
    L = laplacian(mesh, "cotan", clamp=False)
    residual = L @ mesh.vertices
    assert np.abs(residual[interior]).max() < 1e-12


def test_cotan_laplacian_over_voronoi_area_is_twice_the_mean_curvature_on_a_sphere():
    sphere = shapes.icosphere(4)
    for kind in ("voronoi", "barycentric"):
        curvature_normal = (laplacian(sphere, "cotan") @ sphere.vertices) / vertex_areas(sphere, kind)[:, None]
        magnitude = np.linalg.norm(curvature_normal, axis=1)
        assert magnitude.mean() == pytest.approx(2.0, rel=0.01)
        inward = -np.einsum("ij,ij->i", curvature_normal, sphere.vertices)
        assert np.all(inward > 0)


@pytest.mark.parametrize("weights", WEIGHTS)
def test_every_laplacian_annihilates_constants_and_is_symmetric_negative_semidefinite(weights):
    mesh = shapes.icosphere(2)
    L = laplacian(mesh, weights)
    assert np.abs(L @ np.ones(mesh.n_vertices)).max() < 1e-12
    assert abs(L - L.T).max() == 0
    assert np.linalg.eigvalsh(L.toarray()).max() < 1e-10


@pytest.mark.parametrize("weights", WEIGHTS)
def test_random_walk_and_symmetric_forms_share_their_spectrum(weights):
    mesh = shapes.torus(n_major=12, n_minor=6)
    walk = laplacian(mesh, weights, normalization="random-walk")
    symmetric = laplacian(mesh, weights, normalization="symmetric")
    assert np.allclose(walk.diagonal(), -1.0) and np.allclose(symmetric.diagonal(), -1.0)
    assert np.abs(walk @ np.ones(mesh.n_vertices)).max() < 1e-12
    assert abs(symmetric - symmetric.T).max() < 1e-15
    ev_walk = np.sort(np.linalg.eigvals(walk.toarray()).real)
    ev_sym = np.linalg.eigvalsh(symmetric.toarray())
    np.testing.assert_allclose(ev_walk, ev_sym, atol=1e-10)
    assert ev_sym.min() >= -2 - 1e-12 and ev_sym.max() < 1e-12


def test_umbrella_operator_on_the_torus_grid_has_the_fourier_eigenvalues():
    m, n = 12, 9   # shapes.torus splits quads along (i, j)-(i+1, j+1): 6 neighbours a vertex
    mesh = shapes.torus(n_major=m, n_minor=n)
    P = laplacian(mesh, "uniform", normalization="random-walk") + sp.eye_array(mesh.n_vertices)
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    for a, b in ((2, 3), (1, 0), (5, 4)):
        t1, t2 = 2 * np.pi * a / m, 2 * np.pi * b / n
        mode = np.cos(t1 * i + t2 * j).ravel()
        eigenvalue = (np.cos(t1) + np.cos(t2) + np.cos(t1 + t2)) / 3
        assert np.abs(P @ mode - eigenvalue * mode).max() < 1e-14


def test_gaussian_weights_default_to_the_mean_edge_length():
    mesh = shapes.icosphere(2)
    sigma = mesh.edge_lengths.mean()
    np.testing.assert_allclose(edge_weights(mesh, "gaussian"), np.exp(-(mesh.edge_lengths / sigma) ** 2))
    np.testing.assert_allclose(edge_weights(mesh, "gaussian", sigma=2.0), np.exp(-(mesh.edge_lengths / 2) ** 2))
    np.testing.assert_allclose(edge_weights(mesh, "inverse-length"), 1 / mesh.edge_lengths)


def test_cotangents_are_clamped_to_three_degrees_as_pmp_does():
    sliver = Mesh([[0, 0, 0], [1, 0, 0], [0.5, 0.01, 0]], [[0, 1, 2]])   # 177.7° at vertex 2, 1.1° at 0 and 1
    w = dict(zip(map(tuple, sliver.edges.tolist()), cotangent_weights(sliver)))
    raw = dict(zip(map(tuple, sliver.edges.tolist()), cotangent_weights(sliver, clamp=False)))
    assert raw[(0, 2)] == pytest.approx(0.5 * 0.5 / 0.01, rel=1e-9)   # cot at vertex 1 = 50
    assert w[(0, 2)] == pytest.approx(0.5 * COT_CLAMP)
    assert w[(0, 1)] == pytest.approx(-0.5 * COT_CLAMP)
    assert COT_CLAMP == pytest.approx(1 / np.tan(np.radians(3)), abs=0.02)
    assert edge_weights(sliver, "cotan", nonnegative=True).min() == 0.0


def test_polygon_meshes_work_with_graph_weights_and_cotan_asks_for_triangles():
    cube = shapes.cube()
    for weights in ("uniform", "inverse-length", "gaussian"):
        L = laplacian(cube, weights, normalization="random-walk")
        assert np.abs(L @ np.ones(8)).max() < 1e-12
        assert (L != 0).sum() == 8 + 2 * 12
    np.testing.assert_allclose(vertex_areas(cube, "barycentric"), 3.0)   # three 2x2 squares, 1/4 each
    with pytest.raises(NotTriangleMeshError, match="triangulate"):
        laplacian(cube, "cotan")
    with pytest.raises(NotTriangleMeshError, match="triangulate"):
        mass_matrix(cube, "voronoi")
    assert abs(laplacian(cube.triangulate(), "cotan") @ np.ones(8)).max() < 1e-12


def test_isolated_vertices_get_zero_rows_in_every_form():
    mesh = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], [[0, 1, 2]])
    for normalization in (None, "random-walk", "symmetric"):
        L = laplacian(mesh, "uniform", normalization=normalization).toarray()
        assert not L[3].any() and not L[:, 3].any()


def test_edge_operator_pattern_is_canonical_csr_of_adjacency_plus_diagonal():
    mesh = shapes.icosphere(2)
    op = EdgeOperator(mesh.n_vertices, mesh.edges)
    matrix = op.matrix(np.arange(len(mesh.edges)) + 1.0, -(np.arange(len(mesh.edges)) + 1.0), np.full(mesh.n_vertices, 7.0))
    reference = sp.coo_array(matrix).tocsr()
    reference.sort_indices()
    assert np.array_equal(matrix.indptr, reference.indptr) and np.array_equal(matrix.indices, reference.indices)
    lo, hi = mesh.edges[:, 0], mesh.edges[:, 1]
    dense = matrix.toarray()
    assert np.array_equal(dense[lo, hi], np.arange(len(lo)) + 1.0)
    assert np.array_equal(dense[hi, lo], -(np.arange(len(lo)) + 1.0))
    assert np.all(np.diag(dense) == 7.0)
    A = adjacency_matrix(mesh)
    assert A.diagonal().sum() == 0 and A.sum() == 2 * len(mesh.edges)


def test_boundary_edges_of_a_grid_are_its_rim():
    grid = shapes.grid(4, 3)
    assert boundary_edges(grid).sum() == 2 * (4 + 3)
    assert not boundary_edges(shapes.icosphere(1)).any()


def test_unknown_names_are_refused():
    mesh = shapes.icosphere(1)
    with pytest.raises(ValueError, match="weights"):
        laplacian(mesh, "harmonic")
    with pytest.raises(ValueError, match="normalization"):
        laplacian(mesh, "uniform", normalization="row")
    with pytest.raises(ValueError, match="kind"):
        vertex_areas(mesh, "mixed")
