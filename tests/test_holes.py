"""Hole inventory and Liepa hole filling, against oracles: brute-force optimal triangulations,
planarity of patches in a plane, the sphere a hole was cut from, Euler characteristics, and real
meshes with known holes.

P. Liepa, "Filling Holes in Meshes", Eurographics Symposium on Geometry Processing 2003.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import repair
from meshforge.errors import NonManifoldError, ParameterError
from conftest import shared_mesh


# ------------------------------------------------------------------------------------- helpers
def _without_faces(mesh: mf.Mesh, remove: np.ndarray) -> mf.Mesh:
    keep = np.ones(mesh.n_faces, bool)
    keep[remove] = False
    out, _ = repair.clean(mf.Mesh(mesh.vertices, mesh.faces[keep]))
    return out


def _cap(mesh: mf.Mesh, direction, n_faces: int) -> np.ndarray:
    """The n faces whose centroids are closest to the ray along ``direction`` (a geodesic disk)."""
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    c = mesh.vertices[mesh.faces].mean(axis=1)
    return np.argsort(-(c @ d))[:n_faces]


def _brute_force_triangulations(i, k):
    """Every triangulation of the sub-polygon i..k as a list of (i, m, k) triangles."""
    if k - i < 2:
        return [[]]
    out = []
    for m in range(i + 1, k):
        for left in _brute_force_triangulations(i, m):
            for right in _brute_force_triangulations(m, k):
                out.append(left + right + [(i, m, k)])
    return out


def _angle(a, b):
    return math.atan2(np.linalg.norm(np.cross(a, b)), float(a @ b))


def _weight(points, triangles, edge_normals):
    """(max dihedral, area) of a polygon triangulation, by definition: every pair of triangles with a
    common side, and every triangle on a polygon side against the normal beyond that side."""
    n = len(points)
    normals = {t: np.cross(points[t[1]] - points[t[0]], points[t[2]] - points[t[0]]) for t in triangles}
    area = sum(0.5 * np.linalg.norm(v) for v in normals.values())
    worst = 0.0
    sides = {}
    for t in triangles:
        for a, b in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2])):
            sides.setdefault((a, b), []).append(t)
    for (a, b), owners in sides.items():
        if len(owners) == 2:
            worst = max(worst, _angle(normals[owners[0]], normals[owners[1]]))
        elif b - a == 1:
            worst = max(worst, _angle(normals[owners[0]], edge_normals[a]))
        elif (a, b) == (0, n - 1):
            worst = max(worst, _angle(normals[owners[0]], edge_normals[n - 1]))
    return worst, area


# ------------------------------------------------------------------------------------- the DP
@pytest.mark.parametrize("n", [4, 5, 6, 7, 8, 9])
def test_dp_triangulation_equals_brute_force_lexicographic_minimum(n):
    rng = np.random.default_rng(n)
    for _ in range(3):
        angle = np.sort(rng.uniform(0, 2 * np.pi, n))
        points = np.stack([np.cos(angle), np.sin(angle), rng.normal(0, 0.4, n)], axis=1)
        edge_normals = rng.normal(size=(n, 3)) + [0, 0, 2]
        edge_normals /= np.linalg.norm(edge_normals, axis=1, keepdims=True)
        candidates = _brute_force_triangulations(0, n - 1)
        assert len(candidates) == math.comb(2 * (n - 2), n - 2) // (n - 1)  # Catalan C_{n-2}
        best = min(_weight(points, t, edge_normals) for t in candidates)
        triangles, max_angle, area = repair.minimum_weight_triangulation(points, edge_normals=edge_normals)
        assert triangles.shape == (n - 2, 3)
        got = _weight(points, [tuple(t) for t in triangles], edge_normals)
        assert got[0] == pytest.approx(best[0], abs=1e-12) and got[1] == pytest.approx(best[1], rel=1e-12)
        assert (max_angle, area) == pytest.approx(best, rel=1e-12)


def test_dp_never_uses_a_forbidden_diagonal_and_reports_when_none_is_left():
    rng = np.random.default_rng(3)
    n = 7
    angle = np.linspace(0, 2 * np.pi, n, endpoint=False)
    points = np.stack([np.cos(angle), np.sin(angle), rng.normal(0, 0.3, n)], axis=1)
    forbidden = np.zeros((n, n), bool)
    forbidden[0, 3] = forbidden[3, 0] = forbidden[2, 5] = forbidden[5, 2] = True
    allowed = [t for t in _brute_force_triangulations(0, n - 1)
               if not any(forbidden[a, c] for a, _, c in t if (a, c) != (0, n - 1))]
    best = min(_weight(points, t, np.zeros((n, 3))) for t in allowed)
    triangles, max_angle, area = repair.minimum_weight_triangulation(points, forbidden=forbidden)
    sides = {tuple(sorted(s)) for t in triangles for s in ((t[0], t[1]), (t[1], t[2]), (t[0], t[2]))}
    assert (0, 3) not in sides and (2, 5) not in sides
    assert (max_angle, area) == pytest.approx(best, rel=1e-12)
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])
    assert repair.minimum_weight_triangulation(square, forbidden=~np.eye(4, dtype=bool))[0] is None


def test_dp_triangles_run_the_way_the_polygon_does():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0.0]])  # counter-clockwise seen from +z
    triangles, max_angle, area = repair.minimum_weight_triangulation(square)
    normals = np.cross(square[triangles[:, 1]] - square[triangles[:, 0]], square[triangles[:, 2]] - square[triangles[:, 0]])
    assert (normals[:, 2] > 0).all() and max_angle == 0.0 and area == pytest.approx(1.0)


def test_dp_rejects_bad_points():
    with pytest.raises(ParameterError, match="points"):
        repair.minimum_weight_triangulation(np.zeros((2, 3)))


# ------------------------------------------------------------------------------------- inventory
def test_holes_lists_each_loop_with_its_edge_count_perimeter_and_planar_area():
    grid = mf.shapes.grid(10, 10, size=(1.0, 1.0))
    centre = grid.vertices[grid.faces].mean(axis=1)
    square = np.flatnonzero((np.abs(centre[:, 0] - 0.5) < 0.2) & (np.abs(centre[:, 1] - 0.5) < 0.2))
    holed = _without_faces(grid, square)
    found = repair.holes(holed)
    assert len(found) == 2
    border = [h for h in found if h.border]
    inner = [h for h in found if not h.border]
    assert len(border) == 1 and border[0].edges == 40 and border[0].perimeter == pytest.approx(4.0)
    assert border[0].area == pytest.approx(1.0)
    assert inner[0].edges == 16 and inner[0].perimeter == pytest.approx(1.6) and inner[0].area == pytest.approx(0.16)
    assert set(inner[0].to_dict()) >= {"edges", "perimeter", "area", "border"}


def test_closed_mesh_has_no_holes():
    assert repair.holes(mf.shapes.icosphere(2)) == []
    out, result = repair.fill_holes(mf.shapes.icosphere(2))
    assert result.holes == 0 and out.n_faces == 320


# ------------------------------------------------------------------------------------- filling
@pytest.mark.parametrize("fair,weights", [("C1", "cotan"), ("C1", "uniform"), ("C0", "inverse-length"), (None, "cotan")])
def test_planar_hole_patch_stays_planar_with_zero_dihedral(fair, weights):
    grid = mf.shapes.grid(16, 16, size=(2.0, 2.0))
    centre = grid.vertices[grid.faces].mean(axis=1)
    disk = np.flatnonzero(np.linalg.norm(centre[:, :2] - 1.0, axis=1) < 0.55)
    holed = _without_faces(grid, disk)
    out, result = repair.fill_holes(holed, fair=fair, weights=weights)
    assert result.holes_left == 0 and len(result.filled) == 1
    assert result.vertices_added > 0
    assert np.abs(out.vertices[:, 2]).max() < 1e-12
    assert result.max_dihedral < 1e-6
    assert (out.face_normals[result.patch_faces, 2] > 1 - 1e-12).all()  # the sheet's side, no fold
    assert mf.analyze(out).boundary_loops == 1  # only the border is left


def _sphere_hole():
    sphere = mf.shapes.icosphere(5)
    assert sphere.n_vertices == 10242
    return sphere, _without_faces(sphere, _cap(sphere, [0.3, 0.2, 0.9], 60))


def test_refined_patch_edges_match_the_rim_density_and_a_larger_alpha_gives_more_triangles():
    _, holed = _sphere_hole()
    out, result = repair.fill_holes(holed, fair=None)
    patch = out.faces[result.patch_faces]
    sides = np.sort(np.concatenate([patch[:, [0, 1]], patch[:, [1, 2]], patch[:, [2, 0]]]), axis=1)
    sides = np.unique(sides, axis=0)
    mean_patch = np.linalg.norm(out.vertices[sides[:, 0]] - out.vertices[sides[:, 1]], axis=1).mean()
    rim = repair.holes(holed)[0].vertices
    edges = holed.edges
    at_rim = np.isin(edges, rim).any(axis=1)
    sigma = np.array([holed.edge_lengths[at_rim & (edges == v).any(axis=1)].mean() for v in rim])
    assert 0.7 <= mean_patch / sigma.mean() <= 1.4
    denser, denser_result = repair.fill_holes(holed, fair=None, density=2.0)
    assert denser_result.faces_added > result.faces_added


def test_c1_cotangent_fairing_keeps_new_vertices_within_one_percent_of_the_sphere():
    _, holed = _sphere_hole()
    out, result = repair.fill_holes(holed)
    radius = np.linalg.norm(out.vertices[holed.n_vertices:], axis=1)
    assert result.vertices_added > 10
    assert np.abs(radius - 1).max() < 0.01
    topology = mf.analyze(out)
    assert topology.closed and topology.manifold and topology.oriented and topology.euler == 2


def test_fill_keeps_original_faces_first_and_unchanged():
    sphere = mf.shapes.icosphere(3)
    holed = _without_faces(sphere, _cap(sphere, [0, 0, 1], 30))
    out, result = repair.fill_holes(holed)
    assert np.array_equal(out.faces[:holed.n_faces], holed.faces)
    assert np.array_equal(out.vertices[:holed.n_vertices], holed.vertices)
    assert np.array_equal(result.patch_faces, np.arange(holed.n_faces, out.n_faces))
    assert holed.n_faces == sphere.n_faces - 30  # the input is not changed


def test_borders_of_open_surfaces_are_left_unless_asked():
    sheet = mf.shapes.grid(6, 6)
    out, result = repair.fill_holes(sheet)
    assert out is sheet and result.left_open == ((0, "border"),) and result.holes_left == 0
    capped, result = repair.fill_holes(sheet, holes="all")
    assert len(result.filled) == 1 and mf.analyze(capped).closed


def test_a_single_triangle_island_caps_to_a_closed_pillow_when_asked():
    triangle = mf.Mesh(np.eye(3), np.array([[0, 1, 2]]))
    assert repair.holes(triangle)[0].border
    out, result = repair.fill_holes(triangle, holes="all")
    assert result.left_open == () and out.faces.tolist() == [[0, 1, 2], [1, 0, 2]] and mf.analyze(out).closed


def test_selection_by_edge_count_diameter_index_and_predicate():
    sphere = mf.shapes.icosphere(3)
    holed = _without_faces(sphere, np.concatenate([_cap(sphere, [0, 0, 1], 6), _cap(sphere, [0, 0, -1], 40)]))
    found = repair.holes(holed)
    small = min(found, key=lambda h: h.edges)
    assert len(found) == 2
    for kwargs in ({"max_edges": small.edges}, {"max_diameter": small.diameter * 1.01}, {"holes": [small.index]},
                   {"holes": lambda h: h.edges == small.edges}):
        out, result = repair.fill_holes(holed, **kwargs)
        assert result.filled == (small.index,) and len(result.left_open) == 1
        assert result.left_open[0][1] == "not selected" and mf.analyze(out).boundary_loops == 1


def test_a_hole_with_an_island_inside_is_left_open_and_reported():
    sphere = mf.shapes.icosphere(3)
    island = mf.shapes.icosphere(1, radius=0.1)
    centre = sphere.vertices[sphere.faces].mean(axis=1)
    vertices = np.concatenate([sphere.vertices, island.vertices + [0, 0, 0.97]])  # in the hole's opening
    faces = np.concatenate([sphere.faces[centre[:, 2] < 0.8], island.faces + sphere.n_vertices])
    mesh, _ = repair.clean(mf.Mesh(vertices, faces))
    out, result = repair.fill_holes(mesh)
    assert result.left_open == ((0, "island"),) and result.holes_left == 1 and out is mesh
    far = mesh.copy_with(vertices=np.where(np.arange(mesh.n_vertices)[:, None] >= mesh.n_vertices - island.n_vertices,
                                           mesh.vertices + [0, 0, 3.0], mesh.vertices))
    assert repair.fill_holes(far)[1].left_open == ()  # an island far away does not matter


def test_hole_longer_than_the_dp_limit_is_split_and_still_closed(monkeypatch):
    from meshforge.repair import _holes

    monkeypatch.setattr(_holes, "DP_LIMIT", 12)
    sphere = mf.shapes.icosphere(4)
    holed = _without_faces(sphere, _cap(sphere, [0, 1, 0], 80))
    out, result = repair.fill_holes(holed)
    assert result.split == (0,) and result.holes_left == 0
    topology = mf.analyze(out)
    assert topology.closed and topology.manifold and topology.euler == 2


def test_polygon_mesh_holes_are_filled_with_triangles():
    capsule = mf.data.load("hole_capsule")
    assert len(repair.holes(capsule)) == 3
    out, result = repair.fill_holes(capsule)
    assert result.holes_left == 0 and len(result.filled) == 3
    assert (out.face_degrees[result.patch_faces] == 3).all()
    topology = mf.analyze(out)
    assert topology.closed and topology.manifold and topology.oriented


def test_attributes_are_carried_into_the_patch():
    sphere = mf.shapes.icosphere(3)
    holed = _without_faces(sphere, _cap(sphere, [1, 0, 0], 20))
    colour = np.clip(holed.vertices * 0.5 + 0.5, 0, 1)
    labelled = holed.copy_with(vertex_attributes={"color": colour},
                               face_attributes={"part": np.full(holed.n_faces, 7, np.int32)})
    out, result = repair.fill_holes(labelled)
    new = out.vertex_attributes["color"][holed.n_vertices:]
    assert new.shape == (result.vertices_added, 3)
    rim = colour[repair.holes(holed)[0].vertices]
    assert (new >= rim.min(axis=0) - 1e-12).all() and (new <= rim.max(axis=0) + 1e-12).all()
    assert (out.face_attributes["part"] == 7).all()


def test_non_manifold_input_raises_the_typed_error_naming_the_repair():
    two_fans = mf.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.0]]),
                       np.array([[0, 1, 2], [0, 3, 4]]))
    with pytest.raises(NonManifoldError, match="repair"):
        repair.fill_holes(two_fans)


@pytest.mark.parametrize("kwargs", [{"max_edges": 2}, {"max_diameter": -1.0}, {"fair": "C2"}, {"weights": "cot"},
                                    {"density": 0.0}, {"holes": "some"}, {"holes": [5]}])
def test_bad_parameters_raise_parameter_error_naming_them(kwargs):
    sphere = mf.shapes.icosphere(2)
    holed = _without_faces(sphere, _cap(sphere, [0, 0, 1], 5))
    with pytest.raises(ParameterError, match=next(iter(kwargs)) if "weights" not in kwargs else "weights"):
        repair.fill_holes(holed, **kwargs)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31 - 1), n_holes=st.integers(1, 4), shape=st.sampled_from(["sphere", "torus"]))
def test_punched_holes_fill_back_to_a_closed_manifold_with_the_same_euler_characteristic_and_no_crossings(seed, n_holes, shape):
    rng = np.random.default_rng(seed)
    mesh = mf.shapes.icosphere(2) if shape == "sphere" else mf.shapes.torus(n_major=24, n_minor=10)
    chi = mf.analyze(mesh).euler
    he = mesh.halfedges
    remove = []
    for v in rng.choice(mesh.n_vertices, n_holes, replace=False):
        remove.extend(he.vertex_faces(int(v)).tolist())
        if rng.random() < 0.5:  # a larger, irregular hole: the faces of a neighbour too
            remove.extend(he.vertex_faces(int(rng.choice(he.vertex_ring(int(v))))).tolist())
    holed = _without_faces(mesh, np.unique(remove))
    try:
        holed.halfedges
    except NonManifoldError:
        return  # holes touching at a vertex: not a manifold to start from
    assert mf.analyze(holed).boundary_loops >= 1
    out, result = repair.fill_holes(holed, holes="all")
    topology = mf.analyze(out)
    assert result.holes_left == 0
    assert topology.closed and topology.manifold and topology.oriented
    assert topology.euler == chi and topology.components == 1
    assert len(repair.self_intersections(out)) == 0  # the patches cross nothing


# ------------------------------------------------------------------------------------- real data
def test_plane_holes_all_27_holes_closed():
    mesh = mf.load(shared_mesh("plane_holes.obj"))
    assert len(repair.holes(mesh)) == 27
    out, result = repair.fill_holes(mesh)
    assert len(result.filled) == 27 and result.holes_left == 0
    topology = mf.analyze(out)
    assert topology.boundary_loops == 0 and topology.manifold and topology.oriented


def test_stanford_bunny_closed_with_euler_characteristic_two():
    mesh = mf.load(shared_mesh("stanford-bunny.obj"))
    out, result = repair.fill_holes(mesh)
    assert len(result.filled) == 5
    topology = mf.analyze(out)
    assert topology.closed and topology.manifold and topology.oriented and topology.euler == 2
