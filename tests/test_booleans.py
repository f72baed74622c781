"""Booleans and crops against analytic volumes and inclusion–exclusion."""

import numpy as np
import pytest

from conftest import shared_mesh
from meshforge import Mesh, analyze, load
from meshforge.errors import NotSolidError, ParameterError
from meshforge.shapes import icosphere

booleans = pytest.importorskip("meshforge.booleans")
pytest.importorskip("manifold3d")


def _lens(radius, distance):
    """Volume of the intersection of two balls of ``radius`` whose centres are ``distance`` apart."""
    return np.pi * (4 * radius + distance) * (2 * radius - distance) ** 2 / 12


def _spheres(subdivisions):
    a = icosphere(subdivisions)
    return a, Mesh(a.vertices + (1.0, 0.0, 0.0), a.faces)


def _solid(mesh):
    topology = analyze(mesh)
    return topology.closed and topology.manifold and topology.oriented and mesh.volume > 0


@pytest.mark.parametrize("subdivisions,tolerance", [(4, 5e-3), (7, 1e-4)])
def test_sphere_booleans_are_closed_manifolds_with_the_analytic_volumes(subdivisions, tolerance):
    a, b = _spheres(subdivisions)
    ball, lens = 4 * np.pi / 3, _lens(1.0, 1.0)
    expected = {"union": 2 * ball - lens, "difference": ball - lens, "intersection": lens}
    for operation, volume in expected.items():
        result = booleans.boolean(a, b, operation=operation)
        assert _solid(result), operation
        assert abs(result.volume / volume - 1) < tolerance, operation


def test_inclusion_exclusion_and_operands_on_ball_a_and_ball_b():
    a, b = load(shared_mesh("ballA.off")), load(shared_mesh("ballB.off"))
    union, inter, diff = booleans.union(a, b), booleans.intersection(a, b), booleans.difference(a, b)
    for result in (union, inter, diff):
        assert _solid(result)
    assert np.isclose(union.volume, a.volume + b.volume - inter.volume, rtol=1e-9)
    assert np.isclose(diff.volume, a.volume - inter.volume, rtol=1e-9)
    assert set(np.unique(union.face_attributes["operand"])) == {0, 1}


def test_union_of_disjoint_solids_adds_volumes_and_intersection_is_empty():
    a = icosphere(3)
    b = Mesh(a.vertices + (5.0, 0.0, 0.0), a.faces)
    assert np.isclose(booleans.union(a, b).volume, 2 * a.volume, rtol=1e-12)
    assert booleans.intersection(a, b).n_faces == 0


def test_crop_by_box_and_by_plane_keep_half_a_sphere():
    sphere = icosphere(5)
    half = sphere.volume / 2
    by_box = booleans.crop(sphere, box=[[-2, -2, -2], [2, 2, 0]])
    by_plane = booleans.crop(sphere, plane=([0, 0, 0], [0, 0, 1]))
    assert _solid(by_box) and _solid(by_plane)
    assert np.isclose(by_box.volume, half, rtol=1e-9) and np.isclose(by_plane.volume, half, rtol=1e-9)
    assert by_box.vertices[:, 2].max() <= 1e-12 and by_plane.vertices[:, 2].min() >= -1e-12


def test_inward_facing_operand_is_turned_outwards():
    a, b = _spheres(3)
    flipped = Mesh(a.vertices, a.faces[:, ::-1])
    assert np.isclose(booleans.union(flipped, b).volume, booleans.union(a, b).volume, rtol=1e-12)


def test_vertex_attributes_are_carried_through():
    a, b = _spheres(3)
    a = Mesh(a.vertices, a.faces, vertex_attributes={"height": a.vertices[:, 2].copy()})
    result = booleans.difference(a, b)
    from_a = result.face_attributes["operand"] == 0
    corners = np.unique(result.triangles[from_a])
    # a linear field interpolated on new vertices stays the z coordinate
    assert np.allclose(result.vertex_attributes["height"][corners], result.vertices[corners, 2], atol=1e-9)


def test_open_input_raises_not_solid_error_suggesting_volumetric_repair():
    a, b = _spheres(3)
    opened = Mesh(a.vertices, a.faces[10:])
    with pytest.raises(NotSolidError, match="--volumetric"):
        booleans.union(opened, b)
    repaired = booleans.union(opened, b, repair=True)
    assert _solid(repaired)


def test_bad_parameters_are_rejected():
    a, b = _spheres(2)
    with pytest.raises(ParameterError, match="operation"):
        booleans.boolean(a, b, operation="xor")
    with pytest.raises(ParameterError, match="box"):
        booleans.crop(a, box=[[1, 1, 1], [0, 0, 0]])
    with pytest.raises(ParameterError, match="one of"):
        booleans.crop(a)
