"""Curvature against analytic surfaces: sphere, cylinder, torus (Meyer et al. 2003 operators)."""

import numpy as np
import pytest

import meshforge as mf
from meshforge.geometry.curvature import gaussian_curvature, mean_curvature, principal_curvatures

R, r = 1.0, 0.35


@pytest.fixture(scope="module")
def torus():
    mesh = mf.shapes.torus(R, r, n_major=120, n_minor=48)
    v = mesh.vertices
    phi = np.arctan2(v[:, 2], np.hypot(v[:, 0], v[:, 1]) - R)
    theta = np.arctan2(v[:, 1], v[:, 0])
    return mesh, phi, theta


def test_sphere_has_constant_mean_and_gaussian_curvature():
    sphere = mf.shapes.icosphere(4, radius=2.0)
    assert mean_curvature(sphere) == pytest.approx(np.full(sphere.n_vertices, 0.5), rel=1e-4)
    assert gaussian_curvature(sphere) == pytest.approx(np.full(sphere.n_vertices, 0.25), rel=2e-3)
    pc = principal_curvatures(sphere)
    assert np.allclose(pc.k1, 0.5, rtol=1e-2) and np.allclose(pc.k2, 0.5, rtol=1e-2)


def test_inverted_sphere_has_negative_mean_curvature():
    from meshforge.orientation import flip_faces

    sphere = mf.shapes.icosphere(3)
    assert np.all(mean_curvature(flip_faces(sphere, np.ones(sphere.n_faces, bool))) < 0)


def test_gauss_bonnet_holds_exactly():
    for mesh, chi in ((mf.shapes.icosphere(3), 2), (mf.shapes.torus(), 0)):
        from meshforge.geometry.laplacian import vertex_areas

        total = np.sum(gaussian_curvature(mesh) * vertex_areas(mesh, "voronoi"))
        assert total == pytest.approx(2 * np.pi * chi, abs=1e-9)


def test_cylinder_interior_has_h_half_over_radius_and_zero_k():
    cylinder = mf.shapes.cylinder(1.0, 4.0, n_around=64, n_along=32)
    z = cylinder.vertices[:, 2]
    interior = (z > 1e-9) & (z < 4 - 1e-9)
    assert np.allclose(mean_curvature(cylinder)[interior], 0.5, atol=1e-9)
    assert np.allclose(gaussian_curvature(cylinder)[interior], 0.0, atol=1e-9)
    assert np.all(mean_curvature(cylinder)[~interior] == 0)  # not defined on the boundary


def test_torus_curvatures_match_the_analytic_values(torus):
    mesh, phi, _ = torus
    exact_k = np.cos(phi) / (r * (R + r * np.cos(phi)))
    exact_h = (R + 2 * r * np.cos(phi)) / (2 * r * (R + r * np.cos(phi)))
    assert np.abs(mean_curvature(mesh) - exact_h).max() < 2e-3 * np.abs(exact_h).max()
    assert np.abs(gaussian_curvature(mesh) - exact_k).max() < 3e-3 * np.abs(exact_k).max()


def test_torus_principal_directions_follow_the_circles(torus):
    mesh, phi, theta = torus
    pc = principal_curvatures(mesh)
    assert np.abs(pc.k1 - 1 / r).max() < 1e-2
    assert np.abs(pc.k2 - np.cos(phi) / (R + r * np.cos(phi))).max() < 1e-2
    along_minor = np.stack([-np.sin(phi) * np.cos(theta), -np.sin(phi) * np.sin(theta), np.cos(phi)], axis=1)
    assert np.abs(np.einsum("ij,ij->i", pc.d1, along_minor)).min() > 0.99
    assert np.abs(np.einsum("ij,ij->i", pc.d1, pc.d2)).max() < 1e-12
