"""`BVH.contains` through its occupancy grid, and the build's node boxes, against independent oracles.

On a closed mesh, ``contains`` answers points in cells no triangle's box reaches from one exact ray
per connected component of such cells, and counts the crossings of the others only up to the
nearest such cell.  The oracle is the exact generalized winding number (the solid angles of all
triangles, Jacobson et al. 2013), a method that shares nothing with the ray path, and the ray path
itself with the grid switched off.  Query points include points on the grid's cell boundaries and
points whose axis rays run through the lattice meshes' vertices and edges.
"""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshforge import Mesh, shapes
from meshforge.geometry.spatial import BVH
from meshforge.geometry.spatial import _occupancy

from test_spatial import lattice_cube

RNG = np.random.default_rng(20261220)


def _union(parts):
    vertices, faces, base = [], [], 0
    for mesh in parts:
        vertices.append(mesh.vertices)
        faces.append(mesh.triangles + base)
        base += mesh.n_vertices
    return Mesh(np.concatenate(vertices), np.concatenate(faces))


def _cell_boundary_points(bvh, n):
    """Points with coordinates on the occupancy grid's cell boundaries (low + i / scale)."""
    grid = bvh._occupancy()
    assert grid is not None
    scale, dims = grid[0], grid[1]
    low = bvh._bbox[0]
    index = RNG.integers(0, dims + 1, (n, 3))
    return low + index / scale


def _off_surface(bvh, points):
    return points[bvh.closest_point(points)[0] > 1e-9]


def _without_grid(mesh):
    bvh = BVH(mesh)
    bvh._grid = ()  # the plain ray path: one axis ray per point to the side of the box
    return bvh


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(1, 3), st.integers(-2, 2), st.integers(-2, 2), st.integers(-2, 2), st.booleans()),
                min_size=1, max_size=4))
def test_contains_equals_the_exact_winding_number_on_unions_of_lattice_cubes(cubes):
    """Overlapping (winding 2, 3, …) and inverted (winding −1) lattice cubes in one closed mesh:
    lattice points (axis rays through vertices and edges), half-lattice points, cell-boundary points."""
    parts = []
    for n, x, y, z, inverted in cubes:
        cube = lattice_cube(n, offset=(x, y, z))
        parts.append(Mesh(cube.vertices, cube.triangles[:, ::-1]) if inverted else cube)
    mesh = _union(parts)
    bvh = BVH(mesh)
    assert bvh.is_closed
    lattice = np.stack(np.meshgrid(*[np.arange(-3.0, 6.5, 0.5)] * 3, indexing="ij"), -1).reshape(-1, 3)
    points = _off_surface(bvh, np.concatenate([lattice, _cell_boundary_points(bvh, 300), RNG.uniform(-3, 6, (300, 3))]))
    exact = bvh.winding_number(points, exact=True)
    np.testing.assert_array_equal(bvh.contains(points), exact > 0.5)


@pytest.mark.parametrize("name", ["icosphere", "torus", "spot", "multibody"])
def test_contains_with_the_grid_equals_the_plain_ray_path_near_and_far_from_the_surface(name):
    if name == "icosphere":
        mesh = shapes.icosphere(3)
    elif name == "torus":
        mesh = shapes.torus(n_major=40, n_minor=20)
    else:
        from meshforge import data

        mesh = data.load(name).triangulate()
    bvh = BVH(mesh)
    if not bvh.is_closed:
        pytest.skip("not a closed mesh")
    low, high = bvh._bbox
    near = mesh.vertices[RNG.integers(0, mesh.n_vertices, 3000)]
    near = near + RNG.normal(size=near.shape) * np.repeat(10.0 ** RNG.uniform(-9, -2, (len(near), 1)), 3, axis=1)
    points = np.concatenate([near, _cell_boundary_points(bvh, 2000), RNG.uniform(low - 0.1, high + 0.1, (3000, 3))])
    points = points[bvh.closest_point(points)[0] > 1e-12]  # on the surface (a vertex on a cell boundary) either answer is right
    plain = _without_grid(mesh)
    np.testing.assert_array_equal(bvh.contains(points), plain.contains(points))
    np.testing.assert_array_equal(bvh.contains(points, workers=2), plain.contains(points))
    far = points[bvh.closest_point(points)[0] > 1e-6]
    np.testing.assert_array_equal(bvh.contains(far), bvh.winding_number(far, exact=True) > 0.5)


def test_the_grid_leaves_a_point_near_the_surface_to_its_ray_and_answers_the_others():
    """Cells reached by no triangle box hold the answer; every point on a triangle lies in a marked cell."""
    mesh = shapes.icosphere(3)
    bvh = BVH(mesh)
    scale, dims, state = bvh._occupancy()[:3]
    low = bvh._bbox[0]
    on_surface = np.einsum("fk,fkd->fd", RNG.dirichlet(np.ones(3), mesh.n_faces), mesh.vertices[mesh.triangles])
    cells = np.minimum(((on_surface - low) * scale).astype(np.int64), dims - 1)
    flat = (cells[:, 0] * dims[1] + cells[:, 1]) * dims[2] + cells[:, 2]
    assert np.all(state[flat] == _occupancy.NEAR)
    assert np.count_nonzero(state == _occupancy.INSIDE) and np.count_nonzero(state == _occupancy.OUTSIDE)


def test_contains_without_a_grid_when_the_triangle_boxes_would_mark_too_many_cells(monkeypatch):
    monkeypatch.setattr(_occupancy, "MARK_BUDGET", 0)
    from meshforge.geometry.spatial import _bvh

    monkeypatch.setattr(_bvh, "MARK_BUDGET", 0)
    mesh = shapes.torus(n_major=24, n_minor=12)
    bvh = BVH(mesh)
    assert bvh._occupancy() is None
    points = RNG.uniform(-1.5, 1.5, (2000, 3))
    inside = bvh.contains(points)
    np.testing.assert_array_equal(inside, bvh.winding_number(points, exact=True) > 0.5)


def test_contains_of_a_flat_closed_mesh_is_false_everywhere():
    """Two triangles back to back: closed, winding 0 everywhere, a flat box (no grid)."""
    mesh = Mesh(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2], [0, 2, 1]]))
    bvh = BVH(mesh)
    assert bvh.is_closed
    points = np.concatenate([RNG.uniform(-0.5, 1.5, (500, 3)), np.array([[0.2, 0.2, 0.0], [0.5, 0.5, 0.0]])])
    assert not bvh.contains(points).any()


# ---------------------------------------------------------------------- the build
@settings(max_examples=20, deadline=None)
@given(st.integers(1, 400), st.sampled_from([1, 2, 4, 8]), st.integers(0, 2**32 - 1))
def test_node_boxes_are_the_bounds_of_their_triangles(n, leaf_size, seed):
    """Every node's box is exactly the min/max of the corners of the triangles in its range (numpy),
    each child's range is a half of its parent's, and leaves hold at most leaf_size triangles."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-1, 1, (n, 1, 3)) * rng.choice([1.0, 1e-3], (n, 1, 1))
    corners = centres + rng.normal(size=(n, 3, 3)) * 0.05
    corners[::7] = corners[::7, :1]  # some triangles collapse to a point: coincident centres
    mesh = Mesh(corners.reshape(-1, 3), np.arange(3 * n).reshape(-1, 3), allow_degenerate_faces=True)
    bvh = BVH(mesh, leaf_size=leaf_size)
    slots = mesh.vertices[mesh.triangles[bvh.triangle_order]]  # (F, 3, 3) in sorted order
    assert sorted(bvh.triangle_order.tolist()) == list(range(n))
    for node in range(bvh.n_nodes):
        s, c = bvh.node_start[node], bvh.node_count[node]
        block = slots[s:s + c].reshape(-1, 3)
        np.testing.assert_array_equal(bvh.node_box[node], np.concatenate([block.min(axis=0), block.max(axis=0)]))
        a, b = bvh.node_left[node], bvh.node_right[node]
        if a < 0:
            assert b < 0 and 1 <= c <= leaf_size
            continue
        assert a > node and b > node
        assert bvh.node_start[a] == s and bvh.node_start[b] == s + bvh.node_count[a]
        assert bvh.node_count[a] + bvh.node_count[b] == c and min(bvh.node_count[a], bvh.node_count[b]) >= 1


def test_the_grid_is_made_once_enough_points_were_asked_about():
    from meshforge.geometry.spatial import _bvh

    bvh = BVH(shapes.icosphere(2))
    small = RNG.uniform(-1.2, 1.2, (_bvh.GRID_QUERIES // 2, 3))
    first = bvh.contains(small)
    assert bvh._grid is None  # few points: the plain axis rays
    second = bvh.contains(small)
    assert bvh._grid is not None and len(bvh._grid)
    np.testing.assert_array_equal(first, second)
    np.testing.assert_array_equal(bvh.contains(small), bvh.winding_number(small, exact=True) > 0.5)


def test_a_very_thin_box_gets_no_grid_and_contains_stays_exact():
    """A closed box 1 × 1 × 1e-9 thin: near-cubic cells would number billions, so no grid."""
    cube = lattice_cube(1)
    thin = Mesh(cube.vertices * np.array([1.0, 1.0, 1e-9]), cube.triangles)
    bvh = BVH(thin)
    assert bvh._occupancy() is None
    points = np.concatenate([RNG.uniform(0, 1, (500, 3)) * [1, 1, 1e-9], RNG.uniform(-1, 2, (500, 3))])
    points = points[bvh.closest_point(points)[0] > 1e-12]
    np.testing.assert_array_equal(bvh.contains(points), bvh.winding_number(points, exact=True) > 0.5)
