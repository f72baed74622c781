"""The 4-wide ray layout and its traversals against brute force over all triangles.

The oracle is an independent, plain-Python statement of the watertight test (Woop, Benthin & Wald
2013) with exact edge signs: each corner is moved into the ray's frame by the same float64
expression, the 2-D edge functions are evaluated in exact rational arithmetic (``fractions``),
and a zero is resolved by moving the origin to (ε, ε²) (Edelsbrunner & Mücke 1990).  A ray
through an edge or a vertex then hits exactly one triangle of its fan, so the BVH's first hits
and (signed) crossing counts must equal the oracle's on every ray, including rays aimed at
vertices and edge midpoints.
"""

from fractions import Fraction

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshforge import Mesh, shapes
from meshforge.geometry.spatial import BVH
from meshforge.geometry.spatial._wide import COUNT, REF, WIDTH


# ---------------------------------------------------------------------- oracle (plain Python, all triangles)
def _frame(d):
    kz = 0
    if abs(d[1]) > abs(d[0]):
        kz = 1
    if abs(d[2]) > max(abs(d[0]), abs(d[1])):
        kz = 2
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    if d[kz] < 0.0:
        kx, ky = ky, kx
    return kx, ky, kz, d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]


def _sign(p, q):
    """Exact sign of p_x q_y − p_y q_x at the origin moved to (ε, ε²)."""
    e = Fraction(p[0]) * Fraction(q[1]) - Fraction(p[1]) * Fraction(q[0])
    if e == 0:
        e = Fraction(p[1]) - Fraction(q[1])  # ∂E/∂x
    if e == 0:
        e = Fraction(q[0]) - Fraction(p[0])  # ∂E/∂y
    return (e > 0) - (e < 0)


def oracle(origin, direction, corners):
    """(σ, t) of every triangle for one ray: σ = ±1 when hit (+1 leaving through the normal's side), else 0."""
    o = [float(x) for x in origin]
    kx, ky, kz, sx, sy, sz = _frame([float(x) for x in direction])
    result = []
    for tri in corners:
        p = []
        for v in tri:
            z = float(v[kz]) - o[kz]
            p.append((float(v[kx]) - o[kx] - sx * z, float(v[ky]) - o[ky] - sy * z, z))
        signs = (_sign(p[1], p[2]), _sign(p[2], p[0]), _sign(p[0], p[1]))
        if signs[0] == 0 or signs.count(signs[0]) != 3:
            result.append((0, np.inf))
            continue
        u, v, w = (Fraction(a[0]) * Fraction(b[1]) - Fraction(a[1]) * Fraction(b[0])
                   for a, b in ((p[1], p[2]), (p[2], p[0]), (p[0], p[1])))
        det = u + v + w
        if det == 0:
            result.append((0, np.inf))
            continue
        t = float((u * Fraction(p[0][2]) + v * Fraction(p[1][2]) + w * Fraction(p[2][2])) * Fraction(sz) / det)
        result.append((signs[0], t) if t >= 0 else (0, np.inf))
    return result


def _aimed_rays(mesh, rng, n_random):
    """Random rays plus rays from random origins through vertices and edge midpoints."""
    low, high = mesh.bounds
    span = high - low + 1e-3
    targets = np.concatenate([mesh.vertices, mesh.vertices[mesh.edges].mean(axis=1)])
    targets = targets[rng.choice(len(targets), min(len(targets), 30), replace=False)]
    origins = np.concatenate([rng.uniform(low - span, high + span, (len(targets) + n_random, 3))])
    directions = np.concatenate([targets - origins[:len(targets)], rng.normal(size=(n_random, 3))])
    return origins, directions


def check_against_oracle(mesh, origins, directions, leaf_size):
    bvh = BVH(mesh, leaf_size=leaf_size)
    corners = mesh.vertices[mesh.triangles]
    t, face, bary = bvh.ray_first_hit(origins, directions)
    counts = bvh.ray_hit_count(origins, directions)
    signed = bvh.ray_hit_count(origins, directions, signed=True)
    for r in range(len(origins)):
        answers = oracle(origins[r], directions[r], corners)
        sigma = np.array([s for s, _ in answers])
        depth = np.array([d for _, d in answers])
        assert counts[r] == np.count_nonzero(sigma), r
        assert signed[r] == sigma.sum(), r
        if not np.isfinite(depth).any():
            assert face[r] == -1 and np.isinf(t[r]), r
            continue
        nearest = depth.min()
        assert face[r] >= 0 and abs(t[r] - nearest) <= 1e-9 * max(1.0, nearest), r
        assert abs(depth[face[r]] - nearest) <= 1e-9 * max(1.0, nearest), r  # the face hit is a nearest one
        np.testing.assert_allclose(bary[r].sum(), 1.0, rtol=1e-9)


# ---------------------------------------------------------------------- traversal vs brute force
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), n_faces=st.integers(1, 60), leaf_size=st.sampled_from([1, 2, 4, 8]))
def test_wide_traversal_matches_brute_force_on_random_soups(seed, n_faces, leaf_size):
    rng = np.random.default_rng(seed)
    centres = rng.uniform(0, 1, (n_faces, 1, 3))
    vertices = (centres + rng.normal(scale=0.2, size=(n_faces, 3, 3))).reshape(-1, 3)
    soup = Mesh(vertices, np.arange(3 * n_faces).reshape(-1, 3), allow_degenerate_faces=True)
    origins, directions = _aimed_rays(soup, rng, 20)
    check_against_oracle(soup, origins, directions, leaf_size)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**32 - 1), leaf_size=st.sampled_from([1, 3, 4]))
def test_wide_traversal_matches_brute_force_through_shared_vertices_and_edges(seed, leaf_size):
    """On closed meshes with shared vertices and edges (a ray through one hits exactly one triangle)."""
    rng = np.random.default_rng(seed)
    for mesh in (shapes.icosphere(1), shapes.torus(n_major=10, n_minor=6)):
        origins, directions = _aimed_rays(mesh, rng, 10)
        check_against_oracle(mesh, origins, directions, leaf_size)


def test_one_leaf_and_partly_filled_rows_answer_like_brute_force():
    """A mesh that is a single leaf (one row with three empty slots) and one just above the leaf size."""
    rng = np.random.default_rng(7)
    for n_faces in (1, 3, 4, 5):
        vertices = rng.uniform(0, 1, (3 * n_faces, 3))
        soup = Mesh(vertices, np.arange(3 * n_faces).reshape(-1, 3))
        origins, directions = _aimed_rays(soup, rng, 30)
        check_against_oracle(soup, origins, directions, 4)


def test_threads_give_the_same_first_hits_as_one():
    mesh = shapes.torus(n_major=48, n_minor=24)
    rng = np.random.default_rng(3)
    origins, directions = rng.uniform(-1.5, 1.5, (3000, 3)), rng.normal(size=(3000, 3))
    bvh = BVH(mesh)
    one = bvh.ray_first_hit(origins, directions, workers=1)
    two = bvh.ray_first_hit(origins, directions, workers=2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a, b)


# ---------------------------------------------------------------------- the layout itself
def test_wide_rows_cover_the_binary_tree_with_outward_float32_boxes():
    """Every leaf of the binary tree is referenced once, by a row whose float32 box for it contains
    its float64 box; internal references point forwards (pre-order); unused slots are empty boxes."""
    mesh = shapes.torus(n_major=40, n_minor=20)
    bvh = BVH(mesh)
    rows, refs = bvh._wide_rows, bvh._wide_refs
    leaves = {(int(s), int(c)): i for i, (s, c) in enumerate(zip(bvh.node_start, bvh.node_count))
              if bvh.node_left[i] < 0}
    box_of = {(int(bvh.node_start[i]), int(bvh.node_count[i])): bvh.node_box[i] for i in range(bvh.n_nodes)}
    seen = []
    reached = np.zeros(len(rows), int)
    reached[0] = 1
    for row in range(len(rows)):
        for j in range(WIDTH):
            ref, n = int(refs[row, REF + j]), int(refs[row, COUNT + j])
            low = rows[row, [j, WIDTH + j, 2 * WIDTH + j]].astype(np.float64)
            high = rows[row, [3 * WIDTH + j, 4 * WIDTH + j, 5 * WIDTH + j]].astype(np.float64)
            if ref < 0 and n == 0:
                assert np.all(low > high)  # empty slot
                continue
            if ref >= 0:
                assert ref > row
                reached[ref] += 1
                continue
            key = (-1 - ref, n)
            assert key in leaves
            seen.append(key)
            exact = box_of[key]
            assert np.all(low <= exact[:3]) and np.all(high >= exact[3:])
    assert sorted(seen) == sorted(leaves)
    np.testing.assert_array_equal(reached, 1)  # every row is the child of exactly one row (or the root)
    assert len(rows) <= (bvh.n_nodes - 1) // 2 + 1
