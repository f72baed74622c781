"""Vertex decimation (Schroeder et al. 1992): exact planes, the sphere, features, boundaries, targets, errors."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_mesh
from test_decimation import bumpy_sphere, cube_grid

import meshforge as mf
from meshforge import shapes
from meshforge.decimation import _vertex_removal
from meshforge.decimation._vertex_removal import vertex_decimation
from meshforge.errors import NonManifoldError, NotTriangleMeshError
from meshforge.geometry.distance import surface_distance


def boundary_vertices(mesh: mf.Mesh) -> set:
    """Positions of the vertices on boundary edges."""
    he = mesh.halfedges
    faces = he.he_face.reshape(-1, 2)
    edges = mesh.edges[(faces < 0).any(axis=1)]
    return {tuple(p) for p in mesh.vertices[np.unique(edges)]}


def is_subset_of_input(mesh: mf.Mesh, source: mf.Mesh) -> bool:
    """Every vertex of ``mesh`` is a vertex of ``source`` (vertex removal never moves a vertex)."""
    original = {tuple(p) for p in source.vertices}
    return all(tuple(p) in original for p in mesh.vertices)


def tilted_grid(n: int = 12) -> mf.Mesh:
    """An n × n grid rotated off the coordinate planes (errors are rounding, not exact zeros)."""
    grid = shapes.grid(n, n)
    angle_a, angle_b = 0.7, 0.4
    rz = np.array([[np.cos(angle_a), -np.sin(angle_a), 0], [np.sin(angle_a), np.cos(angle_a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(angle_b), -np.sin(angle_b)], [0, np.sin(angle_b), np.cos(angle_b)]])
    return grid.copy_with(vertices=grid.vertices @ (rx @ rz).T + [0.3, -0.2, 0.5])


# ---------------------------------------------------------------------- planes: exact oracles
def test_every_interior_vertex_of_a_planar_grid_has_error_zero():
    grid = shapes.grid(10, 10)
    out, result = vertex_decimation(grid, max_error=0.0, keep_boundary=True)
    # Every interior vertex went at error 0, and nothing else could: 40 boundary vertices → 38 triangles.
    assert result.collapses == 81 and result.max_error == 0.0
    assert out.n_vertices == 40 and out.n_faces == 38


def test_planar_grid_decimated_to_the_minimum_stays_planar_with_its_boundary_and_area():
    grid = tilted_grid(12)
    normal = grid.face_normals[0]
    out, result = vertex_decimation(grid, target_faces=0, keep_boundary=True)
    assert not result.reached and result.stop_reason == "no valid removal left"
    assert result.vertices_after == 48 and out.n_faces == 46  # a triangulated 48-gon, no interior vertex
    assert np.abs((out.vertices - grid.vertices[0]) @ normal).max() < 1e-12
    assert boundary_vertices(out) == boundary_vertices(grid)
    assert out.area == pytest.approx(grid.area, rel=1e-12)
    assert np.einsum("ij,j->i", out.face_normals, normal).min() > 1.0 - 1e-9  # no face flipped
    report = mf.analyze(out)
    assert report.manifold and report.boundary_loops == 1 and report.euler == 1


def test_planar_grid_without_locks_ends_at_its_four_corners():
    grid = tilted_grid(8)
    out, result = vertex_decimation(grid, target_faces=2, max_error=1e-12)
    assert result.reached and out.n_faces == 2 and out.n_vertices == 4
    assert out.area == pytest.approx(grid.area, rel=1e-12)
    assert surface_distance(grid, out).symmetric.hausdorff < 1e-12


# ---------------------------------------------------------------------- the sphere
def test_icosphere_to_10_percent_keeps_a_closed_outward_manifold_near_the_sphere():
    sphere = shapes.icosphere(4)
    out, result = vertex_decimation(sphere, ratio=0.1)
    assert result.reached and out.n_faces == 512 and result.collapses == sphere.n_vertices - out.n_vertices
    report = mf.analyze(out)
    assert report.manifold and report.closed and report.oriented and report.euler == 2
    centroids = out.vertices[out.triangles].mean(axis=1)
    assert np.einsum("ij,ij->i", out.face_normals, centroids).min() > 0.0  # every face points outward
    assert is_subset_of_input(out, sphere)
    to_sphere = surface_distance(out, lambda p: np.abs(np.linalg.norm(p, axis=1) - 1.0), symmetric=False)
    assert to_sphere.a_to_b.hausdorff < 0.03  # measured 0.024: the sagitta of the coarse triangles
    assert 0.96 < out.volume / (4.0 / 3.0 * np.pi) < 1.0  # measured 0.973; chords only cut inside
    assert surface_distance(sphere, out).symmetric.hausdorff_relative < 0.015


def test_a_closed_genus_0_surface_ends_as_a_tetrahedron_and_says_why():
    out, result = vertex_decimation(shapes.icosphere(2), target_faces=0)
    assert not result.reached and result.stop_reason == "no valid removal left"
    assert out.n_faces == 4 and out.n_vertices == 4 and mf.analyze(out).manifold


# ---------------------------------------------------------------------- features and boundaries
def test_feature_lines_reduce_a_cube_to_its_12_triangles():
    cube = cube_grid(4)
    out, result = vertex_decimation(cube, target_faces=12, feature_angle=30.0)
    assert result.reached and out.n_faces == 12 and out.n_vertices == 8
    assert np.abs(np.abs(out.vertices) - 1.0).max() < 1e-12  # only the corners are left
    assert surface_distance(cube, out).symmetric.hausdorff_relative < 1e-12
    assert mf.analyze(out).closed


def test_keep_boundary_keeps_the_boundary_vertices_exactly():
    grid = shapes.grid(12, 12)
    v = grid.vertices.copy()
    v[:, 2] = 0.1 * np.sin(4 * v[:, 0]) * np.cos(3 * v[:, 1])
    grid = grid.copy_with(vertices=v)
    out, result = vertex_decimation(grid, ratio=0.3, keep_boundary=True)
    assert result.reached
    assert boundary_vertices(out) == boundary_vertices(grid)
    report = mf.analyze(out)
    assert report.manifold and report.boundary_loops == 1


def test_boundary_vertices_are_removed_by_their_distance_to_the_boundary_line():
    grid = shapes.grid(10, 10)
    out, result = vertex_decimation(grid, target_faces=2)
    assert result.reached and out.n_faces <= 2 and mf.analyze(out).manifold


@pytest.mark.parametrize("name", ["bunny.obj", "plane_holes.obj"])
def test_shared_meshes_to_10_percent_stay_manifold_with_their_boundaries(name):
    mesh = mf.load(shared_mesh(name))
    before = mf.analyze(mesh)
    out, result = vertex_decimation(mesh, ratio=0.1, keep_boundary=True)
    after = mf.analyze(out)
    assert after.manifold and before.manifold
    assert after.boundary_loops == before.boundary_loops
    assert boundary_vertices(out) == boundary_vertices(mesh)
    assert result.reached or result.stop_reason == "no valid removal left"
    assert out.n_faces <= max(round(0.1 * mesh.n_faces), 2 * len(boundary_vertices(mesh)))


# ---------------------------------------------------------------------- stops and options
def test_max_error_stops_before_exceeding_the_bound_and_says_so():
    mesh = bumpy_sphere(3)
    out, result = vertex_decimation(mesh, max_error=1e-2)
    assert result.reached and result.stop_reason == "max_error reached" and result.max_error <= 1e-2
    assert out.n_faces < mesh.n_faces
    again, limited = vertex_decimation(mesh, target_faces=10, max_error=1e-2)
    assert not limited.reached and limited.stop_reason == "max_error reached"
    assert again.n_faces == out.n_faces


def test_a_small_max_normal_angle_refuses_more_triangulations():
    mesh = bumpy_sphere(3)
    _, loose = vertex_decimation(mesh, ratio=0.2)
    strict, tight = vertex_decimation(mesh, ratio=0.2, max_normal_angle=10.0)
    assert tight.refused_normal_flip > loose.refused_normal_flip
    assert mf.analyze(strict).manifold


def test_result_fields_input_not_mutated_and_vertices_never_move():
    mesh = bumpy_sphere(3)
    before = mesh.vertices.copy()
    out, result = vertex_decimation(mesh, ratio=0.25)
    assert np.array_equal(mesh.vertices, before)
    assert result.cost == "vertex-removal" and result.faces_before == mesh.n_faces
    assert result.faces_after == out.n_faces and result.vertices_after == out.n_vertices
    assert result.collapses == mesh.n_vertices - out.n_vertices
    assert result.candidates_popped >= result.collapses and result.seconds > 0
    assert is_subset_of_input(out, mesh)


def test_progress_is_reported_and_the_result_is_the_same():
    mesh = bumpy_sphere(3)
    seen = []
    out, result = vertex_decimation(mesh, ratio=0.25, progress=seen.append)
    plain, _ = vertex_decimation(mesh, ratio=0.25)
    assert result.reached and len(seen) > 5 and seen == sorted(seen, reverse=True)
    assert np.array_equal(out.vertices, plain.vertices) and np.array_equal(out.faces, plain.faces)


def test_running_out_of_room_grows_the_state_and_gives_the_same_result(monkeypatch):
    mesh = bumpy_sphere(3)
    plain, _ = vertex_decimation(mesh, ratio=0.1)
    monkeypatch.setattr(_vertex_removal, "_ROOM", 0.0)
    grown, result = vertex_decimation(mesh, ratio=0.1)
    assert result.reached
    assert np.array_equal(grown.vertices, plain.vertices) and np.array_equal(grown.faces, plain.faces)


def test_errors():
    with pytest.raises(NotTriangleMeshError):
        vertex_decimation(shapes.cube(), ratio=0.5)
    with pytest.raises(ValueError):
        vertex_decimation(shapes.icosphere(1))
    with pytest.raises(ValueError):
        vertex_decimation(shapes.icosphere(1), ratio=0.5, target_faces=10)
    with pytest.raises(ValueError):
        vertex_decimation(shapes.icosphere(1), ratio=0.0)
    with pytest.raises(ValueError):
        vertex_decimation(shapes.icosphere(1), ratio=0.5, max_normal_angle=0.0)
    with pytest.raises(ValueError):
        vertex_decimation(shapes.icosphere(1), max_error=-1.0)
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    with pytest.raises(NonManifoldError, match="repair"):
        vertex_decimation(mf.Mesh(v, [[0, 1, 2], [1, 0, 3], [0, 1, 4]]), ratio=0.5)


def test_precompile_tour_runs():
    _vertex_removal.precompile_tour()
