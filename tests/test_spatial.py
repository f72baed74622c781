"""BVH queries against independent numpy oracles, analytic shapes and hand-made intersecting fixtures."""

import numpy as np
import pytest

from meshforge import Mesh, NotTriangleMeshError, shapes
from meshforge.geometry.spatial import BVH

RNG = np.random.default_rng(20240601)


# ---------------------------------------------------------------------- oracles (plain numpy, all pairs)
def _segment_distance(p, a, b):
    """(P, T) distances from points to segments ab."""
    ab = b - a
    length2 = np.einsum("tk,tk->t", ab, ab)
    t = np.einsum("ptk,tk->pt", p[:, None] - a[None], ab) / np.where(length2 > 0, length2, 1.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(p[:, None] - (a[None] + t[..., None] * ab[None]), axis=2)


def brute_distance(points, mesh):
    """Distance to the nearest triangle: the plane distance where the projection falls inside, else
    the nearest edge (a different construction from the kernel's region method)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    n = np.cross(b - a, c - a)
    area2 = np.linalg.norm(n, axis=1)
    unit = n / np.where(area2 > 0, area2, 1.0)[:, None]
    rel = points[:, None] - a[None]
    height = np.einsum("ptk,tk->pt", rel, unit)
    foot = points[:, None] - height[..., None] * unit[None]
    inside = np.ones(height.shape, bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ptk,tk->pt", np.cross(v - u, foot - u[None]), n) >= 0
    inside &= area2[None] > 0
    edges = np.minimum(np.minimum(_segment_distance(points, a, b), _segment_distance(points, b, c)),
                       _segment_distance(points, c, a))
    return np.where(inside, np.abs(height), edges).min(axis=1)


def brute_rays(origins, directions, mesh):
    """(R, T) ray parameters of all ray–triangle hits by Cramer's rule (inf for a miss)."""
    a, b, c = (mesh.vertices[mesh.triangles[:, k]] for k in range(3))
    e1, e2, d = (np.broadcast_to(x, (len(origins), len(a), 3)) for x in (b - a, c - a, -directions[:, None]))
    s = origins[:, None] - a[None]
    # solve u e1 + v e2 − t d = o − a by Cramer's rule
    det = np.einsum("rtk,rtk->rt", e1, np.cross(e2, d))
    with np.errstate(divide="ignore", invalid="ignore"):
        u = np.einsum("rtk,rtk->rt", s, np.cross(e2, d)) / det
        v = np.einsum("rtk,rtk->rt", s, np.cross(d, e1)) / det
        t = np.einsum("rtk,rtk->rt", s, np.cross(e1, e2)) / det
        hit = (u >= 0) & (v >= 0) & (u + v <= 1) & (t >= 0) & (np.abs(det) > 1e-300)
    return np.where(hit, t, np.inf)


def brute_crossing_pairs(mesh_a, mesh_b):
    """Pairs (i, j) where an edge of one triangle pierces the other (generic position only)."""
    ta, tb = mesh_a.vertices[mesh_a.triangles], mesh_b.vertices[mesh_b.triangles]

    def pierce(edges_of, tris):
        hit = np.zeros((len(edges_of), len(tris)), bool)
        for k in range(3):
            p, q = edges_of[:, k], edges_of[:, (k + 1) % 3]
            tri_mesh = Mesh(tris.reshape(-1, 3), np.arange(3 * len(tris)).reshape(-1, 3))
            t = brute_rays(p, q - p, tri_mesh)
            hit |= t <= 1.0
        return hit

    both = pierce(ta, tb) | pierce(tb, ta).T
    return {tuple(x) for x in np.argwhere(both)}


def triangle_soup(n, *, size=0.15, degenerate=0):
    centers = RNG.uniform(0, 1, (n, 1, 3))
    v = (centers + RNG.normal(scale=size, size=(n, 3, 3))).reshape(-1, 3)
    if degenerate:
        v[3 : 3 * degenerate : 3] = v[4 : 3 * degenerate + 1 : 3]  # coincident corners
        v[3 * degenerate + 5] = 0.5 * (v[3 * degenerate + 3] + v[3 * degenerate + 4])  # collinear
    return Mesh(v, np.arange(3 * n).reshape(-1, 3), allow_degenerate_faces=True)


# ---------------------------------------------------------------------- closest point
@pytest.mark.parametrize("name", ["icosphere", "torus", "soup"])
def test_closest_point_matches_brute_force(name):
    mesh = {"icosphere": shapes.icosphere(3), "torus": shapes.torus(n_major=24, n_minor=12),
            "soup": triangle_soup(300, degenerate=4)}[name]
    low, high = mesh.bounds
    points = RNG.uniform(low - 0.3, high + 0.3, (700, 3))
    distances, faces, closest, bary = BVH(mesh).closest_point(points)
    np.testing.assert_allclose(distances, brute_distance(points, mesh), rtol=0, atol=1e-12)
    corners = mesh.vertices[mesh.triangles[faces]]
    np.testing.assert_allclose(np.einsum("pk,pkd->pd", bary, corners), closest, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(points - closest, axis=1), distances, atol=1e-12)
    assert np.all(bary >= -1e-12) and np.allclose(bary.sum(axis=1), 1.0)


def test_closest_point_inside_convex_icosphere_is_nearest_face_plane():
    mesh = shapes.icosphere(2)
    normals = mesh.face_normals
    heights = np.einsum("fk,fk->f", normals, mesh.vertices[mesh.triangles[:, 0]])
    points = RNG.normal(size=(2000, 3))
    points *= (RNG.uniform(0, 0.9, len(points)) / np.linalg.norm(points, axis=1))[:, None]
    expected = (heights[None] - points @ normals.T).min(axis=1)
    np.testing.assert_allclose(BVH(mesh).closest_point(points)[0], expected, atol=1e-13)


def test_closest_point_same_with_threads_and_cached_on_mesh():
    mesh = shapes.torus()
    points = RNG.uniform(-1.5, 1.5, (5000, 3))
    one = BVH.of(mesh).closest_point(points, workers=1)
    two = BVH.of(mesh).closest_point(points, workers=2)
    assert BVH.of(mesh) is BVH.of(mesh)
    for x, y in zip(one, two):
        np.testing.assert_array_equal(x, y)


def test_bvh_needs_triangles_finite_queries_and_handles_empty_meshes():
    with pytest.raises(NotTriangleMeshError):
        BVH(shapes.cube())
    with pytest.raises(ValueError, match="row 1"):
        BVH(shapes.tetrahedron()).closest_point([[0, 0, 0], [np.nan, 0, 0]])
    empty = BVH(Mesh(np.zeros((0, 3))))
    d, f, c, b = empty.closest_point(np.zeros((2, 3)))
    assert np.all(np.isinf(d)) and np.all(f == -1)
    assert np.all(empty.ray_first_hit(np.zeros((2, 3)), np.ones((2, 3)))[1] == -1)
    assert np.all(empty.winding_number(np.zeros((2, 3))) == 0)
    assert empty.overlapping_pairs().shape == (0, 2)


# ---------------------------------------------------------------------- rays
@pytest.mark.parametrize("name", ["torus", "soup"])
def test_ray_first_hit_and_hit_count_match_brute_force(name):
    mesh = shapes.torus(n_major=24, n_minor=12) if name == "torus" else triangle_soup(300)
    low, high = mesh.bounds
    origins = RNG.uniform(low - 0.2, high + 0.2, (600, 3))
    directions = RNG.normal(size=(600, 3))
    bvh = BVH(mesh)
    t, faces, bary = bvh.ray_first_hit(origins, directions)
    all_t = brute_rays(origins, directions, mesh)
    np.testing.assert_allclose(t, all_t.min(axis=1), rtol=1e-10)
    hit = np.isfinite(t)
    assert hit.any() and not hit.all()
    np.testing.assert_array_equal(faces[hit], all_t[hit].argmin(axis=1))
    assert np.all(faces[~hit] == -1)
    points = origins[hit] + t[hit, None] * directions[hit]
    corners = mesh.vertices[mesh.triangles[faces[hit]]]
    np.testing.assert_allclose(np.einsum("pk,pkd->pd", bary[hit], corners), points, atol=1e-10)
    np.testing.assert_array_equal(bvh.ray_hit_count(origins, directions), np.isfinite(all_t).sum(axis=1))


def test_ray_parity_tells_inside_of_torus():
    mesh = shapes.torus(n_major=64, n_minor=24)
    points = RNG.uniform(-1.5, 1.5, (3000, 3)) * [1, 1, 0.4]
    tube = np.hypot(1.0 - np.hypot(points[:, 0], points[:, 1]), points[:, 2]) - 0.35
    points = points[np.abs(tube) > 0.02]
    counts = BVH(mesh).ray_hit_count(points, RNG.normal(size=points.shape))
    np.testing.assert_array_equal(counts % 2 == 1, tube[np.abs(tube) > 0.02] < 0)


def test_axis_aligned_rays_hit_grid():
    mesh = shapes.grid(4, 4)
    origins = np.array([[0.3, 0.6, 1.0], [0.3, 0.6, -1.0], [2.0, 2.0, 1.0]])
    t, faces, _ = BVH(mesh).ray_first_hit(origins, [[0, 0, -1], [0, 0, -1], [0, 0, -1]])
    np.testing.assert_allclose(t[0], 1.0)
    assert np.isinf(t[1]) and np.isinf(t[2]) and faces[0] >= 0


# ---------------------------------------------------------------------- winding numbers
def _away_from_sphere(n):
    points = RNG.uniform(-1.6, 1.6, (n, 3))
    r = np.linalg.norm(points, axis=1)
    return points[np.abs(r - 1) > 0.02], r[np.abs(r - 1) > 0.02] < 1


@pytest.mark.parametrize("exact", [True, False])
def test_winding_number_is_one_inside_zero_outside_sphere_and_torus(exact):
    points, inside = _away_from_sphere(3000)
    w = BVH(shapes.icosphere(4)).winding_number(points, exact=exact)
    np.testing.assert_allclose(w, inside.astype(float), atol=1e-10 if exact else 1e-2)
    torus = shapes.torus(n_major=64, n_minor=24)
    q = RNG.uniform(-1.5, 1.5, (3000, 3)) * [1, 1, 0.4]
    tube = np.hypot(1.0 - np.hypot(q[:, 0], q[:, 1]), q[:, 2]) - 0.35
    q, tube = q[np.abs(tube) > 0.02], tube[np.abs(tube) > 0.02]
    w = BVH(torus).winding_number(q, exact=exact)
    np.testing.assert_allclose(w, (tube < 0).astype(float), atol=1e-10 if exact else 1e-2)
    np.testing.assert_array_equal(BVH(torus).contains(q, exact=exact), tube < 0)


def _hemisphere(n_around=48, n_rings=12):
    """Open UV hemisphere z >= 0 with its boundary circle exactly in the plane z = 0, normals outward."""
    lat = np.linspace(0, np.pi / 2, n_rings + 1)[:-1]
    theta = 2 * np.pi * np.arange(n_around) / n_around
    la, th = np.meshgrid(lat, theta, indexing="ij")
    rings = np.stack([np.cos(la) * np.cos(th), np.cos(la) * np.sin(th), np.sin(la)], axis=-1).reshape(-1, 3)
    vertices = np.concatenate([rings, [[0, 0, 1]]])
    faces = []
    for i in range(n_rings - 1):
        for j in range(n_around):
            a, b = i * n_around + j, i * n_around + (j + 1) % n_around
            faces += [[a, b, b + n_around], [a, b + n_around, a + n_around]]
    top = len(vertices) - 1
    last = (n_rings - 1) * n_around
    faces += [[last + j, last + (j + 1) % n_around, top] for j in range(n_around)]
    return Mesh(vertices, faces)


def test_winding_number_is_one_half_on_the_cap_plane_of_an_open_hemisphere():
    mesh = _hemisphere()
    r = np.sqrt(RNG.uniform(0, 0.8**2, 500))
    phi = RNG.uniform(0, 2 * np.pi, 500)
    points = np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros_like(r)], axis=1)
    bvh = BVH(mesh)
    np.testing.assert_allclose(bvh.winding_number(points, exact=True), 0.5, atol=1e-10)
    np.testing.assert_allclose(bvh.winding_number(points), 0.5, atol=1e-2)


def test_far_field_winding_number_within_1e_2_of_exact_everywhere():
    for mesh in (shapes.torus(n_major=96, n_minor=32), triangle_soup(2000, size=0.05)):
        low, high = mesh.bounds
        points = RNG.uniform(low - 0.5, high + 0.5, (4000, 3))
        bvh = BVH(mesh)
        exact = bvh.winding_number(points, exact=True)
        assert np.abs(bvh.winding_number(points) - exact).max() < 1e-2
        assert np.abs(bvh.winding_number(points, beta=4.0) - exact).max() < 2e-3


# ---------------------------------------------------------------------- overlapping pairs
def test_overlapping_pairs_of_interpenetrating_tetrahedra():
    a = shapes.tetrahedron()
    b = Mesh(a.vertices * 0.8 + [0.5, 0.3, 0.2], a.triangles)
    pairs = BVH(a).overlapping_pairs(BVH(b))
    assert len(pairs) > 0
    assert {tuple(p) for p in pairs.tolist()} == brute_crossing_pairs(a, b)
    far = Mesh(a.vertices + [5, 0, 0], a.triangles)
    assert BVH(a).overlapping_pairs(BVH(far)).shape == (0, 2)


def test_self_intersections_of_a_folded_strip():
    # a strip along x, up at x = 3, back at z = 1 and down through its own first part at x = 1.5
    path = np.array([(0, 0), (1, 0), (2, 0), (3, 0), (3, 1), (1.5, 1), (1.5, -0.5)], float)
    n = len(path)
    vertices = np.concatenate([np.c_[path[:, 0], np.full(n, y), path[:, 1]] for y in (0.0, 1.0)])
    faces = [f for i in range(n - 1) for f in ([i, i + 1, n + i + 1], [i, n + i + 1, n + i])]
    pairs = BVH(Mesh(vertices, faces)).overlapping_pairs()
    # cell 1 (faces 2, 3) is pierced by cell 5 (faces 10, 11): along the crossing line y in [0, 1]
    # the cells' diagonals split at y = 1/2 and y = 2/3, giving three overlapping pairs
    np.testing.assert_array_equal(pairs, [[2, 10], [3, 10], [3, 11]])


def test_no_self_intersections_on_clean_closed_meshes():
    for mesh in (shapes.icosphere(4), shapes.torus(), shapes.grid(8, 8)):
        assert BVH(mesh).overlapping_pairs().shape == (0, 2)


def test_edge_and_vertex_neighbours_reported_only_when_they_cross_beyond_the_shared_element():
    folded = Mesh([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, 0.5, 0]], [[0, 1, 2], [1, 0, 3]])
    flat = Mesh([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, -0.5, 0]], [[0, 1, 2], [1, 0, 3]])
    bent = Mesh([[0, 0, 0], [1, 0, 0], [0.5, 1, 0], [0.5, 0.5, 1e-3]], [[0, 1, 2], [1, 0, 3]])
    fan_cross = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0.3, 0.3, -0.5], [0.3, 0.3, 0.5]], [[0, 1, 2], [0, 3, 4]])
    fan_touch = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0.2], [0, -1, 0.3]], [[0, 1, 2], [0, 3, 4]])
    assert BVH(folded).overlapping_pairs().tolist() == [[0, 1]]
    assert BVH(flat).overlapping_pairs().tolist() == []
    assert BVH(bent).overlapping_pairs().tolist() == []
    assert BVH(fan_cross).overlapping_pairs().tolist() == [[0, 1]]
    assert BVH(fan_touch).overlapping_pairs().tolist() == []


def test_overlapping_pairs_of_random_soups_match_brute_force():
    a, b = triangle_soup(150, size=0.1), triangle_soup(150, size=0.1)
    pairs = BVH(a).overlapping_pairs(BVH(b))
    assert len(pairs) > 10
    assert {tuple(p) for p in pairs.tolist()} == brute_crossing_pairs(a, b)
    own = BVH(a).overlapping_pairs()
    expected = {(i, j) for i, j in brute_crossing_pairs(a, a) if i < j}
    assert {tuple(p) for p in own.tolist()} == expected


# ---------------------------------------------------------------------- watertight rays, exact containment
def lattice_cube(n=4, offset=(0.0, 0.0, 0.0)):
    """The closed surface of the cube [0, n]³ (+ offset), each side an n × n grid of unit squares split
    into two triangles, outward oriented: every vertex and edge sits on integer coordinates."""
    rows, faces = [], []
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    i, j = i.ravel(), j.ravel()
    cells = np.stack([np.stack([i, j], 1), np.stack([i + 1, j], 1), np.stack([i + 1, j + 1], 1),
                      np.stack([i, j + 1], 1)], 1)  # (n², 4, 2) counter-clockwise in (u, v)
    for k in range(3):
        for level in (0, n):
            quad = np.zeros(cells.shape[:2] + (3,))
            quad[..., (k + 1) % 3], quad[..., (k + 2) % 3], quad[..., k] = cells[..., 0], cells[..., 1], level
            tris = np.concatenate([quad[:, [0, 1, 2]], quad[:, [0, 2, 3]]])
            if level == 0:
                tris = tris[:, ::-1]
            base = sum(len(r) for r in rows)
            rows.append(tris.reshape(-1, 3))
            faces.append(base + np.arange(3 * len(tris)).reshape(-1, 3))
    vertices, inverse = np.unique(np.concatenate(rows), axis=0, return_inverse=True)
    return Mesh(vertices + offset, inverse.reshape(-1)[np.concatenate(faces)])


def test_lattice_cube_is_closed_and_outward():
    cube = lattice_cube()
    assert BVH(cube).is_closed and abs(cube.volume - 64.0) < 1e-12
    assert not BVH(_hemisphere()).is_closed


def test_rays_through_vertices_and_edges_cross_a_closed_surface_exactly_once_or_evenly():
    cube = lattice_cube()
    bvh = BVH(cube)
    targets = np.concatenate([cube.vertices, cube.vertices[cube.edges].mean(axis=1)])  # vertices, edge midpoints
    inner = RNG.uniform(0.5, 3.5, (len(targets), 3))
    inner[::3] = 2.0  # the centre: rays along lattice lines and diagonals
    counts = bvh.ray_hit_count(inner, targets - inner)
    np.testing.assert_array_equal(counts, 1)
    np.testing.assert_array_equal(bvh.ray_hit_count(inner, targets - inner, signed=True), 1)
    # from outside, through a vertex or an edge: in and out again, or not at all; grazing along a side too
    outer = targets + RNG.choice([-1.0, 1.0], targets.shape) * RNG.uniform(5, 6, targets.shape)
    assert np.all(bvh.ray_hit_count(outer, targets - outer) % 2 == 0)
    assert np.all(bvh.ray_hit_count(outer, targets - outer, signed=True) == 0)
    along = np.array([[2.0, -1.0, 0.0], [-1.0, 1.0, 4.0], [1.0, 2.0, -3.0], [-1.0, -1.0, 0.0]])
    direction = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 1.0, 0.0]])
    assert np.all(bvh.ray_hit_count(along, direction) % 2 == 0)


def test_first_hit_through_a_vertex_or_edge_is_that_point():
    cube = lattice_cube()
    targets = np.concatenate([cube.vertices, cube.vertices[cube.edges].mean(axis=1)])
    origin = np.full_like(targets, 2.0)
    t, face, bary = BVH(cube).ray_first_hit(origin, targets - origin)
    assert np.all(face >= 0)
    np.testing.assert_allclose(t, 1.0, rtol=1e-12)
    hit = np.einsum("pk,pkd->pd", bary, cube.vertices[cube.triangles[face]])
    np.testing.assert_allclose(hit, targets, atol=1e-12)


def test_contains_matches_exact_winding_numbers_on_lattice_points_and_overlapping_closed_surfaces():
    a, b = lattice_cube(), lattice_cube(offset=(2.0, 1.0, 1.0))
    overlapping = Mesh(np.concatenate([a.vertices, b.vertices]),
                       np.concatenate([a.triangles, b.triangles + a.n_vertices]))  # winding 2 where they overlap
    inverted = Mesh(a.vertices, a.triangles[:, ::-1])  # winding −1 inside: not contained
    grid = np.stack(np.meshgrid(*[np.arange(-0.5, 7.0, 0.5)] * 3, indexing="ij"), -1).reshape(-1, 3)
    for mesh in (a, overlapping, inverted):
        bvh = BVH(mesh)
        assert bvh.is_closed
        on_surface = np.abs(bvh.closest_point(grid)[0]) < 1e-9
        points = np.concatenate([grid[~on_surface], RNG.uniform(-1, 7, (2000, 3))])
        exact = bvh.winding_number(points, exact=True)
        np.testing.assert_array_equal(bvh.contains(points), exact > 0.5)
        np.testing.assert_array_equal(bvh.contains(points, workers=2), exact > 0.5)
    assert np.any(BVH(overlapping).winding_number(grid, exact=True) > 1.5)


def test_contains_of_an_open_surface_is_the_winding_number_above_one_half():
    mesh = _hemisphere()
    points = RNG.uniform(-1.2, 1.2, (2000, 3))
    bvh = BVH(mesh)
    np.testing.assert_array_equal(bvh.contains(points), bvh.winding_number(points) > 0.5)


def test_two_thread_build_gives_the_same_tree_as_one_thread(monkeypatch):
    from meshforge.geometry.spatial import _bvh

    mesh = shapes.torus(n_major=48, n_minor=24)
    monkeypatch.setattr(_bvh, "PARALLEL_BUILD", 10**9)
    serial = BVH(mesh)
    monkeypatch.setattr(_bvh, "PARALLEL_BUILD", 100)
    monkeypatch.setattr(_bvh.os, "cpu_count", lambda: 2)
    threaded = BVH(mesh)
    for name in ("triangle_order", "node_left", "node_right", "node_start", "node_count", "node_box"):
        np.testing.assert_array_equal(getattr(threaded, name), getattr(serial, name))
    points, directions = RNG.uniform(-1.5, 1.5, (500, 3)), RNG.normal(size=(500, 3))
    np.testing.assert_array_equal(threaded.ray_hit_count(points, directions), serial.ray_hit_count(points, directions))


def test_a_zero_direction_hits_nothing():
    bvh = BVH(lattice_cube())
    origins, directions = np.full((2, 3), 2.0), np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    t, face, _ = bvh.ray_first_hit(origins, directions)
    assert np.isinf(t[0]) and face[0] == -1 and t[1] == 2.0
    np.testing.assert_array_equal(bvh.ray_hit_count(origins, directions), [0, 1])
