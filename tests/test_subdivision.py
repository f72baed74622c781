"""Loop and Catmull-Clark: spline oracles, limit masks, creases, counts on the control meshes, attributes, errors.

Oracles used here are independent of the code under test:
* Catmull-Clark on a regular quad grid is the uniform bicubic tensor B-spline; scipy's
  ``BSpline.design_matrix`` (de Boor) evaluates it.
* Loop on a regular three-direction grid is the quartic box spline M_222, the density of
  ``S = Σ_k (t_k - ½) ξ_k`` (t_k uniform on [0, 1], ξ = e1, e1, e2, e2, e1+e2, e1+e2).  Its Strang-Fix
  order is 4, so for a cubic p the spline with control values p(j) is the convolution
  ``E[p(x + S)] = p(x) + ½ tr(H_p(x) Cov S)``, ``Cov S = (1/12) Σ_k ξ_k ξ_kᵀ`` — at every x.
* Boundaries converge to the periodic cubic B-spline of the boundary polygon (scipy again).
* ``spot_quadrangulated.obj`` is Keenan Crane's Catmull-Clark ×2 of ``spot_control_mesh.obj``.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.csgraph as csgraph
from conftest import shared_mesh
from scipy import sparse
from scipy.interpolate import BSpline
from scipy.spatial import cKDTree

import meshforge as mf
from meshforge import Mesh, NonManifoldEdgeError, NotTriangleMeshError, shapes
from meshforge.subdivision import (
    butterfly,
    catmull_clark,
    catmull_clark_limit,
    doo_sabin,
    loop,
    loop_limit,
    midpoint,
    sqrt3,
    tri_to_quad,
)


# ---------------------------------------------------------------------- independent helpers
def topology_counts(mesh: Mesh) -> dict:
    """V, E, F, χ, boundary edges and boundary loops, computed from the face list alone."""
    idx = mesh.face_indices.astype(np.int64)
    nxt = np.arange(1, len(idx) + 1)
    nxt[mesh.face_offsets[1:] - 1] = mesh.face_offsets[:-1]
    pairs = np.sort(np.stack([idx, idx[nxt]], axis=1), axis=1)
    edges, counts = np.unique(pairs, axis=0, return_counts=True)
    boundary = edges[counts == 1]
    loops = 0
    if len(boundary):
        graph = sparse.coo_matrix((np.ones(len(boundary)), (boundary[:, 0], boundary[:, 1])),
                                  shape=(mesh.n_vertices, mesh.n_vertices))
        _, labels = csgraph.connected_components(graph, directed=False)
        loops = len(np.unique(labels[np.unique(boundary)]))
    return {"V": mesh.n_vertices, "E": len(edges), "F": mesh.n_faces,
            "euler": mesh.n_vertices - len(edges) + mesh.n_faces,
            "boundary_edges": len(boundary), "boundary_loops": loops, "max_edge_faces": int(counts.max())}


def bicubic_bspline(Z: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Uniform bicubic B-spline with control net Z[i, j] at integer (i, j), evaluated at (u, v)."""
    def basis(n, s):
        knots = np.arange(-2.0, n + 2.0)  # B_k is centred on k
        return BSpline.design_matrix(s, knots, 3).toarray()
    Bu, Bv = basis(Z.shape[0], u), basis(Z.shape[1], v)
    return np.einsum("mi,ij,mj->m", Bu, Z, Bv)


def periodic_cubic_bspline(P: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Closed uniform cubic B-spline of control polygon P (point k at parameter k)."""
    n = len(P)
    ext = np.concatenate([P[-2:], P, P[:2]])  # control points -2 … n+1
    knots = np.arange(-4.0, n + 4.0)
    return BSpline(knots, ext, 3)(np.mod(s, n))


def perturbed(mesh: Mesh, scale: float, seed: int = 0) -> Mesh:
    rng = np.random.default_rng(seed)
    return mesh.copy_with(vertices=mesh.vertices + rng.normal(0.0, scale, mesh.vertices.shape))


def quad_cylinder(n_around: int = 12, n_along: int = 4, radius: float = 1.0) -> Mesh:
    """Open quad cylinder; ring k (z = k) is vertices k*n_around … in angular order."""
    th = 2 * np.pi * np.arange(n_around) / n_around
    v = np.array([[radius * np.cos(t), radius * np.sin(t), z] for z in range(n_along + 1) for t in th])
    f = [[k * n_around + i, k * n_around + (i + 1) % n_around, (k + 1) * n_around + (i + 1) % n_around,
          (k + 1) * n_around + i] for k in range(n_along) for i in range(n_around)]
    return Mesh(v, f)


def cubic(x, y):
    return 0.05 * x**3 - 0.03 * x * x * y + 0.02 * x * y * y - 0.04 * y**3 + 0.3 * x * y - 0.2 * x * x + 0.5 * y - 1.0


def cubic_hessian(x, y):
    hxx = 0.3 * x - 0.06 * y - 0.4
    hxy = -0.06 * x + 0.04 * y + 0.3
    hyy = 0.04 * x - 0.24 * y
    return hxx, hxy, hyy


def box_spline_limit(x, y, h):
    """Quartic box spline with control values cubic(i h, j h) at lattice directions (h,0), (0,h), (h,h)."""
    hxx, hxy, hyy = cubic_hessian(x, y)
    # Cov S = (1/12) Σ ξξᵀ over ξ = (h,0)×2, (0,h)×2, (h,h)×2
    cxx = cyy = (2 * h * h + 2 * h * h) / 12.0
    cxy = 2 * h * h / 12.0
    return cubic(x, y) + 0.5 * (hxx * cxx + 2 * hxy * cxy + hyy * cyy)


# ---------------------------------------------------------------------- regular patches
def test_loop_limit_of_a_regular_grid_is_the_quartic_box_spline():
    n, h = 14, 0.5
    g = shapes.grid(n, n, size=(n * h, n * h))  # diagonals run along (1, 1): the three-direction lattice
    xy = g.vertices[:, :2]
    mesh = g.copy_with(vertices=np.column_stack([xy, cubic(xy[:, 0], xy[:, 1])]))
    def inside(p):
        return np.all((p[:, :2] > 3.5 * h) & (p[:, :2] < (n - 3.5) * h), axis=1)
    for levels in (0, 1, 2):
        limit = loop_limit(mesh, levels=levels).vertices
        sel = inside(limit)
        assert sel.sum() > 20
        expected = box_spline_limit(limit[sel, 0], limit[sel, 1], h)
        assert np.abs(limit[sel, 2] - expected).max() < 1e-12
    # xy is linear data: reproduced exactly (the limit of a vertex sits over the vertex)
    assert np.abs(loop_limit(mesh).vertices[inside(mesh.vertices), :2] - xy[inside(mesh.vertices)]).max() < 1e-13


def test_catmull_clark_of_a_regular_grid_is_the_bicubic_bspline():
    n, h = 12, 0.25
    g = shapes.grid(n, n, size=(n * h, n * h), quads=True)
    rng = np.random.default_rng(3)
    Z = rng.normal(size=(n + 1, n + 1))
    ij = np.rint(g.vertices[:, :2] / h).astype(int)
    mesh = g.copy_with(vertices=np.column_stack([g.vertices[:, :2], Z[ij[:, 0], ij[:, 1]]]))
    for levels in (0, 1, 2):
        limit = catmull_clark_limit(mesh, levels=levels).vertices
        uv = limit[:, :2] / h
        sel = np.all((uv > 3) & (uv < n - 3), axis=1)
        assert sel.sum() > 20
        assert np.abs(limit[sel, 2] - bicubic_bspline(Z, uv[sel, 0], uv[sel, 1])).max() < 1e-12
    # the brief's closed form of the regular vertex limit: (16 v + 4 Σ edge nbrs + Σ diagonal nbrs) / 36
    i, j = 5, 7
    expected = (16 * Z[i, j] + 4 * (Z[i - 1, j] + Z[i + 1, j] + Z[i, j - 1] + Z[i, j + 1])
                + Z[i - 1, j - 1] + Z[i - 1, j + 1] + Z[i + 1, j - 1] + Z[i + 1, j + 1]) / 36
    vertex = np.flatnonzero((ij[:, 0] == i) & (ij[:, 1] == j))[0]
    assert catmull_clark_limit(mesh).vertices[vertex, 2] == pytest.approx(expected, abs=1e-14)


def test_catmull_clark_refinement_masks_on_a_regular_grid():
    """Vertex mask (1 6 1)⊗(1 6 1)/64, edge mask (1 6 1)⊗(1 1)/16, face mask ¼ each."""
    n = 8
    g = shapes.grid(n, n, size=(n, n), quads=True)
    rng = np.random.default_rng(5)
    Z = rng.normal(size=(n + 1, n + 1))
    ij = np.rint(g.vertices[:, :2]).astype(int)
    mesh = g.copy_with(vertices=np.column_stack([g.vertices[:, :2], Z[ij[:, 0], ij[:, 1]]]))
    fine = catmull_clark(mesh).vertices
    lookup = {tuple(np.rint(2 * p[:2]).astype(int)): p[2] for p in fine}
    k = np.array([1, 6, 1]) / 8.0
    for i in range(2, n - 1):
        for j in range(2, n - 1):
            assert lookup[(2 * i, 2 * j)] == pytest.approx(k @ Z[i - 1:i + 2, j - 1:j + 2] @ k, abs=1e-14)
            assert lookup[(2 * i + 1, 2 * j)] == pytest.approx(
                np.array([0.5, 0.5]) @ Z[i:i + 2, j - 1:j + 2] @ k, abs=1e-14)
            assert lookup[(2 * i + 1, 2 * j + 1)] == pytest.approx(Z[i:i + 2, j:j + 2].mean(), abs=1e-14)


# ---------------------------------------------------------------------- limit masks
def test_loop_limit_is_invariant_under_subdivision_and_matches_many_levels():
    mesh = perturbed(shapes.tetrahedron(), 0.1, seed=1)  # valence 3: subdominant eigenvalue 1/16
    limit = loop_limit(mesh).vertices
    for k in (1, 3):
        assert np.abs(loop_limit(mesh, levels=k).vertices[:4] - limit).max() < 1e-13
    after = loop(mesh, levels=6).vertices[:4]
    assert np.abs(after - limit).max() < 1e-6 * mesh.bbox_diagonal
    ico = perturbed(shapes.icosahedron(), 0.05, seed=2)
    assert np.abs(loop_limit(ico, levels=2, vertex_rule="warren").vertices[:12]
                  - loop_limit(ico, vertex_rule="warren").vertices).max() < 1e-13


def test_catmull_clark_limit_is_invariant_and_matches_many_levels():
    cube = perturbed(shapes.cube(), 0.1, seed=4)
    limit = catmull_clark_limit(cube).vertices
    assert np.abs(catmull_clark_limit(cube, levels=3).vertices[:8] - limit).max() < 1e-13
    after = catmull_clark(cube, levels=7).vertices[:8]
    assert np.abs(after - limit).max() < 1e-6 * cube.bbox_diagonal
    spot = mf.data.load("spot_control")  # triangles and pentagons: one step first (levels=None)
    assert catmull_clark_limit(spot).n_faces == spot.n_corners
    with pytest.raises(ValueError, match="all-quad"):
        catmull_clark_limit(spot, levels=0)


def test_loop_limit_of_an_equally_spaced_straight_boundary_stays_on_the_line():
    g = shapes.grid(6, 6)
    limit = loop_limit(g, levels=1).vertices
    x = g.vertices[:, 0]
    on_edge = np.isclose(g.vertices[:, 1], 0.0) & (x > 0) & (x < 1)  # the square's corners do move
    assert np.abs(loop(g, levels=2).vertices[:g.n_vertices][on_edge, 1]).max() == 0.0
    assert np.abs(limit[:g.n_vertices][on_edge, 1]).max() == 0.0


@pytest.mark.parametrize("scheme", ["loop", "catmull_clark"])
def test_boundaries_converge_to_the_cubic_bspline_of_the_boundary_polygon(scheme):
    n_around = 10
    cyl = quad_cylinder(n_around, 4)
    cyl = perturbed(cyl, 0.05, seed=6)
    ring = cyl.vertices[:n_around]
    if scheme == "loop":
        result = loop_limit(cyl.triangulate(), levels=2).vertices
    else:
        result = catmull_clark_limit(cyl, levels=2).vertices
    # the limit points of the bottom boundary: refined boundary vertices, 4 per old edge
    expected = periodic_cubic_bspline(ring, np.arange(4 * n_around) / 4.0)
    d, _ = cKDTree(result).query(expected)
    assert d.max() < 1e-12


# ---------------------------------------------------------------------- creases
def test_infinitely_sharp_cube_edges_keep_the_cube():
    cube = shapes.cube()
    sharp = cube.edges
    for mesh in (catmull_clark(cube, levels=3, creases=sharp), loop(cube.triangulate(), levels=3, feature_angle=30)):
        assert np.abs(np.abs(mesh.vertices).max(axis=1) - 1.0).max() < 1e-14
    corners = catmull_clark(cube, levels=2, creases=sharp).vertices[:8]
    assert np.array_equal(corners, cube.vertices)


def test_semi_sharp_creases_follow_the_opensubdiv_rules():
    cube = perturbed(shapes.cube(), 0.05, seed=7)
    e = cube.edges
    sharp_step = catmull_clark(cube, creases=e)
    smooth_step = catmull_clark(cube)
    # s = 1: one sharp step, then smooth
    one = catmull_clark(cube, levels=2, creases=np.column_stack([e, np.ones(len(e))]))
    two_calls = catmull_clark(sharp_step)  # same points; edge points numbered in another order
    assert cKDTree(two_calls.vertices).query(one.vertices)[0].max() < 1e-14
    # s = 0.5: every mask is the half-half blend of the sharp and the smooth mask
    half = catmull_clark(cube, creases=(e, 0.5))
    assert np.abs(half.vertices - 0.5 * (sharp_step.vertices + smooth_step.vertices)).max() < 1e-14
    # a mapping works too, and sharpness 0 is smooth
    zero = catmull_clark(cube, creases={tuple(pair): 0.0 for pair in e})
    assert np.abs(zero.vertices - smooth_step.vertices).max() == 0.0


def test_loop_crease_chain_uses_the_curve_rules_and_darts_stay_smooth():
    grid = perturbed(shapes.grid(6, 6), 0.02, seed=8)
    row = np.flatnonzero(np.isclose(shapes.grid(6, 6).vertices[:, 1], 0.5))
    chain = np.stack([row[:-1], row[1:]], axis=1)  # an interior crease across the grid, ending on the boundary
    result = loop(grid, creases=chain).vertices
    V = grid.vertices
    inner = row[1:-1]
    expected = 0.75 * V[inner] + 0.125 * (V[row[:-2]] + V[row[2:]])
    assert np.abs(result[inner] - expected).max() < 1e-15
    # a single sharp edge (dart): its end vertices use the smooth rule
    dart = loop(grid, creases=[[row[2], row[3]]]).vertices
    assert np.abs(dart[row[2]] - loop(grid).vertices[row[2]]).max() == 0.0


def test_corners_stay_fixed_and_semi_sharp_limits_need_enough_levels():
    ico = shapes.icosahedron()
    assert np.array_equal(loop(ico, levels=2, corners=[0, 3]).vertices[[0, 3]], ico.vertices[[0, 3]])
    creases = (ico.edges[:5], 1.5)
    with pytest.raises(ValueError, match="levels=2"):
        loop_limit(ico, creases=creases)
    assert loop_limit(ico, levels=2, creases=creases).n_faces == 320
    with pytest.raises(ValueError, match="not edges"):
        loop(ico, creases=[[0, 3]])  # not an edge of the icosahedron
    g = shapes.grid(3, 3)
    pinned = loop(g, boundary="corners").vertices
    lone = np.flatnonzero(np.bincount(g.faces.ravel(), minlength=g.n_vertices) == 1)
    assert np.array_equal(pinned[lone], g.vertices[lone])


# ---------------------------------------------------------------------- matrices, affine invariance
@pytest.mark.parametrize("scheme", [loop, catmull_clark, butterfly, sqrt3, doo_sabin, midpoint, tri_to_quad])
def test_subdivision_matrix_rows_sum_to_one_and_reproduce_the_positions(scheme):
    mesh = mf.data.load("hole_capsule")
    if scheme in (loop, butterfly, sqrt3):
        mesh = mesh.triangulate()
    levels = {"tri_to_quad": {}}.get(scheme.__name__, {"levels": 2})
    result, S = scheme(mesh, return_matrix=True, **levels)
    assert S.shape == (result.n_vertices, mesh.n_vertices)
    assert np.abs(S.sum(axis=1) - 1.0).max() < 1e-14
    assert np.abs(S @ mesh.vertices - result.vertices).max() < 1e-13


@pytest.mark.parametrize("scheme", ["loop", "catmull_clark"])
def test_affine_invariance(scheme):
    base = mf.data.load("hole_capsule")
    mesh = base.triangulate() if scheme == "loop" else base
    rng = np.random.default_rng(9)
    A, t = rng.normal(size=(3, 3)), rng.normal(size=3)
    creases = (mesh.edges[::7], 1.3)  # feature_angle is not affine invariant: fixed edges instead
    run = {"loop": lambda m: loop(m, levels=2, creases=mesh.edges[::5]),
           "catmull_clark": lambda m: catmull_clark(m, levels=2, creases=creases)}[scheme]
    moved = run(mesh.copy_with(vertices=mesh.vertices @ A.T + t)).vertices
    assert np.abs(moved - (run(mesh).vertices @ A.T + t)).max() < 1e-12


def test_loop_betas_match_independent_implementations():
    igl = pytest.importorskip("igl")
    trimesh = pytest.importorskip("trimesh")
    ico = perturbed(shapes.icosphere(1), 0.02, seed=10)
    mine = loop(ico, levels=2, vertex_rule="warren").vertices
    theirs, _ = igl.loop(ico.vertices, ico.faces.astype(np.int64), 2)
    assert cKDTree(theirs).query(mine)[0].max() < 1e-14
    grid = perturbed(shapes.grid(5, 5), 0.02, seed=11)  # with a boundary
    theirs, _ = igl.loop(grid.vertices, grid.faces.astype(np.int64), 1)
    assert cKDTree(theirs).query(loop(grid, vertex_rule="warren").vertices)[0].max() < 1e-14
    tv, _ = trimesh.remesh.subdivide_loop(ico.vertices, ico.faces, 2)  # Loop's β
    assert cKDTree(tv).query(loop(ico, levels=2).vertices)[0].max() < 1e-14


# ---------------------------------------------------------------------- counts on the control meshes
def _control_meshes():
    yield "spot_control", mf.data.load("spot_control")
    yield "chamfer_cube", mf.data.load("chamfer_cube")
    yield "hole_capsule", mf.data.load("hole_capsule")


@pytest.mark.parametrize("name,mesh", list(_control_meshes()), ids=lambda x: x if isinstance(x, str) else "")
def test_counts_and_euler_characteristic_on_the_control_meshes(name, mesh):
    _check_counts(mesh)


@pytest.mark.shared
@pytest.mark.parametrize("name", ["spot_control_mesh.obj", "chamfer-cube.off", "T.ply", "hole_capsule.off"])
def test_counts_and_euler_characteristic_on_the_shared_meshes(name):
    _check_counts(mf.load(shared_mesh(name)))


def _check_counts(mesh):
    c0 = topology_counts(mesh)
    tri = mesh.triangulate()
    t0 = topology_counts(tri)
    for levels in (1, 2):
        cc = topology_counts(catmull_clark(mesh, levels=levels))
        assert cc["F"] == mesh.n_corners * 4 ** (levels - 1)
        for scheme in (loop, butterfly, midpoint):
            r = topology_counts(scheme(tri, levels=levels))
            assert r["F"] == tri.n_faces * 4**levels
            assert (r["euler"], r["boundary_loops"]) == (t0["euler"], t0["boundary_loops"])
            assert r["boundary_edges"] == t0["boundary_edges"] * 2**levels and r["max_edge_faces"] <= 2
        s3 = topology_counts(sqrt3(tri, levels=levels))
        assert s3["F"] == tri.n_faces * 3**levels
        ds = topology_counts(doo_sabin(mesh, levels=levels))
        for r in (cc, s3, ds):
            assert (r["euler"], r["boundary_loops"], r["max_edge_faces"]) == (c0["euler"], c0["boundary_loops"], 2)
    one = catmull_clark(mesh)
    assert one.n_vertices == c0["V"] + c0["E"] + c0["F"] and one.is_quad_mesh
    l1 = loop(tri)
    assert l1.n_vertices == t0["V"] + t0["E"]
    ds = doo_sabin(mesh)
    assert ds.n_vertices == mesh.n_corners


def test_closed_catmull_clark_gives_only_quads_and_reproduces_spot_quadrangulated():
    control, reference = mf.data.load("spot_control"), mf.data.load("spot")
    result = catmull_clark(control, levels=2)
    assert result.is_quad_mesh and topology_counts(result)["boundary_edges"] == 0
    d, match = cKDTree(reference.vertices).query(result.vertices)
    assert d.max() < 1e-5 * reference.bbox_diagonal  # the OBJ stores 6 decimals
    assert len(np.unique(match)) == result.n_vertices
    def rotate(f):
        return tuple(np.roll(f, -np.argmin(f)))
    assert {rotate(f) for f in match[result.faces]} == {rotate(f) for f in reference.faces}


# ---------------------------------------------------------------------- attributes
def test_vertex_attributes_get_the_same_masks_and_corner_uvs_keep_their_seams():
    spot = mf.data.load("spot_control")
    rng = np.random.default_rng(12)
    color = rng.random((spot.n_vertices, 3)).astype(np.float32)
    label = np.arange(spot.n_vertices)
    mesh = spot.copy_with(vertex_attributes={"color": color, "label": label},
                          face_attributes={"part": np.arange(spot.n_faces) % 3})
    result, S = catmull_clark(mesh, return_matrix=True)
    assert result.vertex_attributes["color"].dtype == np.float32
    assert np.abs(result.vertex_attributes["color"] - S @ color.astype(float)).max() < 1e-6
    assert "label" not in result.vertex_attributes  # integers have no average
    assert np.array_equal(result.face_attributes["part"], mesh.face_attributes["part"][mesh.corner_faces])
    uv, new_uv = spot.corner_attributes["uv"], result.corner_attributes["uv"].reshape(-1, 4, 2)
    nxt = spot.corner_next
    assert np.array_equal(new_uv[:, 0], uv)                             # corner at the old vertex
    assert np.allclose(new_uv[:, 1], 0.5 * (uv + uv[nxt]), atol=1e-7)   # edge midpoint inside the face
    # a seam: an old vertex whose corners carry different UVs keeps them all
    seam_vertex = next(v for v in range(spot.n_vertices)
                       if len(np.unique(uv[spot.face_indices == v], axis=0)) > 1)
    assert len(np.unique(new_uv[:, 0][spot.face_indices == seam_vertex], axis=0)) > 1


def test_loop_corner_attributes_are_linear_inside_each_face():
    tri = mf.data.load("spot_control").triangulate()
    uv = tri.corner_attributes["uv"].reshape(-1, 3, 2).astype(float)
    new = loop(tri).corner_attributes["uv"].reshape(-1, 4, 3, 2).astype(float)
    a, b, c = uv[:, 0], uv[:, 1], uv[:, 2]
    assert np.allclose(new[:, 0], np.stack([a, (a + b) / 2, (c + a) / 2], axis=1), atol=1e-6)
    assert np.allclose(new[:, 3], np.stack([(a + b) / 2, (b + c) / 2, (c + a) / 2], axis=1), atol=1e-6)


# ---------------------------------------------------------------------- errors and purity
def test_triangle_schemes_reject_polygons_and_point_to_triangulate():
    quads = mf.data.load("hole_capsule")
    from meshforge.subdivision import phong
    for scheme in (loop, loop_limit, sqrt3, butterfly, phong):
        with pytest.raises(NotTriangleMeshError, match="triangulate"):
            scheme(quads)


def test_non_manifold_edges_are_named():
    mesh = mf.data.load("joined_tetrahedra")
    with pytest.raises(NonManifoldEdgeError) as info:
        catmull_clark(mesh)
    assert info.value.count == 3 and info.value.elements.shape == (3, 2)


@pytest.mark.parametrize("kwargs", [{"levels": -1}, {"levels": 1.5}, {"beta": "nope"}, {"boundary": "smooth"},
                                    {"creases": np.zeros((2, 4))}])
def test_bad_arguments_raise_value_errors(kwargs):
    with pytest.raises(ValueError):
        loop(shapes.icosahedron(), **kwargs)


def test_inputs_are_not_changed_and_zero_levels_copy():
    mesh = mf.data.load("hole_capsule")
    before = mesh.vertices.copy()
    result = catmull_clark(mesh, levels=0)
    assert result is not mesh and np.array_equal(result.vertices, before)
    catmull_clark(mesh, levels=2)
    assert np.array_equal(mesh.vertices, before)


def test_deprecated_keyword_names_warn_and_give_the_same_subdivision():
    cube = shapes.cube()
    tri = cube.triangulate()
    cases = [
        (loop, tri, dict(crease_angle=30), dict(feature_angle=30), "crease_angle"),
        (loop, tri, dict(beta="warren"), dict(vertex_rule="warren"), "beta"),
        (loop_limit, tri, dict(crease_angle=30), dict(feature_angle=30), "crease_angle"),
        (loop_limit, tri, dict(beta="warren"), dict(vertex_rule="warren"), "beta"),
        (catmull_clark, cube, dict(crease_angle=30), dict(feature_angle=30), "crease_angle"),
        (catmull_clark_limit, cube, dict(crease_angle=30), dict(feature_angle=30), "crease_angle"),
    ]
    for scheme, mesh, old, new, name in cases:
        with pytest.warns(DeprecationWarning, match=f"'{name}' is deprecated"):
            before = scheme(mesh, **old)
        assert np.array_equal(before.vertices, scheme(mesh, **new).vertices), (scheme.__name__, name)
    with pytest.raises(mf.ParameterError, match="vertex_rule"):
        loop(tri, beta="warren", vertex_rule="loop")
