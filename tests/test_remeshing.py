"""Isotropic and adaptive remeshing (Botsch & Kobbelt 2004; Dunyach et al. 2013) against oracles.

Oracles: the analytic sphere (bands of Botsch & Kobbelt's quality measures: Frey–Borouchaki Q,
angles, valence, edge-length band [4/5 L, 4/3 L]); the input surface itself (Hausdorff distance,
face orientation at the projection); topology invariants (manifold, Euler characteristic,
boundary loops, orientation) under hypothesis; feature lines and corners of a CAD part; the
chord-error formula of the adaptive sizing field on a sphere.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import shared_mesh
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import shapes
from meshforge.errors import ParameterError
from meshforge.geometry.features import dihedral_angles, feature_corners, sharp_edges
from meshforge.geometry.distance import surface_distance
from meshforge.geometry.quality import mesh_quality, triangle_angles
from meshforge.geometry.spatial import BVH
from meshforge.remeshing import adaptive, isotropic


# ---------------------------------------------------------------------- helpers
def uv_sphere(n_around: int = 40, n_along: int = 20) -> mf.Mesh:
    """Unit UV sphere: poles plus (n_along − 1) rings of n_around vertices (thin triangles at the poles)."""
    theta = np.pi * np.arange(1, n_along) / n_along
    phi = 2 * np.pi * np.arange(n_around) / n_around
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.column_stack([np.sin(t).ravel() * np.cos(p).ravel(), np.sin(t).ravel() * np.sin(p).ravel(),
                            np.cos(t).ravel()])
    vertices = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    south = len(vertices) - 1
    faces = []
    j = np.arange(n_around)
    k = (j + 1) % n_around
    faces.append(np.column_stack([np.zeros(n_around, int), 1 + j, 1 + k]))
    for r in range(n_along - 2):
        a, b = 1 + r * n_around + j, 1 + r * n_around + k
        c, d = a + n_around, b + n_around
        faces += [np.column_stack([a, c, d]), np.column_stack([a, d, b])]
    last = 1 + (n_along - 2) * n_around
    faces.append(np.column_stack([np.full(n_around, south), last + k, last + j]))
    return mf.Mesh(vertices, np.vstack(faces))


def topology(mesh: mf.Mesh):
    he = mesh.halfedges  # raises for non-manifold or inconsistently oriented faces
    return mesh.n_vertices - he.n_edges + mesh.n_faces, he.n_boundary_loops


def faces_keep_side(out: mf.Mesh, source: mf.Mesh) -> float:
    """Smallest cosine between each output face normal and the input face normal at its centroid's projection."""
    centroids = out.vertices[out.triangles].mean(axis=1)
    _, face, _, _ = BVH.of(source).closest_point(centroids)
    return float(np.einsum("ij,ij->i", out.face_normals, source.face_normals[face]).min())


# ---------------------------------------------------------------------- the sphere bands
def test_isotropic_uv_sphere_reaches_botsch_kobbelt_quality_bands():
    sphere = uv_sphere()
    assert mesh_quality(sphere).angle_min < 10  # thin pole triangles to start from
    out, result = isotropic(sphere, edge_length=0.1, iterations=10)
    q = mesh_quality(out, target_edge_length=0.1)
    assert q.q_mean >= 0.90
    assert q.angle_min >= 25.0
    assert q.share_min_angle_below_30 <= 0.01
    assert q.share_edges_in_band >= 0.85
    assert out.edge_lengths.max() <= 1.6 * 0.1
    assert q.valence_histogram.get(6, 0) / q.vertices >= 0.75
    assert topology(out) == (2, 0)
    # Projection onto the input's triangles: within its chord error of the unit sphere.
    assert np.abs(np.linalg.norm(out.vertices, axis=1) - 1).max() <= 0.007
    assert result.method == "isotropic" and result.target_edge_length == 0.1


def test_default_target_is_the_mean_input_edge_length():
    sphere = shapes.icosphere(3)
    _, result = isotropic(sphere, iterations=1)
    assert result.target_edge_length == pytest.approx(sphere.edge_lengths.mean())
    _, result = isotropic(sphere, relative_length=2.0, iterations=1)
    assert result.target_edge_length == pytest.approx(2 * sphere.edge_lengths.mean())
    _, result = isotropic(sphere, diagonal_fraction=0.05, iterations=1)
    assert result.target_edge_length == pytest.approx(0.05 * sphere.bbox_diagonal)


def test_refining_and_coarsening_reach_the_face_count_of_an_equilateral_tiling():
    # An equilateral tiling of area A with side L has A / (√3/4 L²) faces.
    sphere = shapes.icosphere(3)
    for length in (0.08, 0.3):
        out, _ = isotropic(sphere, edge_length=length)
        expected = sphere.area / (math.sqrt(3) / 4 * length ** 2)
        assert 0.75 * expected <= out.n_faces <= 1.25 * expected


# ---------------------------------------------------------------------- real meshes
def test_bunny_quality_and_distance_bands():
    bunny = mf.load(shared_mesh("bunny.obj"))
    length = bunny.edge_lengths.mean()
    out, _ = isotropic(bunny, features=False)
    q = mesh_quality(out, target_edge_length=length)
    assert q.q_mean >= 0.95
    assert q.angle_min >= 35.0
    assert q.share_edges_in_band >= 0.95
    distance = surface_distance(bunny, out, samples=20 * bunny.n_faces).symmetric
    assert distance.hausdorff_relative <= 0.015
    assert distance.mean_relative <= 0.0005
    assert topology(out) == topology(bunny)


def _feature_checks(source: mf.Mesh, out: mf.Mesh, feature_angle: float = 45.0):
    """Input feature edges lie on output feature edges; input corners are output vertices."""
    diagonal = source.bbox_diagonal
    sharp_in = sharp_edges(source, feature_angle=feature_angle)
    sharp_out = sharp_edges(out, feature_angle=feature_angle)
    # Points along every input feature edge are within 1e-3 of the diagonal of an output feature edge.
    segments = source.vertices[source.edges[sharp_in]]
    t = np.linspace(0, 1, 5)[:, None, None]
    samples = ((1 - t) * segments[None, :, 0] + t * segments[None, :, 1]).reshape(-1, 3)
    ends = out.edges[sharp_out]
    curves = BVH(mf.Mesh(out.vertices, np.column_stack([ends[:, 0], ends[:, 1], ends[:, 1]]),
                         allow_degenerate_faces=True))
    distance, _, _, _ = curves.closest_point(samples)
    assert distance.max() <= 1e-3 * diagonal
    corners = source.vertices[feature_corners(source, sharp_in)]
    if len(corners) == 0:
        return corners
    nearest, _, _, _ = BVH(mf.Mesh(out.vertices, np.column_stack([np.arange(out.n_vertices)] * 3),
                                   allow_degenerate_faces=True)).closest_point(corners)
    assert nearest.max() == 0.0
    return corners


def test_chamfer_cube_keeps_every_feature_line_and_corner():
    cube = mf.data.load("chamfer_cube")
    out, result = isotropic(cube, relative_length=0.7)
    assert result.feature_edges > 0
    _feature_checks(cube, out)
    assert topology(out) == topology(cube)


def _kinks(mesh: mf.Mesh, sharp: np.ndarray, feature_angle: float = 45.0) -> np.ndarray:
    """Vertices on exactly two sharp edges where the line turns by more than ``feature_angle``."""
    ends = mesh.edges[sharp]
    count = np.bincount(ends.ravel(), minlength=mesh.n_vertices)
    kinks = []
    for v in np.flatnonzero(count == 2):
        beside = ends[(ends == v).any(axis=1)]
        a, b = beside[beside != v]
        incoming = mesh.vertices[v] - mesh.vertices[a]
        outgoing = mesh.vertices[b] - mesh.vertices[v]
        cosine = incoming @ outgoing / (np.linalg.norm(incoming) * np.linalg.norm(outgoing))
        if math.degrees(math.acos(min(1.0, max(-1.0, cosine)))) > feature_angle:
            kinks.append(v)
    return np.array(kinks, dtype=np.int64)


def test_fandisk_keeps_features_and_corners_with_good_angles_away_from_corners():
    fandisk = mf.load(shared_mesh("fandisk.off"))
    out, _ = isotropic(fandisk)
    corners = _feature_checks(fandisk, out)
    assert len(corners) > 0
    # A crease that turns by more than the feature angle is a corner too, pinned in place like
    # the others (one of fandisk's turns by 160.6°: the triangles in the 19.4° wedge between its
    # two creases are thin whatever the remeshing does).
    kinks = fandisk.vertices[_kinks(fandisk, sharp_edges(fandisk, feature_angle=45.0))]
    assert len(kinks) > 0
    points = BVH(mf.Mesh(out.vertices, np.column_stack([np.arange(out.n_vertices)] * 3),
                         allow_degenerate_faces=True))
    assert points.closest_point(kinks)[0].max() == 0.0
    # Smallest angle of the triangles not touching a corner: the papers' 30°.
    at_corner = np.zeros(out.n_vertices, bool)
    at_corner[points.closest_point(np.vstack([corners, kinks]))[1]] = True
    away = ~at_corner[out.triangles].any(axis=1)
    angles = triangle_angles(out, degrees=True).min(axis=1)
    assert angles[away].min() >= 30.0
    assert topology(out) == topology(fandisk)


# ---------------------------------------------------------------------- invariants (hypothesis)
def _jittered(mesh: mf.Mesh, seed: int, amount: float) -> mf.Mesh:
    rng = np.random.default_rng(seed)
    step = amount * mesh.edge_lengths.mean()
    return mf.Mesh(mesh.vertices + rng.uniform(-step, step, mesh.vertices.shape), mesh.triangles)


def _open(mesh: mf.Mesh, seed: int) -> mf.Mesh:
    """Cut one or two patches of faces out (boundary loops appear)."""
    rng = np.random.default_rng(seed)
    centres = mesh.vertices[rng.choice(mesh.n_vertices, size=int(rng.integers(1, 3)), replace=False)]
    centroids = mesh.vertices[mesh.triangles].mean(axis=1)
    keep = np.ones(mesh.n_faces, bool)
    for c in centres:
        keep &= np.linalg.norm(centroids - c, axis=1) > 0.3
    faces = mesh.triangles[keep]
    used = np.unique(faces)
    remap = np.full(mesh.n_vertices, -1)
    remap[used] = np.arange(len(used))
    return mf.Mesh(mesh.vertices[used], remap[faces])


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(shape=st.sampled_from(["icosphere", "torus", "cylinder", "grid"]), seed=st.integers(0, 10_000),
       jitter=st.floats(0.0, 0.3), factor=st.floats(0.5, 2.0), cut=st.booleans(),
       keep_boundary=st.booleans())
# Found by this test: a kept boundary edge longer than 8/3 L made the split pass cut the spokes
# beside it without end (slivers, then folded collapses); and flips next to a hole folded a face
# across the tube of the torus.
@example(shape="icosphere", seed=0, jitter=0.0, factor=0.5, cut=True, keep_boundary=True)
@example(shape="torus", seed=39, jitter=0.0, factor=1.0, cut=True, keep_boundary=False)
@example(shape="torus", seed=39, jitter=0.0, factor=1.0, cut=True, keep_boundary=True)
def test_remeshing_keeps_manifold_topology_orientation_and_side(shape, seed, jitter, factor, cut, keep_boundary):
    base = {"icosphere": lambda: shapes.icosphere(2), "torus": lambda: shapes.torus(n_major=24, n_minor=10),
            "cylinder": lambda: shapes.cylinder(n_around=16, n_along=6), "grid": lambda: shapes.grid(8, 8)}[shape]()
    mesh = _jittered(base, seed, jitter)
    if cut and shape in ("icosphere", "torus"):
        mesh = _open(mesh, seed)
        # Two cut patches can meet at one vertex (two fans of faces): not a manifold input.
        assume(not mf.analyze(mesh).nonmanifold_vertices)
    # The side of a face is judged against the input's normal at its projection: ambiguous
    # across a fold of the input, so the input stays smooth (no dihedral angle of 60° or more).
    assume(np.nanmax(dihedral_angles(mesh)) < 60.0)
    # A target length above the surface's smallest radius of curvature cannot follow it (the
    # torus tube has r = 0.35 and a mean edge of 0.27 here): found by this test, a face turned
    # inside out at L = 2 mean edges, and one at ~98° next to a hole with keep_boundary at 1.56.
    assume(shape != "torus" or factor <= 1.2)
    before = topology(mesh)
    out, _ = isotropic(mesh, relative_length=factor, iterations=5, keep_boundary=keep_boundary)
    assert np.isfinite(out.vertices).all()
    assert topology(out) == before  # manifold, oriented, same Euler characteristic and boundary loops
    assert out.n_faces > 0
    assert faces_keep_side(out, mesh) > 0.0


# ---------------------------------------------------------------------- boundaries, messy input, attributes
def test_kept_long_boundary_edges_do_not_make_slivers_without_end():
    # Boundary edges of twice L cannot be split with keep_boundary: the spokes beside them stay
    # long, and splitting those again and again drove the apexes onto the boundary.
    mesh = _open(shapes.icosphere(2), 0)
    length = 0.5 * mesh.edge_lengths.mean()
    out, _ = isotropic(mesh, relative_length=0.5, iterations=1, keep_boundary=True)
    equilateral_tiling = mesh.area / (math.sqrt(3) / 4 * length**2)
    assert out.n_faces < 2.0 * equilateral_tiling
    assert mesh_quality(out).angle_min > 5.0
    assert topology(out) == topology(mesh)


def test_keep_boundary_keeps_boundary_vertices_exactly():
    grid = shapes.grid(12, 12)
    he = grid.halfedges
    boundary = grid.vertices[np.unique(grid.edges[he.is_boundary_edge])]
    out, _ = isotropic(grid, relative_length=0.6, keep_boundary=True)
    out_boundary = out.vertices[np.unique(out.edges[out.halfedges.is_boundary_edge])]
    assert sorted(map(tuple, out_boundary)) == sorted(map(tuple, boundary))


def test_boundary_vertices_slide_along_the_input_boundary():
    grid = shapes.grid(12, 12)
    out, _ = isotropic(grid, relative_length=1.7)
    ends = out.edges[out.halfedges.is_boundary_edge]
    on = out.vertices[np.unique(ends)]
    # The unit square's border: x or y at 0 or 1; its four corners are kept.
    assert np.all(np.isclose(on[:, :2], 0, atol=1e-12).any(axis=1) | np.isclose(on[:, :2], 1, atol=1e-12).any(axis=1))
    for corner in ((0, 0), (1, 0), (0, 1), (1, 1)):
        assert np.any(np.all(np.isclose(out.vertices[:, :2], corner), axis=1))


@pytest.mark.parametrize("name", ["joined_tetrahedra", "multibody", "hole_capsule", "spot_control"])
def test_bundled_meshes_remesh_to_a_manifold_without_nan(name):
    mesh = mf.data.load(name)
    out, result = isotropic(mesh, iterations=3)
    assert np.isfinite(out.vertices).all() and out.n_faces > 0
    out.halfedges  # manifold and oriented
    if name == "joined_tetrahedra":
        assert result.nonmanifold_vertices_added > 0


def test_zero_area_faces_and_unreferenced_vertices_give_no_nan():
    # Face (a, b, c) becomes (a, m, c), (m, b, c) and the flat (a, b, m), m the midpoint of a-b;
    # a stray vertex far away is referenced by no face.
    sphere = shapes.icosphere(2)
    a, b, c = sphere.triangles[0]
    m = sphere.n_vertices
    vertices = np.vstack([sphere.vertices, 0.5 * (sphere.vertices[a] + sphere.vertices[b]), [5.0, 5.0, 5.0]])
    faces = np.vstack([sphere.triangles[1:], [[a, m, c], [m, b, c], [a, b, m]]])
    mesh = mf.Mesh(vertices, faces)
    assert mesh.face_areas.min() == 0.0
    out, _ = isotropic(mesh, iterations=3)
    assert np.isfinite(out.vertices).all()
    assert topology(out) == (2, 0)


def test_float_vertex_attributes_are_interpolated_from_the_input():
    sphere = shapes.icosphere(3)
    colour = 0.5 + 0.5 * sphere.vertices  # linear in position: exact at the input's vertices
    mesh = sphere.copy_with(vertex_attributes={"color": colour})
    out, _ = isotropic(mesh, relative_length=1.5)
    # Interpolated on the input's flat triangles, so within the chord error of the linear field.
    assert np.abs(out.vertex_attributes["color"] - (0.5 + 0.5 * out.vertices)).max() < 0.02


def test_zero_iterations_returns_the_input_mesh():
    sphere = shapes.icosphere(2)
    out, result = isotropic(sphere, iterations=0)
    assert out.n_faces == sphere.n_faces and np.allclose(out.vertices, sphere.vertices)
    assert result.splits == result.collapses == result.flips == 0


def test_input_is_not_changed():
    sphere = shapes.icosphere(2)
    before = sphere.vertices.copy()
    isotropic(sphere, relative_length=0.5)
    assert np.array_equal(sphere.vertices, before)


@pytest.mark.parametrize("kwargs, name", [
    (dict(edge_length=0), "edge_length"), (dict(edge_length=-1), "edge_length"),
    (dict(edge_length=float("nan")), "edge_length"), (dict(relative_length=0), "relative_length"),
    (dict(edge_length=1, relative_length=1), "edge_length"), (dict(iterations=-1), "iterations"),
    (dict(iterations=1.5), "iterations"), (dict(feature_angle=float("nan")), "feature_angle"),
    (dict(edge_length=1e-9), "edge length"),
])
def test_bad_parameters_raise_parameter_error_naming_them(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        isotropic(shapes.icosphere(1), **kwargs)


# ---------------------------------------------------------------------- adaptive
def test_adaptive_sizing_on_a_sphere_follows_the_chord_error_formula():
    # κ = 1/r on a sphere of radius r, so L = √(6ε r − 3ε²) everywhere.
    sphere = shapes.icosphere(4)
    error = 0.002
    expected = math.sqrt(6 * error - 3 * error ** 2)
    out, result = adaptive(sphere, approximation_error=error, min_length=0.01, max_length=1.0)
    assert result.method == "adaptive"
    assert out.edge_lengths.mean() == pytest.approx(expected, rel=0.15)
    assert topology(out) == (2, 0)


def test_adaptive_uses_shorter_edges_where_the_curvature_is_higher():
    # Oblate spheroid, semi-axes (1, 1, 0.4): curvature a/c² = 6.25 at the equator, c/a² = 0.4 at the poles.
    sphere = shapes.icosphere(4)
    spheroid = mf.Mesh(sphere.vertices * [1.0, 1.0, 0.4], sphere.triangles)
    out, _ = adaptive(spheroid, approximation_error=0.002)
    height = np.abs(out.vertices[out.edges].mean(axis=1)[:, 2])
    lengths = out.edge_lengths
    assert lengths[height < 0.1].mean() < 0.7 * lengths[height > 0.35].mean()
    assert topology(out) == (2, 0)


# ---------------------------------------------------------------------- attributes
def _cube_chart(points: np.ndarray, normals: np.ndarray) -> np.ndarray:
    """UVs of a cube's six charts: the two coordinates across each face's axis, each chart
    shifted by its own offset (seams along all twelve edges)."""
    axis = np.abs(normals).argmax(axis=1)
    side = (normals[np.arange(len(normals)), axis] > 0).astype(float)
    others = np.stack([(axis + 1) % 3, (axis + 2) % 3], axis=1)
    uv = np.take_along_axis(points, np.repeat(others[:, None, :], 3, axis=1), axis=2)  # (F, 3, 2)
    return uv + (3.0 * axis + side)[:, None, None] * np.array([1.0, 0.0])


def test_corner_uvs_keep_their_seams_and_follow_each_chart():
    cube = mf.shapes.cube().triangulate()
    corners = cube.vertices[cube.triangles]
    uv = _cube_chart(corners, cube.face_normals).reshape(-1, 2)
    out, _ = isotropic(cube.copy_with(corner_attributes={"uv": uv}), edge_length=0.3)
    assert out.n_faces > 10 * cube.n_faces
    expected = _cube_chart(out.vertices[out.triangles], out.face_normals).reshape(-1, 2)
    np.testing.assert_allclose(out.corner_attributes["uv"], expected, atol=1e-9)


def test_graded_sizing_is_the_largest_field_below_the_input_with_bounded_growth():
    from meshforge.remeshing._sizing import graded

    sphere = mf.shapes.icosphere(3)
    sizing = np.random.default_rng(0).uniform(0.01, 1.0, sphere.n_vertices)
    out = graded(sphere, sizing, gradation=0.5)
    u, w = sphere.edges[:, 0], sphere.edges[:, 1]
    slack = 0.5 * sphere.edge_lengths
    assert np.all(out <= sizing)
    assert np.all(out[u] <= out[w] + slack + 1e-12) and np.all(out[w] <= out[u] + slack + 1e-12)
    # The largest such field: every vertex is held down by its own value or by a neighbour's bound.
    bound = sizing.copy()
    np.minimum.at(bound, u, out[w] + slack)
    np.minimum.at(bound, w, out[u] + slack)
    np.testing.assert_allclose(out, bound, rtol=0, atol=1e-12)


def test_adaptive_sizing_on_a_feature_line_follows_the_chord_error_of_the_line():
    from meshforge.remeshing._sizing import curvature_sizing

    n, error = 64, 1e-3
    tube = mf.shapes.cylinder(1.0, 2.0, n_around=n, n_along=16)
    boundary = np.asarray(tube.halfedges.is_boundary_edge, bool)
    sizing = curvature_sizing(tube, boundary, error, 1e-3, 10.0)
    rim = np.unique(tube.edges[boundary])
    # A regular n-gon of circumradius 1: turning 2π/n over sides 2 sin(π/n); chord bound √(8ε/κ − 4ε²).
    kappa = (2 * np.pi / n) / (2 * np.sin(np.pi / n))
    np.testing.assert_allclose(sizing[rim], np.sqrt(8 * error / kappa - 4 * error ** 2), rtol=1e-9)
