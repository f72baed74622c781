"""Vertex and corner normals: Max's exactness on sphere-inscribed fans, the RMSE ranges quoted from Max
(1999) on random cubic surfaces (the experiment's set-up reconstructed), crease splitting, degenerate
input, the deprecated keyword names."""

import numpy as np
import pytest

import meshforge as mf
from meshforge.geometry.normals import WEIGHTS, corner_normals, vertex_normals

MAX_1999_RMSE = {  # RMSE range (degrees) per weighting as quoted from Max (1999): n = 3 and n = 9 neighbours
    "uniform": (7.3, 3.7), "area": (6.5, 2.8), "angle": (10.7, 3.4), "inverse-length": (7.3, 5.1), "max": (3.0, 1.5),
}


def fans_mesh(rings: np.ndarray) -> mf.Mesh:
    """One mesh holding many fans: centre vertex at the origin, ring (T, n, 3) around it, ccw."""
    t, n, _ = rings.shape
    centres = np.zeros((t, 1, 3))
    vertices = np.concatenate([centres, rings], axis=1).reshape(-1, 3)
    base = (np.arange(t) * (n + 1))[:, None]
    i = np.arange(n)
    faces = np.stack([np.broadcast_to(base, (t, n)), base + 1 + i, base + 1 + (i + 1) % n], axis=-1)
    return mf.Mesh(vertices, faces.reshape(-1, 3))


def star_shaped_angles(rng, t, n):
    angles = np.empty((0, n))
    while len(angles) < t:
        a = np.sort(rng.uniform(0, 2 * np.pi, (t, n)), axis=1)
        gaps = np.diff(np.concatenate([a, a[:, :1] + 2 * np.pi], axis=1), axis=1)
        angles = np.concatenate([angles, a[gaps.max(axis=1) < np.pi]])
    return angles[:t]


def max_experiment_rings(rng, t, n, coef=0.1):
    theta = star_shaped_angles(rng, t, n)
    a = rng.uniform(-coef, coef, (t, 7))[:, :, None]
    r = rng.uniform(0, 1, (t, n))
    x, y = r * np.cos(theta), r * np.sin(theta)
    z = (a[:, 0] * x * x + a[:, 1] * x * y + a[:, 2] * y * y + a[:, 3] * x**3 + a[:, 4] * x * x * y
         + a[:, 5] * x * y * y + a[:, 6] * y**3)
    return np.stack([x, y, z], axis=-1)


def centre_errors_degrees(mesh, n, weights):
    normals = vertex_normals(mesh, weights=weights)[:: n + 1]
    return np.degrees(np.arccos(np.clip(normals[:, 2], -1, 1)))


def test_max_weights_are_exact_on_fans_inscribed_in_a_sphere():
    rng = np.random.default_rng(7)
    for n in range(3, 10):
        t = 300
        radius = rng.uniform(0.5, 5, (t, 1))
        theta = star_shaped_angles(rng, t, n)
        polar = rng.uniform(0.2, 1.2, (t, n))  # angle from the centre vertex, seen from the sphere centre
        # sphere centred at (0, 0, R) through the origin: points R(sin p cos t, sin p sin t, 1 − cos p)
        ring = radius[..., None] * np.stack(
            [np.sin(polar) * np.cos(theta), np.sin(polar) * np.sin(theta), 1 - np.cos(polar)], axis=-1)
        mesh = fans_mesh(ring)
        exact = vertex_normals(mesh, weights="max")[:: n + 1]
        assert np.abs(exact - [0, 0, 1]).max() < 1e-12
        assert centre_errors_degrees(mesh, n, "area").max() > 1.0  # the test discriminates


def test_max_weights_are_exact_on_the_icosahedron_and_icosphere():
    for mesh in (mf.shapes.icosahedron(), mf.shapes.icosphere(3)):
        normals = vertex_normals(mesh, weights="max")
        assert np.abs(normals - mesh.vertices).max() < 1e-12


@pytest.mark.parametrize("n", [3, 9])
def test_rmse_table_matches_max_1999(n):
    rng = np.random.default_rng(12345)
    mesh = fans_mesh(max_experiment_rings(rng, 20000, n))
    rmse = {w: float(np.sqrt(np.mean(centre_errors_degrees(mesh, n, w) ** 2))) for w in WEIGHTS}
    for weights, published in MAX_1999_RMSE.items():
        assert rmse[weights] == pytest.approx(published[0 if n == 3 else 1], rel=0.04), weights


def test_max_beats_area_beats_uniform_at_every_valence():
    rng = np.random.default_rng(1)
    for n in range(3, 10):
        mesh = fans_mesh(max_experiment_rings(rng, 4000, n))
        rmse = {w: np.sqrt(np.mean(centre_errors_degrees(mesh, n, w) ** 2)) for w in ("max", "area", "uniform")}
        assert rmse["max"] < rmse["area"] < rmse["uniform"], (n, rmse)


def test_polygon_normals_use_vector_areas():
    cube = mf.shapes.cube()
    for weights in WEIGHTS:
        normals = vertex_normals(cube, weights=weights)
        assert np.allclose(normals, cube.vertices / np.sqrt(3)), weights


def test_degenerate_faces_contribute_nothing_and_isolated_vertices_get_zero():
    vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [2, 0, 0], [5, 5, 5]]
    mesh = mf.Mesh(vertices, [[0, 1, 2], [0, 1, 3]])  # second face has zero area
    for weights in WEIGHTS:
        normals = vertex_normals(mesh, weights=weights)
        assert np.isfinite(normals).all()
        assert np.allclose(normals[:3], [0, 0, 1]) and np.allclose(normals[3:], 0), weights


def test_corner_normals_split_at_cube_edges_and_match_vertex_normals_without_creases():
    cube = mf.shapes.cube().triangulate()
    split = corner_normals(cube, feature_angle=30)
    assert np.allclose(split, cube.face_normals[cube.corner_faces])
    smooth = corner_normals(cube, feature_angle=180)
    assert np.allclose(smooth, vertex_normals(cube)[cube.face_indices])


def test_corner_normals_keep_smooth_regions_together_and_split_only_at_the_crease():
    # a folded strip: two flat halves meeting at a 90-degree crease along x = 1
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, 0, -1], [1, 1, -1]], float)
    fold = mf.Mesh(v, [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]])
    normals = corner_normals(fold, feature_angle=45)
    assert np.allclose(normals[:6], [0, 0, 1]) and np.allclose(normals[6:], [1, 0, 0])
    assert np.allclose(corner_normals(fold, feature_angle=100)[[1, 6]], vertex_normals(fold)[[1, 1]])


def test_unknown_weights_are_a_clear_error():
    with pytest.raises(mf.ParameterError, match="choose one of"):
        vertex_normals(mf.shapes.cube(), weights="gouraud")
    with pytest.raises(mf.ParameterError, match="feature_angle"):
        corner_normals(mf.shapes.cube(), feature_angle=-1)


def test_corner_normals_split_exactly_at_the_sharp_edges_of_features():
    from meshforge.geometry.features import sharp_edges

    mesh = mf.data.load("spot_control").triangulate()
    for angle in (20.0, 40.0):
        normals = corner_normals(mesh, feature_angle=angle)
        sharp = sharp_edges(mesh, feature_angle=angle)
        offsets, corners = mesh.edge_corners
        # across a smooth manifold edge the two corners at each end share their normal
        for e in np.flatnonzero(~sharp & (np.diff(offsets) == 2))[:200]:
            c1, c2 = corners[offsets[e]:offsets[e] + 2]
            n1, n2 = mesh.corner_next[c1], mesh.corner_next[c2]
            assert np.allclose(normals[c1], normals[n2]) and np.allclose(normals[n1], normals[c2])


def test_deprecated_keyword_names_warn_and_give_the_same_normals():
    mesh = mf.data.load("spot_control")
    with pytest.warns(DeprecationWarning, match="'weighting' is deprecated.*'weights'"):
        old = vertex_normals(mesh, weighting="max")
    assert np.array_equal(old, vertex_normals(mesh, weights="max"))
    with pytest.warns(DeprecationWarning, match="'crease_angle' is deprecated.*'feature_angle'"):
        old = corner_normals(mesh, crease_angle=25)
    assert np.array_equal(old, corner_normals(mesh, feature_angle=25))
    with pytest.warns(DeprecationWarning, match="'weighting' is deprecated.*'weights'"):
        old = corner_normals(mesh, weighting="area")
    assert np.array_equal(old, corner_normals(mesh, weights="area"))
    with pytest.warns(DeprecationWarning, match="WEIGHTINGS is deprecated"):
        from meshforge.geometry.normals import WEIGHTINGS
    assert WEIGHTINGS == WEIGHTS


def test_angle_weights_match_a_numpy_arccos_oracle_on_an_irregular_mesh():
    rng = np.random.default_rng(7)
    sphere = mf.shapes.icosphere(3)
    mesh = sphere.copy_with(vertices=sphere.vertices * rng.uniform(0.6, 1.4, (sphere.n_vertices, 1)))
    p = mesh.vertices[mesh.triangles]  # (F, 3 corners, 3)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    expected = np.zeros_like(mesh.vertices)
    for k in range(3):
        a, b = p[:, (k + 1) % 3] - p[:, k], p[:, (k + 2) % 3] - p[:, k]
        cos = np.einsum("fd,fd->f", a, b) / (np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1))
        np.add.at(expected, mesh.triangles[:, k], np.arccos(np.clip(cos, -1, 1))[:, None] * n)
    expected /= np.linalg.norm(expected, axis=1, keepdims=True)
    assert np.abs(vertex_normals(mesh, weights="angle") - expected).max() < 1e-12
