"""Mesh.triangulate on polygons that are not convex: the minimum-weight programme of hole filling
(Liepa 2003) instead of a fan that folds them."""

from __future__ import annotations

import numpy as np
import pytest

import meshforge as mf
from meshforge.errors import ParameterError


def _polygon_mesh(points):
    points = np.asarray(points, float)
    if points.shape[1] == 2:
        points = np.column_stack([points, np.zeros(len(points))])
    return mf.Mesh(points, [list(range(len(points)))])


def _shoelace(points):
    x, y = np.asarray(points, float)[:, 0], np.asarray(points, float)[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


L_SHAPE = [(0, 0), (2, 0), (2, 1), (1, 1), (1, 2), (0, 2)]
# both diagonals of this arrow are 2 long; the one from corner 0 lies outside it
ARROW = [(0, 0), (3, 1), (0, 2), (1, 1)]
STAR = [((1.0 if k % 2 == 0 else 0.4) * np.cos(np.pi * k / 5), (1.0 if k % 2 == 0 else 0.4) * np.sin(np.pi * k / 5))
        for k in range(10)]
STAR = STAR[3:] + STAR[:3]  # start at a reflex corner, where a fan fails


@pytest.mark.parametrize("points", [L_SHAPE, ARROW, STAR], ids=["L", "arrow-quad", "star"])
def test_concave_polygons_triangulate_without_folds_and_keep_their_area(points):
    mesh = _polygon_mesh(points)
    triangles = mesh.triangulate()
    assert triangles.n_faces == len(points) - 2
    assert (triangles.face_normals[:, 2] > 1 - 1e-12).all()  # every triangle faces up: no fold
    assert triangles.area == pytest.approx(_shoelace(points))
    assert (triangles.face_attributes["source_face"] == 0).all()


def test_a_fan_folds_the_arrow_which_is_why_it_is_not_used():
    fan = _polygon_mesh(ARROW).triangulate(method="fan")
    assert (fan.face_normals[:, 2] < 0).any() and fan.area > _shoelace(ARROW) + 0.1


def test_convex_polygons_keep_the_fan_and_quads_the_shorter_diagonal():
    hexagon = _polygon_mesh([(np.cos(a), np.sin(a)) for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)])
    assert hexagon.triangulate().faces.tolist() == [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 5]]
    every = hexagon.triangulate(method="minimum-weight")
    assert every.area == pytest.approx(hexagon.triangulate().area) and (every.face_normals[:, 2] > 0).all()


def test_closed_polygon_meshes_stay_closed():
    control = mf.data.load("spot_control")
    for method in ("auto", "minimum-weight"):
        topology = mf.analyze(control.triangulate(method=method))
        assert topology.closed and topology.manifold and topology.oriented


def test_unknown_method_is_a_parameter_error():
    with pytest.raises(ParameterError, match="method"):
        _polygon_mesh(L_SHAPE).triangulate(method="ear")
