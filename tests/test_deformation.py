"""Laplacian surface editing (naive, Sorkine et al. 2004's similarity-invariant editor, ARAP).

Oracles: exact invariances of the energies (translation, uniform scale, in-plane rotation:
Sorkine et al. 2004), the growth 2 sin(θ/2)|δ| of the naive editor's detail error under rotation,
the monotone energy of Sorkine & Alexa 2007's local/global iterations, libigl's ARAP on the same
mesh and handles, brute-force region growing, and counted factorisations.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import deformation, shapes
from meshforge.deformation import Deformer, laplacian_edit, region_of_interest
from meshforge.errors import NotTriangleMeshError, ParameterError
from meshforge.geometry.laplacian import boundary_edges


def jittered_plane(n=12, seed=0):
    """A planar (z = 0) triangulated square with irregular vertices, so that δ ≠ 0."""
    grid = shapes.grid(n, n)
    rng = np.random.default_rng(seed)
    v = np.array(grid.vertices)
    interior = np.ones(len(v), bool)
    interior[np.unique(grid.edges[boundary_edges(grid)])] = False
    v[interior, :2] += rng.uniform(-0.3, 0.3, (interior.sum(), 2)) / n
    return grid.copy_with(vertices=v), np.flatnonzero(~interior)


def bumpy_disc(n=10, seed=1):
    """A curved open surface: the plane above with a smooth bump and noise in z."""
    plane, boundary = jittered_plane(n, seed)
    v = np.array(plane.vertices)
    rng = np.random.default_rng(seed)
    v[:, 2] = 0.3 * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1]) + 0.01 * rng.normal(size=len(v))
    return plane.copy_with(vertices=v), boundary


def bar(n_along=16, n_around=12):
    tube = shapes.cylinder(radius=0.25, height=2.0, n_around=n_around, n_along=n_along)
    z = tube.vertices[:, 2]
    return tube, np.flatnonzero(z < 1e-9), np.flatnonzero(z > 2.0 - 1e-9)


def rotation_z(theta):
    c, s = np.cos(theta), np.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def deltas(mesh, weights="uniform"):
    from meshforge.deformation._linear import delta_operator

    laplacian, _ = delta_operator(mesh, weights)
    return laplacian @ mesh.vertices


def move_all(mesh, vertices, transform):
    return {int(v): transform(mesh.vertices[v]) for v in vertices}


# -- exact invariances (Sorkine et al. 2004) -----------------------------------------------------------

@pytest.mark.parametrize("method", ["naive", "lse"])
@pytest.mark.parametrize("constraint", ["hard", "soft"])
def test_translating_every_constraint_translates_the_mesh_exactly(method, constraint):
    mesh, boundary = bumpy_disc()
    t = np.array([0.3, -0.7, 1.1])
    edited = laplacian_edit(mesh, handles=move_all(mesh, boundary, lambda p: p + t), method=method,
                            constraint=constraint)
    np.testing.assert_allclose(edited.vertices, mesh.vertices + t, atol=1e-10)


@pytest.mark.parametrize("weights", ["cotan", "uniform"])
def test_uniform_scale_is_exact_for_lse_and_not_for_naive(weights):
    mesh, boundary = bumpy_disc()
    scale = 1.6
    handles = move_all(mesh, boundary, lambda p: scale * p)
    lse = laplacian_edit(mesh, handles=handles, method="lse", weights=weights)
    naive = laplacian_edit(mesh, handles=handles, method="naive", weights=weights)
    np.testing.assert_allclose(lse.vertices, scale * mesh.vertices, atol=1e-10)
    assert np.abs(naive.vertices - scale * mesh.vertices).max() > 1e-2


@pytest.mark.parametrize("theta_degrees", [10, 45, 90])
def test_in_plane_rotation_is_exact_for_lse_on_a_planar_mesh(theta_degrees):
    mesh, boundary = jittered_plane()
    rotation = rotation_z(np.radians(theta_degrees))
    edited = laplacian_edit(mesh, handles=move_all(mesh, boundary, lambda p: rotation @ p), method="lse")
    np.testing.assert_allclose(edited.vertices, mesh.vertices @ rotation.T, atol=1e-10)


def test_naive_editing_leaves_details_unrotated_error_two_sin_half_theta_times_delta():
    mesh, boundary = jittered_plane(16)
    delta = deltas(mesh)
    interior = np.setdiff1d(np.arange(mesh.n_vertices), boundary)
    ratios = []
    for theta in np.radians([10.0, 30.0, 60.0]):
        rotation = rotation_z(theta)
        edited = laplacian_edit(mesh, handles=move_all(mesh, boundary, lambda p: rotation @ p), method="naive",
                                weights="uniform")
        error = np.linalg.norm(deltas(edited)[interior] - delta[interior] @ rotation.T, axis=1)
        expected = 2 * np.sin(theta / 2) * np.linalg.norm(delta[interior], axis=1)
        ratios.append(error.sum() / expected.sum())
        # and the output is not the rotated mesh
        assert np.abs(edited.vertices - mesh.vertices @ rotation.T).max() > 1e-3
    np.testing.assert_allclose(ratios, 1.0, atol=0.1)


def twisted_bar_detail(degrees, weights):
    """Twist a tube's top ring by ``degrees`` about its axis, bottom anchored: per method, the mean
    detail error ‖δ'_i − R(z_i) δ_i‖ / ‖δ_i‖ against the exact twist R(z) = R_z(θ z / H), and the
    mean magnitude ratio ‖δ'_i‖ / ‖δ_i‖."""
    tube, bottom, top = bar()
    theta = np.radians(degrees)
    handles = move_all(tube, top, lambda p: rotation_z(theta) @ p)
    delta = deltas(tube, weights)
    size = np.linalg.norm(delta, axis=1)
    angle = theta * tube.vertices[:, 2] / 2.0
    c, s = np.cos(angle), np.sin(angle)
    twisted = np.stack([c * delta[:, 0] - s * delta[:, 1], s * delta[:, 0] + c * delta[:, 1], delta[:, 2]], axis=1)
    error, magnitude = {}, {}
    for method in deformation.METHODS:
        new = deltas(laplacian_edit(tube, handles=handles, anchors=bottom, method=method, weights=weights,
                                    iterations=50), weights)
        error[method] = float(np.mean(np.linalg.norm(new - twisted, axis=1) / size))
        magnitude[method] = float(np.mean(np.linalg.norm(new, axis=1) / size))
    return error, magnitude


@pytest.mark.parametrize("degrees, weights, expected", [
    (90, "uniform", {"naive": 0.6140, "lse": 0.4041}),
    (45, "cotan", {"naive": 0.2387, "lse": 0.1443}),
])
def test_twisted_bar_lse_keeps_detail_better_than_naive_regression(degrees, weights, expected):
    error, magnitude = twisted_bar_detail(degrees, weights)
    assert error["arap"] < error["lse"] < error["naive"]
    for method, value in expected.items():        # regression values (this tube, these handles)
        assert error[method] == pytest.approx(value, abs=2e-3)
    if degrees == 90:
        # the linearised rotations s I + [h]× of a 90° twist scale the detail up (Sorkine et al. 2004
        # note that large rotations are only approximated): the magnitude ratio does not favour LSE here
        assert magnitude["naive"] == pytest.approx(0.8746, abs=2e-3)
        assert magnitude["lse"] == pytest.approx(1.1473, abs=2e-3)


# -- ARAP (Sorkine & Alexa 2007) ---------------------------------------------------------------------

@pytest.mark.parametrize("energy", deformation.ENERGIES)
@pytest.mark.parametrize("constraint", deformation.CONSTRAINTS)
@pytest.mark.parametrize("anderson", [0, 5])
def test_arap_energy_never_increases(energy, constraint, anderson):
    tube, bottom, top = bar()
    handles = {int(v): tube.vertices[v] + (0.8, 0.0, -0.3) for v in top}
    _, report = laplacian_edit(tube, handles=handles, anchors=bottom, method="arap", energy=energy, iterations=40,
                               tolerance=0, constraint=constraint, anderson=anderson, return_report=True)
    energies = np.array(report.energies)
    # tolerance 0 stops only where E no longer falls: never within 40 plain iterations; the accelerated
    # ones may get there (to rounding) sooner
    assert len(energies) == report.iterations + 1
    assert report.iterations == 40 if anderson == 0 else 10 <= report.iterations <= 40
    assert np.all(np.diff(energies) <= 1e-12 * energies[0])
    assert energies[-1] < 0.5 * energies[0]


def test_arap_reproduces_a_rigid_motion_of_all_constraints():
    mesh, boundary = bumpy_disc(8)
    rotation = rotation_z(0.7) @ np.array([[1, 0, 0], [0, np.cos(0.4), -np.sin(0.4)], [0, np.sin(0.4), np.cos(0.4)]])
    shift = np.array([0.2, 0.1, -0.3])
    handles = move_all(mesh, boundary, lambda p: rotation @ p + shift)
    edited, report = laplacian_edit(mesh, handles=handles, method="arap", iterations=300, tolerance=1e-15,
                                    return_report=True)
    assert report.energies[-1] < 1e-12
    np.testing.assert_allclose(edited.vertices, mesh.vertices @ rotation.T + shift, atol=1e-6)


@pytest.mark.parametrize("energy", deformation.ENERGIES)
def test_arap_matches_libigl_within_1e_3_of_the_diagonal(energy):
    igl = pytest.importorskip("igl")
    tube, bottom, top = bar(n_along=12, n_around=12)
    v, f = np.array(tube.vertices), np.array(tube.faces, dtype=np.int64)
    shift = np.array([0.6, 0.2, -0.2])
    b = np.concatenate([bottom, top]).astype(np.int32)
    bc = np.concatenate([v[bottom], v[top] + shift])
    data = igl.ARAPData()
    data.energy = {"spokes": igl.ARAP_ENERGY_TYPE_SPOKES,
                   "spokes-and-rims": igl.ARAP_ENERGY_TYPE_SPOKES_AND_RIMS}[energy]
    data.max_iter = 1000
    igl.arap_precomputation(v, f, 3, b, data)
    start = v.copy()
    start[b] = bc
    reference = igl.arap_solve(bc, data, start)
    edited = laplacian_edit(tube, handles={int(i): v[i] + shift for i in top}, anchors=bottom, method="arap",
                            energy=energy, iterations=1000, tolerance=1e-13)
    assert np.linalg.norm(edited.vertices - reference, axis=1).max() < 1e-3 * tube.bbox_diagonal


# -- the Deformer: one factorisation, many solves ------------------------------------------------------

@pytest.mark.parametrize("method", deformation.METHODS)
def test_deformer_factorises_once_for_many_handle_positions(method, monkeypatch):
    from meshforge.deformation import _arap, _linear

    calls = []
    for module in (_arap, _linear):
        original = module.factorize
        monkeypatch.setattr(module, "factorize", lambda *a, _f=original, **k: calls.append(1) or _f(*a, **k))
    tube, bottom, top = bar(n_along=8)
    converged = dict(iterations=500, tolerance=1e-14) if method == "arap" else {}
    deformer = Deformer(tube, handles=top, anchors=bottom, method=method, **converged)
    results = [deformer.deform(tube.vertices[top] + (0.1 * k, 0.0, 0.0)) for k in range(4)]
    assert len(calls) == 1 and deformer.factorizations == 1
    one_shot = laplacian_edit(tube, handles={int(v): tube.vertices[v] + (0.3, 0.0, 0.0) for v in top},
                              anchors=bottom, method=method, **converged)
    tolerance = 1e-10 if method != "arap" else 1e-4 * tube.bbox_diagonal   # ARAP: warm start, same minimum
    np.testing.assert_allclose(results[3].vertices, one_shot.vertices, atol=tolerance)


def test_arap_drag_warm_starts_agree_with_cold_converged_solves_and_stay_monotone():
    """A Deformer dragged through frames (warm start: the previous rotations, then extrapolated along
    the drag, Anderson-accelerated, stopped by the default relative energy tolerance) lands within
    1e-3 of the diagonal of a cold solve run to convergence at every frame."""
    tube, bottom, top = bar(n_along=12, n_around=12)
    deformer = Deformer(tube, handles=top, anchors=bottom, method="arap", iterations=200)
    for frame in range(6):
        targets = tube.vertices[top] + (0.1 + 0.03 * frame, 0.0, -0.02 * frame)
        warm, report = deformer.deform(targets, return_report=True)
        energies = np.array(report.energies)
        assert np.all(np.diff(energies) <= 1e-12 * energies[0])
        cold = laplacian_edit(tube, handles={int(v): p for v, p in zip(top, targets)}, anchors=bottom,
                              method="arap", iterations=2000, tolerance=1e-14, anderson=0)
        assert np.linalg.norm(warm.vertices - cold.vertices, axis=1).max() < 1e-3 * tube.bbox_diagonal
        if frame >= 2:          # the warm start is closer than the cold one: fewer iterations
            assert report.iterations < first.iterations
        if frame == 0:
            first = report


@pytest.mark.parametrize("energy", deformation.ENERGIES)
def test_anderson_acceleration_reaches_the_plain_fixed_point_in_fewer_iterations(energy):
    tube, bottom, top = bar()
    handles = {int(v): tube.vertices[v] + (0.8, 0.0, -0.3) for v in top}
    runs = {window: laplacian_edit(tube, handles=handles, anchors=bottom, method="arap", energy=energy,
                                   iterations=3000, tolerance=1e-13, anderson=window, return_report=True)
            for window in (0, 5)}
    (plain, plain_report), (fast, fast_report) = runs[0], runs[5]
    np.testing.assert_allclose(fast.vertices, plain.vertices, atol=1e-5 * tube.bbox_diagonal)
    assert fast_report.iterations < 0.5 * plain_report.iterations
    assert np.all(np.diff(fast_report.energies) <= 1e-12 * fast_report.energies[0])


def test_hard_constraints_put_handles_on_target_and_keep_anchors():
    tube, bottom, top = bar(n_along=8)
    handles = {int(v): tube.vertices[v] + (0.5, 0.2, 0.1) for v in top}
    for method in deformation.METHODS:
        edited, report = laplacian_edit(tube, handles=handles, anchors=bottom, method=method, return_report=True)
        np.testing.assert_allclose(edited.vertices[top], np.array(list(handles.values())), atol=1e-12)
        np.testing.assert_array_equal(edited.vertices[bottom], tube.vertices[bottom])
        assert report.handle_error < 1e-12 and report.moved_vertices == tube.n_vertices - len(top) - len(bottom)


def test_soft_constraints_approach_the_targets_as_omega_grows():
    tube, bottom, top = bar(n_along=8)
    handles = {int(v): tube.vertices[v] + (0.5, 0.0, 0.0) for v in top}
    errors = [laplacian_edit(tube, handles=handles, anchors=bottom, constraint="soft", omega=omega,
                             return_report=True)[1].handle_error for omega in (0.3, 1.0, 10.0, 100.0)]
    assert all(a > b for a, b in zip(errors, errors[1:])) and errors[-1] < 1e-3


# -- region of interest -------------------------------------------------------------------------------

def test_region_rings_match_breadth_first_growth_and_the_rest_stays_fixed():
    mesh, _ = bumpy_disc(10)
    tip = 60
    adjacency = np.zeros((mesh.n_vertices,) * 2, bool)
    adjacency[mesh.edges[:, 0], mesh.edges[:, 1]] = adjacency[mesh.edges[:, 1], mesh.edges[:, 0]] = True
    reached = np.zeros(mesh.n_vertices, bool)
    reached[tip] = True
    for _ in range(3):
        reached = reached | adjacency[reached].any(axis=0)
    region = region_of_interest(mesh, [tip], rings=3)
    np.testing.assert_array_equal(region, reached)
    edited = laplacian_edit(mesh, handles={tip: mesh.vertices[tip] + (0, 0, 0.2)}, region=region,
                            method="lse")
    np.testing.assert_array_equal(edited.vertices[~region], mesh.vertices[~region])
    assert np.abs(edited.vertices[region] - mesh.vertices[region]).max() > 0.05


def test_region_distance_along_edges_is_the_height_on_a_cylinder():
    tube, bottom, _ = bar()
    region = region_of_interest(tube, bottom, distance=0.7)
    np.testing.assert_array_equal(region, tube.vertices[:, 2] <= 0.7 + 1e-12)


# -- parameters and inputs ----------------------------------------------------------------------------

def test_input_is_not_changed_and_faces_are_kept():
    tube, bottom, top = bar(n_along=6)
    before = np.array(tube.vertices)
    edited = laplacian_edit(tube, handles={int(top[0]): (0.0, 0.0, 3.0)}, anchors=bottom, method="arap")
    np.testing.assert_array_equal(tube.vertices, before)
    np.testing.assert_array_equal(edited.faces, tube.faces)


@pytest.mark.parametrize("call, message", [
    (dict(handles={10**6: (0, 0, 0)}), "vertex 1000000 does not exist"),
    (dict(handles={"x": (0, 0, 0)}), "'x' is not a vertex index"),
    (dict(handles={3: (0, 0)}), "position of vertex 3"),
    (dict(handles={3: (0, 0, float("nan"))}), "position of vertex 3"),
    (dict(handles={3: (0, 0, 1)}, anchors=[3]), "both a handle and an anchor"),
    (dict(handles={3: (0, 0, 1)}, method="fast"), "unknown method"),
    (dict(handles={3: (0, 0, 1)}, constraint="medium"), "unknown constraint"),
    (dict(handles={3: (0, 0, 1)}, omega=0), "omega"),
    (dict(handles={3: (0, 0, 1)}, iterations=-1), "iterations"),
    (dict(handles={3: (0, 0, 1)}, method="arap", anderson=1.5), "anderson"),
    (dict(handles={}), "at least one handle"),
    (dict(handles={3: (0, 0, 1)}, method="lse"), "three constrained vertices"),
    (dict(handles={3: (0, 0, 1)}, anchors=[10**6]), "vertex 1000000 does not exist"),
])
def test_bad_parameters_raise_parameter_errors_naming_them(call, message):
    mesh, _ = bumpy_disc(6)
    with pytest.raises(ParameterError, match=message):
        laplacian_edit(mesh, **call)


def test_cotan_weights_need_triangles_and_uniform_weights_take_quads():
    quads = shapes.grid(6, 6, quads=True)
    boundary = np.unique(quads.edges[boundary_edges(quads)])
    handles = {int(v): quads.vertices[v] * 2 for v in boundary}
    with pytest.raises(NotTriangleMeshError):
        laplacian_edit(quads, handles=handles)
    edited = laplacian_edit(quads, handles=handles, weights="uniform")
    np.testing.assert_allclose(edited.vertices, 2 * quads.vertices, atol=1e-10)
    edited = laplacian_edit(quads, handles=handles, weights="uniform", method="arap", energy="spokes")
    assert edited.n_faces == quads.n_faces


def test_arap_on_the_shared_bunny_converges_and_stays_monotone():
    from conftest import shared_mesh

    bunny = mf.load(shared_mesh("bunny.obj"))
    y = bunny.vertices[:, 1]
    low, high = np.flatnonzero(y < np.quantile(y, 0.1)), np.flatnonzero(y > np.quantile(y, 0.93))
    shift = 0.1 * bunny.bbox_diagonal
    _, report = laplacian_edit(bunny, handles={int(v): bunny.vertices[v] + shift for v in high}, anchors=low,
                               method="arap", iterations=20, tolerance=0, return_report=True)
    assert np.all(np.diff(report.energies) <= 1e-12 * report.energies[0])


# -- invariants over random similarity motions ---------------------------------------------------------

@settings(max_examples=15, deadline=None)
@given(scale=st.floats(0.2, 5.0), shift=st.tuples(*[st.floats(-10, 10)] * 3), angle=st.floats(-np.pi, np.pi))
def test_lse_reproduces_any_similarity_of_a_planar_mesh_in_its_plane(scale, shift, angle):
    mesh, boundary = jittered_plane(6)
    motion = scale * rotation_z(angle)
    handles = move_all(mesh, boundary, lambda p: motion @ p + np.array(shift))
    edited = laplacian_edit(mesh, handles=handles, method="lse")
    expected = mesh.vertices @ motion.T + np.array(shift)
    assert np.abs(edited.vertices - expected).max() < 1e-9 * max(1.0, scale, np.abs(shift).max())


def signed_svd_rotation(s):
    """The rotation R maximising tr(R s) (det R = +1): V diag(1, 1, ±1) Uᵀ for s = U Σ Vᵀ."""
    u, _, vt = np.linalg.svd(s)
    d = np.sign(np.linalg.det(vt.T @ u.T))
    return vt.T @ np.diag([1.0, 1.0, d]) @ u.T


def test_rotation_fit_matches_the_signed_svd_cold_and_warm_started():
    """The local step's Jacobi rotation fit against numpy's SVD: generic, reflected (det < 0),
    planar (rank 2), rank 1 and zero covariances, from the identity and from warm guesses (the
    eigenvectors of a perturbed matrix, and an arbitrary rotation): the same rotation, the best
    trace Σσ (with the sign on the smallest), det +1."""
    from meshforge.deformation._arap import _fit_rotations

    rng = np.random.default_rng(7)
    s = rng.normal(size=(200, 3, 3))
    s[50:70, :, 2] = 0.0                                      # planar 1-rings: rank 2
    s[70:80] = np.einsum("ni,nj->nij", rng.normal(size=(10, 3)), rng.normal(size=(10, 3)))     # rank 1
    s[80:85] = 0.0
    generic = np.r_[0:50, 85:200]
    expected = np.array([signed_svd_rotation(m) for m in s])
    best_trace = np.array([np.linalg.svd(m, compute_uv=False) @ [1, 1, np.sign(np.linalg.det(m)) or 1] for m in s])
    cold, eigenvectors = np.empty_like(s), np.empty_like(s)
    _fit_rotations(s, cold, eigenvectors, False)
    warm_stale, guesses = np.empty_like(s), np.empty_like(s)
    _fit_rotations(s + 1e-3 * rng.normal(size=s.shape), np.empty_like(s), guesses, False)
    _fit_rotations(s, warm_stale, guesses, True)
    arbitrary = np.array([signed_svd_rotation(m) for m in rng.normal(size=(200, 3, 3))])
    warm_arbitrary = np.empty_like(s)
    _fit_rotations(s, warm_arbitrary, arbitrary, True)
    for rotations in (cold, warm_stale, warm_arbitrary):
        assert np.abs(rotations[generic] - expected[generic]).max() < 1e-9
        assert np.abs(np.einsum("nij,nkj->nik", rotations, rotations) - np.eye(3)).max() < 1e-12
        assert np.allclose(np.linalg.det(rotations), 1.0, atol=1e-12)
        assert np.allclose(np.einsum("nij,nji->n", rotations, s), best_trace, atol=1e-10)
        assert np.array_equal(rotations[80:85], np.broadcast_to(np.eye(3), (5, 3, 3)))


def test_arap_drag_frames_are_as_close_to_convergence_as_the_cold_first_solve():
    """Handles dragged by 0.2% of the diagonal per frame: every warm-started frame, stopped by the same
    relative energy tolerance, lands within 2x the cold first solve's distance from its own converged
    answer (cold solves until E stops falling); the energy test waits for min(window, 3) falls."""
    tube, bottom, top = bar(n_along=12, n_around=12)
    diagonal = tube.bbox_diagonal
    for window in (5, 0):
        deformer = Deformer(tube, handles=top, anchors=bottom, method="arap", iterations=3000, anderson=window)
        distances = []
        for frame in range(5):
            targets = tube.vertices[top] + (0.3 + 0.002 * diagonal * frame, 0.0, 0.0)
            warm, report = deformer.deform(targets, return_report=True)
            converged = laplacian_edit(tube, handles={int(v): p for v, p in zip(top, targets)}, anchors=bottom,
                                       method="arap", iterations=3000, tolerance=0.0, anderson=window)
            distances.append(np.linalg.norm(warm.vertices - converged.vertices, axis=1).max() / diagonal)
            assert report.iterations >= min(window + 1, 3)
        assert max(distances[1:]) <= 2.0 * distances[0]
