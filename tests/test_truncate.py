"""Truncation: the Archimedean truncated solids, their face counts and regular faces, and invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import filters, shapes
from meshforge.errors import ParameterError


def _octahedron():
    v = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    f = [[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]]
    return mf.Mesh(v, f)


def check_closed_oriented(mesh, chi=2):
    """The mesh is a closed, consistently oriented manifold with Euler characteristic ``chi`` and outward faces."""
    he = mesh.halfedges  # raises on non-manifold or inconsistently oriented faces
    assert he.is_closed
    assert he.euler_characteristic == chi
    assert mesh.volume > 0


def test_truncated_cube_has_8_triangles_and_6_regular_octagons():
    cube = shapes.cube()
    out = filters.truncate(cube, fraction=1 / (2 + math.sqrt(2)))
    assert out.n_faces == 14 and out.n_vertices == 24
    assert sorted(np.bincount(out.face_degrees, minlength=9)[[3, 8]]) == [6, 8]
    assert np.sum(out.face_degrees == 3) == 8 and np.sum(out.face_degrees == 8) == 6
    # regular: every edge has the same length, a √2 / (2 + √2) for the cube's edge a = 2
    np.testing.assert_allclose(out.edge_lengths, 2 * math.sqrt(2) / (2 + math.sqrt(2)), rtol=1e-12)
    check_closed_oriented(out)
    # the truncated cube of edge s has volume (21 + 14√2)/3 s³
    s = out.edge_lengths[0]
    assert out.volume == pytest.approx((21 + 14 * math.sqrt(2)) / 3 * s**3, rel=1e-12)


def test_truncated_tetrahedron_has_4_triangles_and_4_regular_hexagons():
    out = filters.truncate(shapes.tetrahedron())  # the default 1/3 is the Archimedean one
    assert out.n_faces == 8 and out.n_vertices == 12
    assert np.sum(out.face_degrees == 3) == 4 and np.sum(out.face_degrees == 6) == 4
    np.testing.assert_allclose(out.edge_lengths, out.edge_lengths[0], rtol=1e-12)
    check_closed_oriented(out)
    # volume 23√2/12 s³
    assert out.volume == pytest.approx(23 * math.sqrt(2) / 12 * out.edge_lengths[0] ** 3, rel=1e-12)


@pytest.mark.parametrize("solid, degrees", [
    (shapes.icosahedron, {5: 12, 6: 20}),  # truncated icosahedron (the football)
    (_octahedron, {4: 6, 6: 8}),           # truncated octahedron
])
def test_truncation_at_one_third_of_triangle_faced_solids_is_archimedean(solid, degrees):
    out = filters.truncate(solid())
    assert {int(d): int(c) for d, c in enumerate(np.bincount(out.face_degrees)) if c} == degrees
    np.testing.assert_allclose(out.edge_lengths, out.edge_lengths[0], rtol=1e-12)
    check_closed_oriented(out)


def test_rectification_at_one_half_gives_the_cuboctahedron():
    out = filters.truncate(shapes.cube(), fraction=0.5)
    assert out.n_vertices == 12 and out.n_faces == 14
    assert np.sum(out.face_degrees == 3) == 8 and np.sum(out.face_degrees == 4) == 6
    np.testing.assert_allclose(out.edge_lengths, math.sqrt(2), rtol=1e-12)
    check_closed_oriented(out)


def test_the_cut_faces_lie_in_the_planes_of_the_cut():
    cube = shapes.cube()
    out = filters.truncate(cube, fraction=0.25)
    tri = np.flatnonzero(out.face_degrees == 3)
    for f in tri:
        p = out.vertices[out.face(f)]
        corner = np.sign(p.mean(axis=0))  # the cube vertex that was cut
        np.testing.assert_allclose(np.linalg.norm(p - corner, axis=1), 0.5, rtol=1e-12)  # 0.25 of edge 2
        # in the plane x·c = 3 − 0.5 (|c| = √3: each point lies 0.5 back along one axis)
        np.testing.assert_allclose(p @ corner, 2.5, rtol=1e-12)


@given(fraction=st.floats(0.01, 0.5), subdivisions=st.integers(0, 2))
@settings(max_examples=25, deadline=None)
def test_truncation_keeps_the_euler_characteristic_closedness_and_orientation(fraction, subdivisions):
    mesh = shapes.icosphere(subdivisions)
    out = filters.truncate(mesh, fraction=fraction)
    check_closed_oriented(out, chi=mesh.halfedges.euler_characteristic)
    E = len(mesh.edges)
    if fraction < 0.5:
        assert (out.n_vertices, len(out.edges), out.n_faces) == (2 * E, 3 * E, mesh.n_faces + mesh.n_vertices)
    assert out.volume < mesh.volume


def test_truncation_of_a_torus_keeps_genus_one():
    out = filters.truncate(shapes.torus())
    check_closed_oriented(out, chi=0)


def test_an_open_mesh_keeps_its_outline_and_boundary_count():
    grid = shapes.grid(4, 3, quads=True)
    out = filters.truncate(grid)
    he = out.halfedges
    assert he.n_boundary_loops == 1 and he.euler_characteristic == 1
    # the old boundary vertices are still there, and the outline is the old rectangle
    boundary = np.unique(np.concatenate(he.boundary_loops()))
    outline = out.vertices[boundary]
    on_rim = (np.isclose(outline[:, 0], 0) | np.isclose(outline[:, 0], 1) | np.isclose(outline[:, 1], 0)
              | np.isclose(outline[:, 1], 1))
    assert on_rim.all()
    assert out.area == pytest.approx(grid.area, rel=1e-12)


def test_vertex_attributes_are_interpolated_along_the_edges():
    cube = shapes.cube()
    mesh = cube.copy_with(vertex_attributes={"height": cube.vertices[:, 2].copy()})
    out = filters.truncate(mesh, fraction=0.3)
    np.testing.assert_allclose(out.vertex_attributes["height"], out.vertices[:, 2], atol=1e-12)


@pytest.mark.parametrize("fraction", [0, -0.1, 0.51, float("nan"), "a"])
def test_a_fraction_outside_0_to_one_half_is_refused(fraction):
    with pytest.raises(ParameterError, match="fraction"):
        filters.truncate(shapes.cube(), fraction=fraction)


@pytest.mark.parametrize("mesh", [mf.Mesh(np.zeros((0, 3))), mf.Mesh(np.random.default_rng(0).random((5, 3)))],
                         ids=["empty", "points only"])
def test_a_mesh_without_faces_truncates_and_bevels_to_an_empty_mesh(mesh):
    assert filters.truncate(mesh).n_faces == 0
    assert filters.bevel(mesh).n_faces == 0


@pytest.mark.parametrize("fraction", [0.25, 0.5])
def test_uvs_are_interpolated_inside_the_faces(fraction):
    # a planar map u = x, v = y on a flat grid: every new corner's uv is its position
    grid = shapes.grid(4, 3, quads=True)
    mesh = grid.copy_with(corner_attributes={"uv": grid.vertices[grid.face_indices][:, :2].copy()})
    out = filters.truncate(mesh, fraction=fraction)
    np.testing.assert_allclose(out.corner_attributes["uv"], out.vertices[out.face_indices][:, :2], atol=1e-15)
