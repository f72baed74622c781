"""Doo-Sabin, √3, butterfly, the linear refinements and Phong tessellation: exact oracles and counts."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree
from test_subdivision import periodic_cubic_bspline, perturbed, quad_cylinder, topology_counts

import meshforge as mf
from meshforge import InconsistentOrientationError, Mesh, shapes
from meshforge.subdivision import (
    butterfly,
    chaikin,
    doo_sabin,
    midpoint,
    phong,
    quad_to_tri,
    sqrt3,
    tri_to_quad,
)
from meshforge.subdivision.butterfly import butterfly_weights
from meshforge.subdivision.doo_sabin import doo_sabin_weights
from meshforge.subdivision.sqrt3 import sqrt3_alpha


def neighbour_mean(mesh: Mesh) -> np.ndarray:
    """(V, 3) mean of the edge neighbours of every vertex (from the face list)."""
    e = mesh.edges
    n = np.bincount(e.ravel(), minlength=mesh.n_vertices)
    total = np.zeros((mesh.n_vertices, 3))
    np.add.at(total, e[:, 0], mesh.vertices[e[:, 1]])
    np.add.at(total, e[:, 1], mesh.vertices[e[:, 0]])
    return total / n[:, None]


def three_direction_grid(n: int, z) -> Mesh:
    """Equilateral grid: vertex (i, j) at (i - j/2, j √3/2), triangles split along (i, j)-(i+1, j+1)."""
    g = shapes.grid(n, n, size=(n, n))
    ij = g.vertices[:, :2]
    xy = np.stack([ij[:, 0] - 0.5 * ij[:, 1], ij[:, 1] * np.sqrt(3) / 2], axis=1)
    return Mesh(np.column_stack([xy, z(xy[:, 0], xy[:, 1])]), g.faces)


# ---------------------------------------------------------------------- Doo-Sabin
def test_doo_sabin_weights():
    assert np.allclose(doo_sabin_weights(4), [9 / 16, 3 / 16, 1 / 16, 3 / 16])
    for n in range(3, 9):
        w = doo_sabin_weights(n)
        assert w.sum() == pytest.approx(1.0) and w[0] == pytest.approx(0.25 + 5 / (4 * n))


def test_doo_sabin_faces_keep_their_centroids_and_counts():
    spot = perturbed(mf.data.load("spot_control"), 0.01, seed=1)
    result = doo_sabin(spot)
    F, E, V = spot.n_faces, len(spot.edges), spot.n_vertices
    assert result.n_vertices == spot.n_corners == 2 * E
    assert result.n_faces == F + E + V
    # an F-face (the first F new faces) has the centroid of its old face
    old = np.add.reduceat(spot.vertices[spot.face_indices], spot.face_offsets[:-1]) / spot.face_degrees[:, None]
    new = np.add.reduceat(result.vertices[result.face_indices[:spot.n_corners]], spot.face_offsets[:-1])
    assert np.abs(new / spot.face_degrees[:, None] - old).max() < 1e-14
    assert np.array_equal(result.face_degrees[:F], spot.face_degrees)
    assert np.all(result.face_degrees[F:F + E] == 4)


def test_doo_sabin_boundary_is_chaikins_corner_cutting():
    n_around = 9
    cyl = perturbed(quad_cylinder(n_around, 3), 0.03, seed=2)
    result = doo_sabin(cyl)
    counts = topology_counts(result)
    assert counts["boundary_loops"] == 2 and counts["euler"] == 0
    ring = chaikin(cyl.vertices[:n_around], closed=True)
    assert cKDTree(result.vertices).query(ring)[0].max() < 1e-15


def test_doo_sabin_needs_consistent_orientation():
    cube = shapes.cube()
    faces = [list(f) for f in cube.faces]
    faces[0] = faces[0][::-1]
    with pytest.raises(InconsistentOrientationError):
        doo_sabin(Mesh(cube.vertices, faces))


# ---------------------------------------------------------------------- √3
def test_sqrt3_triples_faces_and_contracts_each_vertex_towards_its_ring_exactly():
    ico = perturbed(shapes.icosahedron(), 0.05, seed=3)
    q0 = neighbour_mean(ico)
    a5 = sqrt3_alpha(5)
    assert sqrt3_alpha(6) == pytest.approx(1 / 3)
    for k in (1, 2, 3):
        result = sqrt3(ico, levels=k)
        assert result.n_faces == 20 * 3**k
        counts = topology_counts(result)
        assert counts["euler"] == 2 and counts["boundary_edges"] == 0
        # old vertices keep valence 5, their new ring are face points: v - q shrinks by 2/3 - a_n
        d = result.vertices[:12] - neighbour_mean(result)[:12]
        assert np.abs(d - (2 / 3 - a5) ** k * (ico.vertices - q0)).max() < 1e-14


def test_sqrt3_boundary_is_refined_every_second_step_by_the_ternary_cubic_bspline():
    n_around = 10
    cyl = perturbed(shapes.cylinder(n_around=n_around, n_along=4), 0.03, seed=4)
    ring = cyl.vertices[::5][:n_around]  # vertices i*(n_along+1): the z = 0 ring, in order
    one = sqrt3(cyl)
    assert topology_counts(one)["boundary_edges"] == topology_counts(cyl)["boundary_edges"]
    assert np.array_equal(one.vertices[::5][:n_around], ring)  # odd step: boundary untouched
    two = sqrt3(cyl, levels=2)
    assert two.n_faces == 9 * cyl.n_faces
    assert topology_counts(two)["boundary_edges"] == 3 * topology_counts(cyl)["boundary_edges"]
    # the refined boundary polygon is a control polygon (spacing 1/3) of the same cubic B-spline
    spline_at_thirds = periodic_cubic_bspline(ring, np.arange(3 * n_around) / 3.0)
    tree = cKDTree(two.vertices)
    order = tree.query(_ternary_control_polygon(ring))[1]
    poly = two.vertices[order]
    limit = (np.roll(poly, 1, axis=0) + 4 * poly + np.roll(poly, -1, axis=0)) / 6
    assert np.abs(limit - spline_at_thirds).max() < 1e-14


def _ternary_control_polygon(P):
    """Ternary cubic B-spline refinement of a closed polygon (mask [1 4 10 16 19 16 10 4 1]/27)."""
    prev, nxt = np.roll(P, 1, axis=0), np.roll(P, -1, axis=0)
    nxt2 = np.roll(P, -2, axis=0)
    old = (4 * prev + 19 * P + 4 * nxt) / 27
    a = (prev + 16 * P + 10 * nxt) / 27
    b = (10 * P + 16 * nxt + nxt2) / 27
    return np.stack([old, a, b], axis=1).reshape(-1, P.shape[1])


# ---------------------------------------------------------------------- butterfly
def test_butterfly_interpolates_and_reproduces_cubics_on_a_regular_grid():
    def cubic(x, y):
        return 0.3 * x**3 - 0.2 * x * x * y + 0.1 * y**3 + x * y - 2 * x + 1
    mesh = three_direction_grid(10, cubic)
    result = butterfly(mesh)
    assert np.array_equal(result.vertices[:mesh.n_vertices], mesh.vertices)
    new = result.vertices[mesh.n_vertices:]
    ij = shapes.grid(10, 10, size=(10, 10)).vertices[:, :2]
    e = mesh.edges
    far = np.all((ij[e] >= 2) & (ij[e] <= 8), axis=(1, 2))  # the whole 8-point stencil is regular
    assert np.abs(new[far, 2] - cubic(new[far, 0], new[far, 1])).max() < 1e-12
    quartic = three_direction_grid(10, lambda x, y: x**4)
    q = butterfly(quartic).vertices[quartic.n_vertices:]
    assert np.abs(q[far, 2] - q[far, 0] ** 4).max() > 0.1  # the oracle can fail


@pytest.mark.parametrize("K", [3, 4, 5, 7, 8])
def test_butterfly_extraordinary_rule_is_exact_on_a_planar_regular_ring(K):
    """Zorin's ring weights reproduce linear functions: spokes of a regular K-fan get midpoints."""
    th = 2 * np.pi * np.arange(K) / K
    v = np.vstack([[0, 0, 0], np.column_stack([np.cos(th), np.sin(th), 0.4 * np.cos(th) - 0.2 * np.sin(th)])])
    fan = Mesh(v, [[0, 1 + i, 1 + (i + 1) % K] for i in range(K)])
    result = butterfly(fan)
    w = butterfly_weights(K)
    assert w.sum() == pytest.approx(0.25)
    e = fan.edges
    spokes = np.flatnonzero(e[:, 0] == 0)
    mid = 0.5 * (v[e[spokes, 0]] + v[e[spokes, 1]])
    assert np.abs(result.vertices[fan.n_vertices + spokes] - mid).max() < 1e-15


def test_butterfly_boundary_uses_the_four_point_rule():
    n_around = 12
    cyl = shapes.cylinder(n_around=n_around, n_along=3)
    result = butterfly(cyl)
    ring = cyl.vertices[::4][:n_around]
    expected = (-np.roll(ring, 1, 0) + 9 * ring + 9 * np.roll(ring, -1, 0) - np.roll(ring, -2, 0)) / 16
    assert cKDTree(result.vertices).query(expected)[0].max() < 1e-15


# ---------------------------------------------------------------------- linear
@pytest.mark.parametrize("scheme", [midpoint, tri_to_quad, lambda m: quad_to_tri(m, method="center"),
                                    lambda m: phong(m, levels=2), lambda m: midpoint(m, levels=2)])
def test_linear_schemes_reproduce_planes_and_keep_old_vertices(scheme):
    rng = np.random.default_rng(5)
    grid = shapes.grid(4, 4, quads=True)
    xy = grid.vertices[:, :2] + rng.uniform(-0.05, 0.05, (grid.n_vertices, 2))
    def plane(p):
        return 0.3 * p[:, 0] - 0.7 * p[:, 1] + 2.0
    for mesh in (grid.copy_with(vertices=np.column_stack([xy, plane(xy)])),):
        for m in (mesh, mesh.triangulate()):
            if scheme is not tri_to_quad and "phong" in getattr(scheme, "__qualname__", "") and not m.is_triangle_mesh:
                continue
            try:
                result = scheme(m)
            except mf.NotTriangleMeshError:
                continue
            assert np.abs(result.vertices[:, 2] - plane(result.vertices)).max() < 1e-13
            assert np.array_equal(result.vertices[:m.n_vertices], m.vertices)


def test_tri_to_quad_and_quad_to_tri():
    ico = shapes.icosahedron()
    quads = tri_to_quad(ico)
    assert quads.is_quad_mesh and quads.n_faces == 60
    assert topology_counts(quads)["euler"] == 2
    tris = quad_to_tri(mf.data.load("hole_capsule"))
    assert tris.is_triangle_mesh and tris.n_faces == 152 and tris.n_vertices == 89
    fan = quad_to_tri(mf.data.load("hole_capsule"), method="center")
    assert fan.n_faces == 4 * 76 and fan.n_vertices == 89 + 76
    with pytest.raises(ValueError):
        quad_to_tri(ico, method="nope")


# ---------------------------------------------------------------------- Phong
def test_phong_edge_points_follow_the_closed_form_on_a_sphere():
    """With n_a = a, n_b = b on the unit sphere the edge midpoint is m (1 + α (1 - a·b) / 2)."""
    ico = shapes.icosphere(1)
    for alpha in (0.75, 0.5, 1.0):
        result = phong(ico, shape_factor=alpha, normals=ico.vertices)
        e = ico.edges
        a, b = ico.vertices[e[:, 0]], ico.vertices[e[:, 1]]
        cos = np.einsum("ij,ij->i", a, b)
        expected = 0.5 * (a + b) * (1 + alpha * (1 - cos) / 2)[:, None]
        assert np.abs(result.vertices[ico.n_vertices:ico.n_vertices + len(e)] - expected).max() < 1e-15
    assert np.array_equal(result.vertices[:ico.n_vertices], ico.vertices)


def test_phong_is_watertight_uses_the_normal_attribute_and_flattens_at_alpha_zero():
    ico = shapes.icosphere(1)
    result = phong(ico, levels=3)
    counts = topology_counts(result)
    assert result.n_faces == ico.n_faces * 64 and counts["boundary_edges"] == 0 and counts["euler"] == 2
    with_attr = ico.copy_with(vertex_attributes={"normal": ico.vertices * 2.0})
    assert np.array_equal(phong(with_attr).vertices, phong(ico, normals=ico.vertices).vertices)
    flat = phong(ico, levels=2, shape_factor=0.0)
    assert cKDTree(midpoint(ico, levels=2).vertices).query(flat.vertices)[0].max() < 1e-15
    odd = phong(ico, segments=3)
    assert odd.n_faces == 9 * ico.n_faces


def test_phong_alpha_is_the_deprecated_name_of_shape_factor():
    ico = shapes.icosphere(1)
    with pytest.warns(DeprecationWarning, match="'alpha' is deprecated.*'shape_factor'"):
        old = phong(ico, alpha=0.5)
    assert np.array_equal(old.vertices, phong(ico, shape_factor=0.5).vertices)


def test_phong_normals_by_name_are_the_geometry_vertex_normals():
    from meshforge.geometry.normals import vertex_normals

    mesh = shapes.icosphere(1)
    by_name = phong(mesh, normals="max").vertices
    given = phong(mesh, normals=vertex_normals(mesh, weights="max")).vertices  # re-normalised: rounding
    assert np.abs(by_name - given).max() < 1e-14
    with pytest.raises(mf.ParameterError, match="normals must be"):
        phong(mesh, normals="gouraud")
