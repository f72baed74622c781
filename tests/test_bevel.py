"""Bevel: the cube's rhombicuboctahedron, feature-angle selections, widths, invariants."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import filters, shapes, subdivision, warps
from meshforge.errors import ParameterError
from test_truncate import check_closed_oriented as _check_closed_oriented


def test_bevel_of_a_cube_gives_the_26_faces_of_the_rhombicuboctahedron():
    out = filters.bevel(shapes.cube(), width=0.3)
    assert out.n_faces == 26 and out.n_vertices == 24
    assert np.sum(out.face_degrees == 3) == 8 and np.sum(out.face_degrees == 4) == 18
    _check_closed_oriented(out)


def test_bevel_of_the_cube_at_width_a_over_2_plus_root_2_is_the_regular_rhombicuboctahedron():
    out = filters.bevel(shapes.cube(), width=2 / (2 + math.sqrt(2)))
    s = 2 * math.sqrt(2) / (2 + math.sqrt(2))
    np.testing.assert_allclose(out.edge_lengths, s, rtol=1e-12)
    # every vertex on the circumsphere of radius s √(5 + 2√2) / 2
    np.testing.assert_allclose(np.linalg.norm(out.vertices, axis=1), s * math.sqrt(5 + 2 * math.sqrt(2)) / 2,
                               rtol=1e-12)
    # faces are planar and the strips are squares at 45°
    assert out.volume == pytest.approx((12 + 10 * math.sqrt(2)) / 3 * s**3, rel=1e-12)


def test_bevel_keeps_each_face_in_its_plane_at_distance_width_from_its_old_edges():
    cube = shapes.cube()
    w = 0.25
    out = filters.bevel(cube, width=w)
    for f in range(6):  # the shrunk faces come first, in input order
        p = out.vertices[out.face(f)]
        n = cube.face_normals[f]
        np.testing.assert_allclose(p @ n, 1.0, atol=1e-12)
        old = cube.vertices[cube.face(f)]
        np.testing.assert_allclose(np.abs(p - n) .max(axis=1), 1 - w, atol=1e-12)
        assert old.shape == p.shape


def test_a_feature_angle_bevels_only_the_sharp_edges_and_leaves_smooth_faces_unchanged():
    mesh = subdivision.midpoint(shapes.cube(), levels=2)  # 4 x 4 quads a side: sharp edges on the cube's edges
    out = filters.bevel(mesh, width=0.1, feature_angle=45)
    _check_closed_oriented(out)
    # 96 faces + 48 strips (4 along each cube edge) + 8 corner triangles
    assert out.n_faces == 96 + 48 + 8
    # faces away from the cube's edges are the same polygons at the same places
    on_edge = np.zeros(mesh.n_vertices, bool)
    p = mesh.vertices
    on_edge[(np.isclose(np.abs(p), 1).sum(axis=1) >= 2)] = True
    untouched = ~on_edge[mesh.face_indices].reshape(-1, 4).any(axis=1)
    assert untouched.sum() == 6 * 4  # the inner 2 x 2 of each side
    for f in np.flatnonzero(untouched):
        np.testing.assert_array_equal(out.vertices[out.face(f)], mesh.vertices[mesh.face(f)])


def test_a_feature_line_that_ends_inside_the_surface_ends_in_a_triangle():
    grid = shapes.grid(6, 6, quads=True)
    v = grid.vertices.copy()
    ridge = np.isclose(v[:, 1], 0.5) & (v[:, 0] > 0.2) & (v[:, 0] < 0.8)
    v[ridge, 2] = 0.3  # a ridge of 3 sharp edges, ending at two interior vertices
    mesh = grid.copy_with(vertices=v)
    out = filters.bevel(mesh, width=0.02, feature_angle=30)
    he = out.halfedges
    assert he.n_boundary_loops == 1 and he.euler_characteristic == 1
    assert out.n_faces > mesh.n_faces
    assert np.sum(out.face_degrees == 3) >= 2  # the strips taper to a point at the ends of the ridge


def test_bevel_of_an_open_mesh_keeps_its_outline():
    grid = shapes.grid(4, 4, quads=True)
    bent = warps.bend(grid, angle=90, axis="x", toward="z")
    out = filters.bevel(bent, width=0.02)
    he = out.halfedges
    assert he.n_boundary_loops == 1 and he.euler_characteristic == 1
    loop = out.vertices[he.boundary_loops()[0]]
    assert len(loop) > len(grid.halfedges.boundary_loops()[0])  # every boundary edge split at its cut ends
    # every boundary point lies on the old outline (segments of the bent grid's boundary)
    old = bent.halfedges.boundary_loops()[0]
    a, b = bent.vertices[old], bent.vertices[np.roll(old, -1)]
    d = b - a
    t = np.clip(np.einsum("psi,si->ps", loop[:, None] - a[None], d) / (d * d).sum(1), 0, 1)
    distance = np.linalg.norm(loop[:, None] - (a[None] + t[..., None] * d[None]), axis=2).min(axis=1)
    assert distance.max() < 1e-12


@given(width_share=st.floats(0.05, 0.95), subdivisions=st.integers(0, 2))
@settings(max_examples=20, deadline=None)
def test_bevel_keeps_euler_characteristic_closedness_and_orientation(width_share, subdivisions):
    mesh = shapes.icosphere(subdivisions)
    _, report = filters.bevel(mesh, return_report=True)
    out = filters.bevel(mesh, width=width_share * report.max_width)
    _check_closed_oriented(out, chi=2)
    assert out.n_faces == mesh.n_faces + len(mesh.edges) + mesh.n_vertices
    assert out.volume < mesh.volume


def test_bevel_of_a_torus_and_of_a_polygon_mesh():
    _check_closed_oriented(filters.bevel(shapes.torus()), chi=0)
    _check_closed_oriented(filters.bevel(mf.data.load("spot_control")), chi=2)


def test_no_sharp_edge_returns_the_same_polygons():
    sphere = shapes.icosphere(3)
    out = filters.bevel(sphere, feature_angle=60)
    np.testing.assert_array_equal(out.vertices, sphere.vertices)
    np.testing.assert_array_equal(out.face_indices, sphere.face_indices)


@pytest.mark.parametrize("width", [0, -1, float("nan"), float("inf"), 1.0, 5.0])
def test_a_width_outside_the_accepted_range_is_refused_naming_it(width):
    with pytest.raises(ParameterError, match=r"width must be"):
        filters.bevel(shapes.cube(), width=width)  # the cube of edge 2 accepts 0 < width < 1


def test_the_report_gives_the_width_limit_and_the_count_of_beveled_edges():
    _, report = filters.bevel(shapes.cube(), return_report=True)
    assert report.max_width == pytest.approx(1.0)
    assert report.beveled_edges == 12
    assert report.width == pytest.approx(0.2)


def test_bevel_of_the_cube_at_width_0_4_is_pmps_chamfer_cube():
    # PMP's data/off/chamfer-cube.off (bundled as "chamfer_cube"): the cube [-1, 1]³ chamfered to ±0.6
    reference = mf.data.load("chamfer_cube")
    out = filters.bevel(shapes.cube(), width=0.4)
    np.testing.assert_array_equal(np.bincount(out.face_degrees), np.bincount(reference.face_degrees))
    ours = out.vertices[np.lexsort(out.vertices.T)]
    theirs = reference.vertices[np.lexsort(reference.vertices.T)]
    np.testing.assert_allclose(ours, theirs, atol=1e-12)
    np.testing.assert_allclose(out.volume, reference.volume, rtol=1e-12)


def test_clamp_accepts_any_width_and_stops_corners_before_they_meet():
    cube = shapes.cube()
    out, report = filters.bevel(cube, width=5.0, clamp=True, return_report=True)
    assert report.clamped_corners == 24
    # every corner stops (just short of) the middle of its edges: the octahedron of the face centres
    assert out.volume == pytest.approx(4 / 3, rel=1e-6)
    _check_closed_oriented(out)
    control = mf.data.load("spot_control")  # one edge of 0.0036: width 0.02 is refused without clamp
    with pytest.raises(ParameterError, match="width must be"):
        filters.bevel(control, width=0.02)
    clamped, report = filters.bevel(control, width=0.02, clamp=True, return_report=True)
    _check_closed_oriented(clamped)
    assert 0 < report.clamped_corners < clamped.n_vertices // 4
    unclamped = filters.bevel(cube, width=0.3, clamp=True)
    np.testing.assert_array_equal(unclamped.vertices, filters.bevel(cube, width=0.3).vertices)


@pytest.mark.parametrize("folded", [False, True])
def test_uvs_move_with_their_corners_inside_the_faces(folded):
    # uv = the flat grid's (x, y); folded: the half x > 1/2 turned up 90° about the line x = 1/2, so the
    # fold is the one sharp line and each new corner's uv is its position unfolded
    grid = shapes.grid(6, 6, quads=True)
    flat = grid.vertices
    v = flat.copy()
    if folded:
        right = flat[:, 0] > 0.5 + 1e-9
        v[right] = np.stack([np.full(right.sum(), 0.5), flat[right, 1], flat[right, 0] - 0.5], axis=1)
    mesh = grid.copy_with(vertices=v, corner_attributes={"uv": flat[grid.face_indices][:, :2].copy()})
    out = filters.bevel(mesh, width=0.04, feature_angle=30 if folded else None)
    p = out.vertices[out.face_indices]
    unfolded = np.where(p[:, 2:3] > 1e-12, np.stack([0.5 + p[:, 2], p[:, 1]], axis=1), p[:, :2])
    np.testing.assert_allclose(out.corner_attributes["uv"], unfolded, atol=1e-12)
    if folded:
        assert out.n_faces == mesh.n_faces + 6 + 2  # a strip along each of the fold's 6 edges, a triangle at its ends
