"""Triangle and mesh quality against analytic values (equilateral, right isoceles, degenerate) and regular meshes."""

import json
import math
import warnings

import numpy as np
import pytest

from meshforge import Mesh, NotTriangleMeshError, shapes
from meshforge.geometry import quality

EQUILATERAL = [[0, 0, 0], [1, 0, 0], [0.5, math.sqrt(3) / 2, 0]]
RIGHT_ISOCELES = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


def single(vertices, faces=((0, 1, 2),)):
    return Mesh(vertices, faces, allow_degenerate_faces=True)


def test_equilateral_triangle_scores_one_and_roundness_one_over_sqrt3():
    m = single(EQUILATERAL)
    assert quality.triangle_quality(m)[0] == pytest.approx(1.0, abs=1e-15)
    assert quality.radius_ratio(m)[0] == pytest.approx(1.0, abs=1e-15)
    assert quality.aspect_ratio(m)[0] == pytest.approx(1.0, abs=1e-15)
    assert quality.roundness(m)[0] == pytest.approx(1 / math.sqrt(3), abs=1e-15)  # R / l_min of the equilateral triangle is 1/√3, not 1
    np.testing.assert_allclose(quality.triangle_angles(m, degrees=True), [[60, 60, 60]], atol=1e-12)


def test_right_isoceles_triangle_values():
    m = single(RIGHT_ISOCELES)
    expected_q = (6 / math.sqrt(3)) * 0.5 / ((2 + math.sqrt(2)) / 2 * math.sqrt(2))
    assert quality.triangle_quality(m)[0] == pytest.approx(expected_q, abs=1e-15)
    assert expected_q == pytest.approx(0.7174, abs=1e-4)
    assert quality.radius_ratio(m)[0] == pytest.approx(2 * (math.sqrt(2) - 1), abs=1e-15)
    assert quality.aspect_ratio(m)[0] == pytest.approx(math.sqrt(3), abs=1e-15)
    assert quality.roundness(m)[0] == pytest.approx(math.sqrt(2) / 2, abs=1e-15)
    np.testing.assert_allclose(quality.triangle_angles(m, degrees=True), [[90, 45, 45]], atol=1e-12)


def test_degenerate_triangles_give_limits_without_warnings():
    m = single([[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 3, 3]], [[0, 1, 2], [0, 3, 3], [0, 2, 1]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(quality.triangle_quality(m), 0.0)
        np.testing.assert_array_equal(quality.radius_ratio(m), 0.0)
        assert np.all(np.isinf(quality.aspect_ratio(m))) and np.all(np.isinf(quality.roundness(m)))
        angles = quality.triangle_angles(m, degrees=True)
        report = quality.mesh_quality(m)
    np.testing.assert_allclose(angles[0], [0, 180, 0], atol=1e-12)
    assert not np.isnan(angles).any()
    assert report.q_min == 0 and report.degenerate_faces == 3 and math.isnan(report.aspect_ratio_mean)


def test_regular_torus_has_all_vertices_regular():
    report = quality.mesh_quality(shapes.torus())
    assert report.regular_vertex_share == 1.0 and report.valence_567_share == 1.0
    assert report.valence_histogram == {6: report.vertices} and report.boundary_vertices == 0


def test_icosphere_has_twelve_valence_five_vertices():
    mesh = shapes.icosphere(3)
    report = quality.mesh_quality(mesh)
    assert report.valence_histogram == {5: 12, 6: mesh.n_vertices - 12}
    assert report.regular_vertex_share == pytest.approx((mesh.n_vertices - 12) / mesh.n_vertices)
    assert report.valence_567_share == 1.0
    assert report.share_min_angle_below_30 == 0 and report.share_max_angle_above_90 == 0
    assert 0.88 < report.q_min <= report.q_mean < 1


def test_grid_boundary_vertices_with_valence_four_are_regular():
    nx, ny = 6, 4
    mesh = shapes.grid(nx, ny)
    report = quality.mesh_quality(mesh)
    assert report.boundary_vertices == 2 * (nx + ny)
    # every vertex is regular except the four corners (valence 2 or 3)
    assert report.regular_vertex_share == pytest.approx((mesh.n_vertices - 4) / mesh.n_vertices)
    assert report.valence_567_share == 1.0
    assert report.angle_max == pytest.approx(90.0) and report.share_max_angle_above_90 == 0
    np.testing.assert_allclose(quality.triangle_angles(mesh, degrees=True).sum(axis=1), 180.0)


def test_edge_lengths_relative_to_target():
    mesh = shapes.grid(10, 10)  # edges 0.1 and diagonals 0.1·√2
    report = quality.mesh_quality(mesh, target_edge_length=0.1)
    n_axis, n_diag = 2 * 10 * 11, 100
    expected_mean = (n_axis * 0.1 + n_diag * 0.1 * math.sqrt(2)) / (n_axis + n_diag)
    assert report.edge_length_mean == pytest.approx(expected_mean)
    assert report.edge_length_mean_relative == pytest.approx(expected_mean / 0.1)
    assert report.share_edges_in_band == pytest.approx(n_axis / (n_axis + n_diag))  # √2 > 4/3
    with pytest.raises(ValueError):
        quality.mesh_quality(mesh, target_edge_length=0)


def test_quality_section_for_info_is_plain_json_for_triangles_polygons_and_empty_meshes():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        meshes = (shapes.icosphere(2), shapes.cube(), Mesh(np.zeros((0, 3))))
        sections = [quality.quality_section(m) for m in meshes]
    json.dumps(sections)
    assert sections[0]["q_min"] > 0.8 and sections[0]["valence_histogram"] == {"5": 12, "6": 150}
    assert "note" in sections[1] and sections[1]["valence_histogram"] == {"3": 8}
    assert sections[2]["faces"] == 0 and math.isnan(sections[2]["q_mean"])
    with pytest.raises(NotTriangleMeshError):
        quality.mesh_quality(shapes.cube())
