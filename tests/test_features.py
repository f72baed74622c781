"""Dihedral angles, sharp edges and feature corners against analytic folds, the cube and brute force."""

import math

import numpy as np
import pytest

import meshforge as mf
from meshforge.errors import ParameterError
from meshforge.geometry.features import dihedral_angles, feature_corners, sharp_edges


def hinge(angle_degrees: float) -> mf.Mesh:
    """Two triangles on the edge (0, 1) along x; the second turned by ``angle_degrees`` about it."""
    a = math.radians(angle_degrees)
    return mf.Mesh([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -math.cos(a), -math.sin(a)]], [[0, 1, 2], [1, 0, 3]])


@pytest.mark.parametrize("angle", [0.0, 1e-6, 10.0, 45.0, 90.0, 135.0, 179.0])
def test_dihedral_angle_of_a_hinge_is_the_angle_it_is_turned_by(angle):
    mesh = hinge(angle)
    shared = np.flatnonzero((mesh.edges == [0, 1]).all(axis=1))[0]
    angles = dihedral_angles(mesh)
    assert angles[shared] == pytest.approx(angle, abs=1e-9)
    assert np.isnan(np.delete(angles, shared)).all()  # boundary edges have no dihedral angle


def test_sharp_edges_are_the_dihedral_angles_above_the_feature_angle():
    mesh = mf.shapes.icosphere(2)
    noisy = mesh.copy_with(vertices=mesh.vertices * np.random.default_rng(4).uniform(0.9, 1.1, (mesh.n_vertices, 1)))
    angles = dihedral_angles(noisy)
    for threshold in (5.0, 15.0, 30.0):
        away = np.abs(angles - threshold) > 1e-6
        assert np.array_equal(sharp_edges(noisy, feature_angle=threshold)[away], (angles > threshold)[away])


def test_cube_has_twelve_sharp_edges_and_eight_corners():
    cube = mf.shapes.cube().triangulate()
    sharp = sharp_edges(cube, feature_angle=45)
    assert sharp.sum() == 12
    assert np.allclose(dihedral_angles(cube)[sharp], 90.0) and np.allclose(dihedral_angles(cube)[~sharp], 0.0)
    assert feature_corners(cube, sharp).sum() == 8
    assert not sharp_edges(cube, feature_angle=180).any() and not sharp_edges(cube, feature_angle=400).any()


def test_feature_corners_are_line_ends_and_junctions_not_points_inside_a_line():
    grid = mf.shapes.grid(4, 4)
    line = np.zeros(len(grid.edges), bool)
    on_row = (grid.vertices[grid.edges[:, 0], 1] == grid.vertices[grid.edges[:, 1], 1]) & (
        grid.vertices[grid.edges[:, 0], 1] == grid.vertices[:, 1].min())
    line[on_row] = True  # the first row of the grid: a straight feature line
    corners = feature_corners(grid, line)
    ends = np.unique(grid.edges[line].ravel())
    count = np.bincount(grid.edges[line].ravel(), minlength=grid.n_vertices)
    assert np.array_equal(np.flatnonzero(corners), ends[count[ends] == 1])
    with pytest.raises(ParameterError, match="one bool per edge"):
        feature_corners(grid, line[:-1])


def test_non_manifold_edges_are_never_sharp():
    mesh = mf.data.load("joined_tetrahedra")  # the shared face is stored twice: three faces on its edges
    offsets, _ = mesh.edge_corners
    crowded = np.diff(offsets) > 2
    assert crowded.any()
    assert not sharp_edges(mesh, feature_angle=0)[crowded].any()
    assert np.isnan(dihedral_angles(mesh)[crowded]).all()


def test_feature_angle_must_be_a_non_negative_number():
    for bad in (-1, float("nan"), "steep"):
        with pytest.raises(ParameterError, match="feature_angle"):
            sharp_edges(mf.shapes.cube(), feature_angle=bad)


def test_decimation_marks_the_sharp_edges_of_its_editable_copy_in_the_mesh_edge_slots():
    from meshforge.decimation._targets import sharp_edges as slot_sharp_edges
    from meshforge.editing import EditableMesh

    for mesh in (mf.shapes.cube().triangulate(), mf.data.load("spot_control").triangulate()):
        em = EditableMesh.from_mesh(mesh, extra_faces=8, extra_edges=8)
        he_face = em.state.he_face[:2 * em.edge_slots]
        f0, f1 = he_face[0::2], he_face[1::2]
        interior = (f0 >= 0) & (f1 >= 0)
        cos = np.einsum("ij,ij->i", mesh.face_normals[f0[interior]], mesh.face_normals[f1[interior]])
        expected = np.zeros(em.edge_slots, bool)
        expected[interior] = cos < math.cos(math.radians(30.0))
        assert np.array_equal(slot_sharp_edges(em, mesh, 30.0), expected)
