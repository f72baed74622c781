"""Smoothers against oracles: exact per-mode transfer functions, planes, spheres, constraints."""

import numpy as np
import pytest
from test_laplacian import jittered_grid

from meshforge import Mesh, NotTriangleMeshError, SolverError, shapes
from meshforge.geometry.laplacian import boundary_edges, edge_weights
from meshforge.smoothing import (
    METHODS,
    SmoothingReport,
    bilateral_denoising,
    fair,
    global_laplacian_smoothing,
    hc_laplacian,
    implicit_fairing,
    laplacian_smoothing,
    pushback_smoothing,
    tangential_smoothing,
    taubin,
)

ITERATIVE = [name for name in METHODS if name != "global"]


def noisy_sphere(level=5, noise=0.01, seed=7):
    """Unit icosphere with radial Gaussian noise of ``noise`` × the radius."""
    sphere = shapes.icosphere(level)
    rng = np.random.default_rng(seed)
    return sphere.copy_with(vertices=sphere.vertices * (1 + noise * rng.standard_normal((sphere.n_vertices, 1))))


def rms_to_unit_sphere(mesh):
    return float(np.sqrt(np.mean((np.linalg.norm(mesh.vertices, axis=1) - 1.0) ** 2)))


def torus_mode(m=12, n=9, a=2, b=3):
    """A regular torus grid (six neighbours a vertex) and one Fourier mode x = cos(θ1 i + θ2 j) with its
    eigenvalue w of the umbrella average P: w = (cos θ1 + cos θ2 + cos(θ1 + θ2)) / 3."""
    mesh = shapes.torus(n_major=m, n_minor=n)
    i, j = np.meshgrid(np.arange(m), np.arange(n), indexing="ij")
    t1, t2 = 2 * np.pi * a / m, 2 * np.pi * b / n
    mode = np.cos(t1 * i + t2 * j).ravel()
    w = (np.cos(t1) + np.cos(t2) + np.cos(t1 + t2)) / 3
    return mesh.copy_with(vertices=np.stack([mode, 0 * mode, 0 * mode], axis=1)), mode, w


# ---------------------------------------------------------------- exact transfer functions
def test_taubin_scales_a_fourier_mode_by_the_transfer_function():
    mesh, mode, w = torus_mode()
    k = 1 - w
    lam, mu = 0.6307, -0.6732
    out = taubin(mesh, iterations=10, lam=lam, mu=mu)
    expected = ((1 - lam * k) * (1 - mu * k)) ** 10 * mode
    assert np.abs(out.vertices[:, 0] - expected).max() < 1e-14


def test_laplacian_smoothing_scales_a_fourier_mode_by_one_minus_lambda_k():
    mesh, mode, w = torus_mode(a=1, b=4)
    out = laplacian_smoothing(mesh, iterations=7, lam=0.3)
    assert np.abs(out.vertices[:, 0] - (1 - 0.3 * (1 - w)) ** 7 * mode).max() < 1e-14


@pytest.mark.parametrize("alpha, beta, iterations", [(0.0, 0.5, 7), (0.1, 0.6, 5), (0.1, 0.6, 400)])
def test_hc_follows_the_papers_recursion_per_mode(alpha, beta, iterations):
    mesh, mode, w = torus_mode()
    out = hc_laplacian(mesh, iterations=iterations, alpha=alpha, beta=beta)
    g = w - (beta + (1 - beta) * w) * (w - 1 + alpha)         
    h = alpha * (beta + (1 - beta) * w)
    amplitude = 1.0
    for _ in range(iterations):
        amplitude = g * amplitude + h
    assert np.abs(out.vertices[:, 0] - amplitude * mode).max() < 1e-13


@pytest.mark.parametrize("time_step", [0.5, 10.0, 1e3])
def test_implicit_umbrella_step_divides_a_mode_by_one_plus_t_k(time_step):
    mesh, mode, w = torus_mode(a=3, b=2)
    out = implicit_fairing(mesh, weights="uniform", time_step=time_step, preserve_volume=False)
    assert np.abs(out.vertices[:, 0] - mode / (1 + time_step * (1 - w))).max() < 1e-12


# ---------------------------------------------------------------- planes
def test_cotan_smoothing_leaves_a_jittered_planar_grid_exactly_in_place():
    """The cotan Laplacian reproduces linear functions: every interior vertex is already at its
    weighted average, so a planar triangulation is a fixed point (not only: it stays planar)."""
    mesh, _ = jittered_grid(12, amount=0.15)
    assert edge_weights(mesh, "cotan")[~boundary_edges(mesh)].min() > 0   # nothing for PMP's clamp to cut
    for smoother in (laplacian_smoothing, taubin, tangential_smoothing):
        out = smoother(mesh, weights="cotan", iterations=20)
        assert np.abs(out.vertices - mesh.vertices).max() < 1e-12


def _distance_to_plane_of(mesh, vertices):
    center = mesh.vertices.mean(axis=0)
    normal = np.linalg.svd(mesh.vertices - center)[2][2]
    return np.abs((vertices - center) @ normal)


@pytest.mark.parametrize("weights", ["inverse-length", "uniform", "gaussian"])
def test_graph_weight_smoothing_moves_planar_vertices_within_their_plane(weights):
    """Without linear precision the interior vertices do move, but only tangentially."""
    mesh, interior = jittered_grid(12, amount=0.15)
    for smoother in (laplacian_smoothing, tangential_smoothing, hc_laplacian):
        out = smoother(mesh, weights=weights, iterations=10)
        assert _distance_to_plane_of(mesh, out.vertices).max() < 1e-12
        assert np.abs(out.vertices - mesh.vertices)[interior].max() > 1e-3


def test_bilateral_denoising_leaves_a_plane_unchanged():
    mesh, _ = jittered_grid(10)
    out = bilateral_denoising(mesh, iterations=3, boundary="smooth")
    assert np.abs(out.vertices - mesh.vertices).max() < 1e-14  # every h is 0


# ---------------------------------------------------------------- spheres
def test_uniform_laplacian_shrinks_a_sphere_and_taubin_and_hc_keep_its_volume():
    sphere = shapes.icosphere(5)
    _, lap = laplacian_smoothing(sphere, iterations=50, return_report=True)
    _, tau = taubin(sphere, iterations=50, lam=0.5, mu=-0.53, return_report=True)
    _, hc = hc_laplacian(sphere, iterations=50, return_report=True)
    assert lap.volume_ratio < 0.96
    assert abs(tau.volume_ratio - 1) < 0.01
    assert abs(hc.volume_ratio - 1) < 0.01
    volumes = [laplacian_smoothing(sphere, iterations=k).volume for k in (0, 5, 10, 20)]
    assert np.all(np.diff(volumes) < 0)


@pytest.mark.parametrize("name", list(METHODS))
def test_every_method_brings_a_noisy_sphere_closer_to_the_true_sphere(name):
    noisy = noisy_sphere()
    before = rms_to_unit_sphere(noisy)
    out = METHODS[name](noisy)
    after = rms_to_unit_sphere(out)
    # tangential smoothing only re-spaces vertices within the surface: a small gain
    assert after < (0.999 if name == "tangential" else 0.5) * before


def test_hc_loses_far_less_volume_than_laplacian_on_a_noisy_sphere():
    noisy = noisy_sphere(level=4)
    _, hc = hc_laplacian(noisy, iterations=10, return_report=True)
    _, lap = laplacian_smoothing(noisy, iterations=10, lam=1.0, return_report=True)
    assert (1 - hc.volume_ratio) < 0.1 * (1 - lap.volume_ratio)


def test_implicit_fairing_restores_the_volume_of_a_closed_mesh():
    noisy = noisy_sphere(level=4)
    _, report = implicit_fairing(noisy, time_step=20.0, iterations=3, return_report=True)
    assert report.volume_ratio == pytest.approx(1.0, abs=1e-12)
    assert report.details["volume_rescaled"]
    _, unscaled = implicit_fairing(noisy, time_step=20.0, iterations=3, preserve_volume=False, return_report=True)
    assert unscaled.volume_ratio < 0.999


def test_bilateral_radial_bias_on_a_sphere_is_small():
    sphere = shapes.icosphere(5)
    out = bilateral_denoising(sphere, iterations=1, sigma_c=0.05)
    change = np.linalg.norm(out.vertices, axis=1).mean() - 1.0
    assert abs(change) < 0.005


def test_bilateral_keeps_a_ridge_that_laplacian_rounds():
    n = 24
    grid = shapes.grid(n, n)
    v = grid.vertices.copy()
    v[:, 2] = 0.5 - np.abs(v[:, 0] - 0.5)        # a 90° ridge along x = 0.5
    rng = np.random.default_rng(3)
    noisy = v + rng.normal(0, 0.002, v.shape)
    mesh = grid.copy_with(vertices=noisy)
    ridge = np.isclose(v[:, 0], 0.5) & (v[:, 1] > 0.1) & (v[:, 1] < 0.9)
    error_bilateral = np.abs(bilateral_denoising(mesh, iterations=3, sigma_s=0.004).vertices[ridge, 2] - 0.5).mean()
    error_laplacian = np.abs(laplacian_smoothing(mesh, iterations=3).vertices[ridge, 2] - 0.5).mean()
    assert error_bilateral < 0.5 * error_laplacian


# ---------------------------------------------------------------- global least squares (Ji et al. 2005)
def test_global_smoothing_keeps_barycenters_and_volume_on_a_noisy_sphere():
    noisy = noisy_sphere(level=4)
    out, report = global_laplacian_smoothing(noisy, return_report=True)
    assert abs(report.volume_ratio - 1) < 0.005
    assert rms_to_unit_sphere(out) < 0.5 * rms_to_unit_sphere(noisy)
    assert report.details["solver"] == "direct"      # "auto" on 2,562 vertices


def test_global_smoothing_reproduces_barycenters_in_the_limit_of_a_large_barycenter_weight():
    noisy = noisy_sphere(level=3)
    out = global_laplacian_smoothing(noisy, barycenter_weight=1e5)
    barycenters = lambda m: m.vertices[m.faces].mean(axis=1)
    assert np.abs(barycenters(out) - barycenters(noisy)).max() < 1e-8


def test_global_smoothing_with_one_hard_anchor_and_no_barycenters_collapses_to_it():
    sphere = shapes.icosphere(2)
    out = global_laplacian_smoothing(sphere, barycenter_weight=0.0, anchors=[5], anchor_weight=np.inf)
    assert np.abs(out.vertices - sphere.vertices[5]).max() < 1e-10


def test_global_smoothing_keeps_hard_anchors_exactly_and_soft_ones_nearly():
    noisy = noisy_sphere(level=3)
    anchors = np.arange(0, noisy.n_vertices, 17)
    hard = global_laplacian_smoothing(noisy, anchors=anchors, anchor_weight=np.inf)
    assert np.array_equal(hard.vertices[anchors], noisy.vertices[anchors])
    kept = global_laplacian_smoothing(noisy, keep=anchors)
    assert np.array_equal(kept.vertices[anchors], noisy.vertices[anchors])
    soft = global_laplacian_smoothing(noisy, anchors=anchors, anchor_weight=5.0)
    free = global_laplacian_smoothing(noisy)
    moved = lambda m: np.linalg.norm(m.vertices[anchors] - noisy.vertices[anchors], axis=1).mean()
    assert moved(soft) < 0.2 * moved(free)


def test_global_smoothing_solvers_agree():
    noisy = noisy_sphere(level=3)
    direct = global_laplacian_smoothing(noisy, solver="direct")
    b, report = global_laplacian_smoothing(noisy, solver="lsqr", return_report=True)
    assert np.abs(direct.vertices - b.vertices).max() < 1e-7
    assert len(report.details["lsqr_iterations"]) == 3
    c, report = global_laplacian_smoothing(noisy, solver="cg", return_report=True)
    assert np.abs(direct.vertices - c.vertices).max() < 1e-8
    assert report.details["solver"] == "cg" and report.details["cg_iterations"][0] < 200


def test_implicit_fairing_solvers_agree_and_cg_is_warm_started():
    noisy = noisy_sphere(level=4)
    direct = implicit_fairing(noisy, iterations=3, solver="direct")
    cg, report = implicit_fairing(noisy, iterations=3, solver="cg", return_report=True)
    assert np.abs(direct.vertices - cg.vertices).max() < 1e-8
    steps = report.details["cg_iterations"]
    assert len(steps) == 3 and steps[2] < steps[0]


def test_global_smoothing_without_any_constraint_is_singular():
    with pytest.raises(SolverError):
        global_laplacian_smoothing(shapes.icosphere(2), barycenter_weight=0.0)


# ---------------------------------------------------------------- fairing (Liepa 2003)
@pytest.mark.parametrize("order", [1, 2, 3])
@pytest.mark.parametrize("weights", ["cotan", "uniform", "inverse-length"])
def test_fairing_a_region_of_a_plane_returns_it_to_the_plane(order, weights):
    grid = shapes.grid(16, 16)
    center = np.linalg.norm(grid.vertices[:, :2] - 0.5, axis=1) < 0.25
    rng = np.random.default_rng(0)
    v = grid.vertices.copy()
    v[center, 2] = rng.normal(0, 0.05, center.sum())
    out = fair(grid.copy_with(vertices=v), center, order=order, weights=weights)
    assert np.abs(out.vertices[:, 2]).max() < 1e-12
    assert np.array_equal(out.vertices[~center], v[~center])


def test_bilaplacian_fairing_of_a_spherical_cap_stays_near_the_sphere():
    sphere = shapes.icosphere(5)
    cap = sphere.vertices[:, 2] > 0.9                 # about 200 vertices
    flattened = sphere.vertices.copy()
    flattened[cap, 2] = 0.9
    out = fair(sphere.copy_with(vertices=flattened), cap, order=2)
    radius = np.linalg.norm(out.vertices[cap], axis=1)
    assert np.abs(radius - 1).max() < 0.01
    membrane = fair(sphere.copy_with(vertices=flattened), cap, order=1)
    assert np.abs(np.linalg.norm(membrane.vertices[cap], axis=1) - 1).max() > np.abs(radius - 1).max()


def test_fairing_needs_fixed_vertices():
    sphere = shapes.icosphere(2)
    with pytest.raises(ValueError, match="fixed"):
        fair(sphere, np.ones(sphere.n_vertices, bool))
    with pytest.raises(ValueError, match="order"):
        fair(sphere, [0], order=0)


# ---------------------------------------------------------------- constraints, boundaries, contracts
@pytest.mark.parametrize("name", ITERATIVE + ["global"])
def test_inputs_are_never_changed(name):
    noisy = noisy_sphere(level=2)
    before = noisy.vertices.copy()
    METHODS[name](noisy)
    assert np.array_equal(noisy.vertices, before)
    assert not noisy.vertices.flags.writeable


def _noisy_grid(n=12, seed=1):
    grid = shapes.grid(n, n)
    rng = np.random.default_rng(seed)
    return grid.copy_with(vertices=grid.vertices + rng.normal(0, 0.01, grid.vertices.shape))


@pytest.mark.parametrize("name", ITERATIVE + ["global"])
def test_boundary_vertices_are_fixed_by_default(name):
    mesh = _noisy_grid()
    boundary = np.zeros(mesh.n_vertices, bool)
    boundary[mesh.edges[np.bincount(mesh.corner_edges) == 1].ravel()] = True
    out = METHODS[name](mesh)
    assert np.array_equal(out.vertices[boundary], mesh.vertices[boundary])
    assert np.abs(out.vertices[~boundary] - mesh.vertices[~boundary]).max() > 1e-4


@pytest.mark.parametrize("name", ITERATIVE + ["global"])
def test_kept_vertices_do_not_move(name):
    noisy = noisy_sphere(level=2)
    keep = np.arange(0, noisy.n_vertices, 5)
    out = METHODS[name](noisy, keep=keep)
    assert np.array_equal(out.vertices[keep], noisy.vertices[keep])


def _uneven_square(seed=2):
    """A flat grid whose bottom side (y = 0) is unevenly spaced, with its side and corner vertices."""
    grid = shapes.grid(10, 10)
    v = grid.vertices.copy()
    x, y = v[:, 0], v[:, 1]
    side = np.isclose(y, 0) & (x > 0) & (x < 1)
    v[side, 0] += np.random.default_rng(seed).uniform(-0.03, 0.03, side.sum())
    corners = np.flatnonzero(np.isin(x, (0, 1)) & np.isin(y, (0, 1)))
    return grid.copy_with(vertices=v), side, corners


@pytest.mark.parametrize("smoother", [laplacian_smoothing, taubin, hc_laplacian, implicit_fairing])
def test_boundary_along_keeps_straight_sides_on_their_lines(smoother):
    """Boundary vertices move along the boundary polygon: a straight side between two kept
    corners ("along" would round unkept corners off) stays on its line while its vertices even out."""
    mesh, side, corners = _uneven_square()
    v = mesh.vertices
    out = smoother(mesh, boundary="along", weights="uniform", keep=corners)
    assert np.abs(out.vertices[side, 1]).max() < 1e-12       # still on y = 0
    assert np.abs(out.vertices[side, 0] - v[side, 0]).max() > 1e-4   # but re-spaced along it
    assert np.diff(np.sort(out.vertices[side, 0])).std() < np.diff(np.sort(v[side, 0])).std()


def test_cotan_boundary_along_has_the_linear_precision_of_the_polygon_laplacian():
    """Cotan rows use 1/length on the boundary curve (the 1-D FEM Laplacian), which reproduces
    linear functions: an unevenly spaced straight side is already at rest."""
    mesh, side, corners = _uneven_square()
    for smoother in (laplacian_smoothing, implicit_fairing):
        out = smoother(mesh, boundary="along", weights="cotan", keep=corners)
        assert np.abs(out.vertices[side] - mesh.vertices[side]).max() < 1e-12


def test_boundary_smooth_lets_the_rim_shrink_inwards():
    grid = shapes.grid(10, 10)
    out = laplacian_smoothing(grid, boundary="smooth", iterations=20)
    assert out.bounds[1, 0] - out.bounds[0, 0] < 0.99


def test_report_counts_iterations_and_calls_back_each_one():
    seen = []
    out, report = taubin(noisy_sphere(level=2), iterations=4, callback=seen.append, return_report=True)
    assert isinstance(report, SmoothingReport) and isinstance(out, Mesh)
    assert seen == [1, 2, 3, 4] and report.iterations == 4
    assert report.details["pass_band"] == pytest.approx(1 / 0.5 - 1 / 0.53)
    assert report.to_dict()["volume_ratio"] == report.volume_ratio
    _, open_report = taubin(shapes.grid(4, 4), return_report=True)
    assert open_report.volume_ratio is None


def test_taubin_needs_mu_below_minus_lambda_and_hc_refuses_weights_outside_the_unit_interval():
    sphere = shapes.icosphere(1)
    with pytest.raises(ValueError, match="mu < -lam"):
        taubin(sphere, lam=0.5, mu=0.6)
    with pytest.raises(ValueError, match="mu < -lam"):
        taubin(sphere, lam=0.5, mu=-0.4)
    with pytest.raises(ValueError, match="alpha"):
        hc_laplacian(sphere, alpha=1.5)
    with pytest.raises(ValueError, match="boundary"):
        laplacian_smoothing(sphere, boundary="free")
    with pytest.raises(ValueError, match="boundary"):
        bilateral_denoising(sphere, boundary="along")


def test_polygon_meshes_smooth_with_graph_weights_and_refuse_cotan():
    torus = shapes.torus(quads=True)
    rng = np.random.default_rng(0)
    noisy = torus.copy_with(vertices=torus.vertices + rng.normal(0, 0.005, torus.vertices.shape))
    for smoother in (laplacian_smoothing, taubin, hc_laplacian, pushback_smoothing, bilateral_denoising,
                     global_laplacian_smoothing):
        out = smoother(noisy)
        assert out.is_quad_mesh and out.n_vertices == torus.n_vertices
    with pytest.raises(NotTriangleMeshError):
        laplacian_smoothing(noisy, weights="cotan")


def test_normal_attributes_are_dropped_and_others_kept():
    sphere = shapes.icosphere(2)
    mesh = sphere.copy_with(vertex_attributes={"normal": sphere.vertices, "color": np.ones((sphere.n_vertices, 3))})
    out = taubin(mesh)
    assert "normal" not in out.vertex_attributes and "color" in out.vertex_attributes


def test_zero_iterations_return_the_same_positions():
    noisy = noisy_sphere(level=2)
    for name in ITERATIVE:
        assert np.array_equal(METHODS[name](noisy, iterations=0).vertices, noisy.vertices)


def test_deprecated_keyword_names_warn_and_give_the_same_smoothing():
    noisy = noisy_sphere(level=2)
    with pytest.warns(DeprecationWarning, match="'beta' is deprecated.*'barycenter_weight'"):
        old = global_laplacian_smoothing(noisy, beta=0.3)
    assert np.array_equal(old.vertices, global_laplacian_smoothing(noisy, barycenter_weight=0.3).vertices)
    with pytest.warns(DeprecationWarning, match="'alpha' is deprecated.*'anchor_weight'"):
        old = global_laplacian_smoothing(noisy, anchors=[0, 7], alpha=2.0)
    assert np.array_equal(old.vertices, global_laplacian_smoothing(noisy, anchors=[0, 7], anchor_weight=2.0).vertices)
    with pytest.warns(DeprecationWarning, match="'normal_weighting' is deprecated.*'normal_weights'"):
        old = tangential_smoothing(noisy, normal_weighting="area", iterations=2)
    assert np.array_equal(old.vertices, tangential_smoothing(noisy, normal_weights="area", iterations=2).vertices)


def sliver_disc():
    """A bumpy disc whose inner fan holds two non-obtuse slivers (about 2-degree apexes, two 89-degree
    angles each) and whose outer rim is planar."""
    angles = np.radians([0.0, 2.0, 60.0, 120.0, 178.0, 180.0, 240.0, 300.0])
    ring = np.stack([np.cos(angles), np.sin(angles), np.zeros(8)], axis=1)
    inner = ring + np.stack([0 * angles, 0 * angles, 0.02 * np.cos(3 * angles)], axis=1)
    vertices = np.concatenate([[[0.0, 0.0, 0.2]], inner, 2 * ring])
    k = np.arange(8)
    inner, outer = 1 + k, 9 + k
    nxt_inner, nxt_outer = 1 + (k + 1) % 8, 9 + (k + 1) % 8
    faces = np.concatenate([np.stack([np.zeros(8, int), inner, nxt_inner], 1),
                            np.stack([inner, outer, nxt_outer], 1), np.stack([inner, nxt_outer, nxt_inner], 1)])
    return Mesh(vertices, faces)


def test_implicit_fairing_solves_with_the_unclamped_cotan_laplacian_and_mass_matrix():
    from meshforge.geometry.laplacian import laplacian, vertex_areas

    mesh = sliver_disc()
    free = np.zeros(mesh.n_vertices, bool)
    free[:9] = True
    x = mesh.vertices

    def one_step(clamp, t=2.0):
        L = laplacian(mesh, "cotan", clamp=clamp).toarray()       # W − D
        areas = vertex_areas(mesh, "voronoi", clamp=clamp)
        mass = areas / (areas[free].sum() / -np.trace(L[np.ix_(free, free)]))   # scale-free time step
        system = np.diag(mass[free]) - t * L[np.ix_(free, free)]
        rhs = mass[free, None] * x[free] + t * L[np.ix_(free, ~free)] @ x[~free]
        out = x.copy()
        out[free] = np.linalg.solve(system, rhs)
        return out

    faired = implicit_fairing(mesh, time_step=2.0).vertices
    assert np.abs(faired - one_step(clamp=False)).max() < 1e-12
    assert np.abs(faired - one_step(clamp=True)).max() > 1e-6    # the clamp would change the result here
