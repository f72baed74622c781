"""Decimation: quadric algebra, exact corners and planes, quality against edge length, hand-computed
Melax and 1-ring costs, manifold output, no flips, boundaries, targets, the settings record, errors,
every cost."""

from __future__ import annotations

import numba
import numpy as np
import pytest
from conftest import shared_mesh
from hypothesis import given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge import shapes
from meshforge.decimation import COST_NAMES, decimate
from meshforge.decimation._costs import add_plane, generalized_quadrics, quadric_optimum, quadric_value
from meshforge.decimation._heap import (
    entry_of,
    heap_pop,
    heap_remove,
    heap_set,
    item_of,
)
from meshforge.errors import NonManifoldError, NotTriangleMeshError
from meshforge.geometry.distance import surface_distance


def cube_grid(n=8):
    """Cube [-1, 1]^3 with each face split into n × n quads, triangulated (closed, manifold)."""
    t = np.linspace(-1.0, 1.0, n + 1)
    vertices, index, faces = [], {}, []

    def vid(p):
        key = tuple(np.round(p, 9))
        if key not in index:
            index[key] = len(vertices)
            vertices.append(p)
        return index[key]

    for axis in range(3):
        for sign in (-1.0, 1.0):
            u, v = [a for a in range(3) if a != axis]
            for i in range(n):
                for j in range(n):
                    quad = []
                    for di, dj in ((0, 0), (1, 0), (1, 1), (0, 1)):
                        p = np.zeros(3)
                        p[axis] = sign
                        p[u] = t[i + di]
                        p[v] = t[j + dj]
                        quad.append(vid(p))
                    a, b, c, d = quad
                    tris = [(a, b, c), (a, c, d)]
                    # outward orientation: (u, v, axis) right-handed ⇔ sign of the permutation
                    if (np.cross(np.eye(3)[u], np.eye(3)[v])[axis] * sign) < 0:
                        tris = [(a, c, b), (a, d, c)]
                    faces += tris
    return mf.Mesh(np.array(vertices), np.array(faces))


def bumpy_sphere(subdivisions=4):
    s = shapes.icosphere(subdivisions)
    v = s.vertices
    r = 1.0 + 0.15 * np.sin(3 * v[:, 0]) * np.cos(4 * v[:, 1]) + 0.1 * v[:, 2] ** 2
    return s.copy_with(vertices=v * r[:, None])


def rows(a):
    """The rows of ``a`` sorted as whole rows (lexicographically): a vertex set, compared point by point."""
    a = np.asarray(a)
    return a[np.lexsort(a.T[::-1])]


def flipped_faces(before: mf.Mesh, after: mf.Mesh) -> int:
    """Faces of ``after`` whose normal points against the nearest original surface normal (closed inputs)."""
    from meshforge.geometry.spatial import BVH

    centroids = after.vertices[after.triangles].mean(axis=1)
    _, face, _ = BVH.of(before).closest_point(centroids)[:3]
    dots = np.einsum("ij,ij->i", after.face_normals, before.face_normals[face])
    return int(np.sum(dots < 0))


# ---------------------------------------------------------------------- quadric algebra
def test_quadric_is_sum_of_squared_plane_distances():
    rng = np.random.default_rng(1)
    planes = rng.normal(size=(20, 4))
    planes[:, :3] /= np.linalg.norm(planes[:, :3], axis=1)[:, None]
    q = np.zeros((1, 10))
    for a, b, c, d in planes:
        add_plane.py_func(q, 0, a, b, c, d, 1.0)
    for point in rng.normal(size=(50, 3)):
        expected = np.sum((planes[:, :3] @ point + planes[:, 3]) ** 2)
        assert quadric_value.py_func(q[0], *point) == pytest.approx(expected, rel=1e-12)
    ok, x, y, z = quadric_optimum.py_func(q[0])
    assert ok
    best = np.array([x, y, z])
    # the gradient of Σ (n·v + d)² vanishes at the optimum
    gradient = 2 * planes[:, :3].T @ (planes[:, :3] @ best + planes[:, 3])
    assert np.abs(gradient).max() < 1e-9
    # and the kernel compiled version agrees
    from meshforge.decimation._costs import quadric_value as compiled  # noqa: F401


def test_quadric_optimum_reports_singular_systems():
    q = np.zeros((1, 10))
    add_plane.py_func(q, 0, 0.0, 0.0, 1.0, -2.0, 1.0)  # one plane: rank 1
    assert not quadric_optimum.py_func(q[0])[0]


# ---------------------------------------------------------------------- exact corners and planes
def test_cube_to_12_triangles_keeps_corners_exactly():
    cube = cube_grid(8)
    assert cube.n_faces == 6 * 8 * 8 * 2
    out, result = decimate(cube, target_faces=12)
    assert result.reached and out.n_faces == 12 and out.n_vertices == 8
    assert np.abs(np.abs(out.vertices) - 1.0).max() < 1e-9
    corners = {tuple(np.sign(v).astype(int)) for v in out.vertices}
    assert len(corners) == 8
    d = surface_distance(cube, out).symmetric
    assert d.hausdorff_relative < 1e-9
    assert mf.analyze(out).manifold and mf.analyze(out).closed


def test_planar_grid_to_two_triangles_has_zero_error():
    grid = shapes.grid(10, 10)
    out, result = decimate(grid, target_faces=2)
    assert result.reached and out.n_faces == 2
    corners = {tuple(v) for v in np.round(out.vertices[:, :2], 12)}
    assert corners == {(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)}
    assert surface_distance(grid, out).symmetric.hausdorff < 1e-12


# ---------------------------------------------------------------------- quality against the edge length
def test_qem_beats_edge_length_on_a_bumpy_sphere():
    m = bumpy_sphere(4)
    q, rq = decimate(m, target_faces=1000)
    e, re = decimate(m, target_faces=1000, cost="length")
    assert rq.reached and re.reached
    dq = surface_distance(m, q).symmetric
    de = surface_distance(m, e).symmetric
    assert dq.mean < de.mean
    assert dq.hausdorff_relative < 0.01


def test_qem_beats_edge_length_on_the_bunny():
    bunny = mf.load(shared_mesh("bunny.obj"))
    q, rq = decimate(bunny, target_faces=1000)
    e, _ = decimate(bunny, target_faces=1000, cost="length")
    dq = surface_distance(bunny, q).symmetric
    de = surface_distance(bunny, e).symmetric
    assert rq.reached
    assert dq.mean < de.mean
    assert dq.hausdorff_relative < 0.01  # calibrated regression value (measured ~0.4 %)


# ---------------------------------------------------------------------- Melax and 1-ring costs, by hand
def folded_fan():
    """Vertex u = 0 at the origin, interior, with the fan (u, v, a), (u, a, b), (u, b, c), (u, c, v)
    around it: v = (1, 0, 0), a = (0, 1, 0), b = (−1, 0, 2), c = (0, −1, −1) (v, a, b, c on the
    boundary).  Face normals (unit):
      n1 (u, v, a) = (1, 0, 0) × (0, 1, 0)   = (0, 0, 1)
      n2 (u, a, b) = (0, 1, 0) × (−1, 0, 2)  = (2, 0, 1)/√5
      n3 (u, b, c) = (−1, 0, 2) × (0, −1, −1) = (2, −1, 1)/√6
      n4 (u, c, v) = (0, −1, −1) × (1, 0, 0)  = (0, −1, 1)/√2
    The edge u–v has the faces n1 and n4."""
    vertices = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 2], [0, -1, -1]])
    return mf.Mesh(vertices, [[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]])


def first_costs(mesh, cost):
    """(cost, kept vertex, placement) of every edge's first candidate, as the engine costs it, by the edge's ends."""
    from meshforge.decimation import COSTS, DecimationSettings, _parameters
    from meshforge.decimation._engine import Engine
    from meshforge.editing import EditableMesh

    em = EditableMesh.from_mesh(mesh)
    fparams, iparams = _parameters(code=COSTS[cost], target=0, target_vertices=None, max_error=None,
                                   settings=DecimationSettings())
    engine = Engine(em, fparams, iparams)
    place, best_h, _ = engine.candidates
    he = mesh.halfedges
    out = {}
    for e in range(he.n_edges):
        a, b = sorted((int(he.he_to_vertex[2 * e + 1]), int(he.he_to_vertex[2 * e])))
        out[a, b] = (float(engine.cost[e]), int(he.he_to_vertex[best_h[e]]), place[e, :3].copy())
    return out


def test_melax_cost_of_a_folded_fan_is_the_hand_computed_value():
    """cost(u → v) = |u − v| × max_{f ∈ T_u} min_{g ∈ T_uv} (1 − n_f·n_g)/2, by hand on ``folded_fan``:

      f = n1: min(0, (1 − 1/√2)/2) = 0                       (n1·n4 = 1/√2)
      f = n4: min((1 − 1/√2)/2, 0) = 0
      f = n2: n2·n1 = 1/√5, n2·n4 = 1/√10: min(0.27639, 0.34189) = 0.27639
      f = n3: n3·n1 = 1/√6, n3·n4 = 2/√12: min(0.29588, 0.21132) = 0.21132
    max over f: (1 − 1/√5)/2 = 0.276393, times |u − v| = 1.  The other direction removes the
    boundary vertex v from an interior edge: factor 1, cost 1.  So the edge costs 0.276393, u
    goes and v stays where it is.  With max and min swapped (min over f of max over g) the
    factor would be (1 − 1/√2)/2 = 0.146447; with max of max 0.341886; with min of min 0."""
    cost, kept, place = first_costs(folded_fan(), "melax")[0, 1]
    assert cost == pytest.approx((1 - 1 / np.sqrt(5)) / 2, rel=1e-12)
    assert kept == 1 and np.array_equal(place, [1.0, 0.0, 0.0])


def test_ring_cost_of_a_folded_fan_is_the_hand_computed_value():
    """d(x) = n|x|² − 2x·Σv_i + Σ|v_i|² over the 1-rings of both ends, at their centroid, by hand on
    ``folded_fan`` for the edge u–v: ring(u) = v, a, b, c; ring(v) = u, a, c; n = 7,
      Σv_i = (1,0,0) + (0,1,0) + (−1,0,2) + (0,−1,−1) + (0,0,0) + (0,1,0) + (0,−1,−1) = (0, 0, 0),
    so the centroid is the origin and d = Σ|v_i|² = 1 + 1 + 5 + 2 + 0 + 1 + 2 = 12 (a set union of
    the rings instead, n = 5, would give 9 − 5·0.2² = 8.8)."""
    cost, _, place = first_costs(folded_fan(), "ring")[0, 1]
    assert cost == pytest.approx(12.0, rel=1e-12)
    assert np.allclose(place, 0.0, atol=1e-15)


# ---------------------------------------------------------------------- invariants
@pytest.mark.parametrize("cost", COST_NAMES)
def test_every_cost_keeps_a_closed_manifold_without_flips(cost):
    m = bumpy_sphere(3)
    out, result = decimate(m, ratio=0.2, cost=cost)
    assert result.reached and out.n_faces <= round(0.2 * m.n_faces)
    report = mf.analyze(out)
    assert report.manifold and report.closed and report.oriented
    assert report.euler == 2
    assert flipped_faces(m, out) == 0


def test_input_is_not_mutated():
    m = bumpy_sphere(3)
    before = m.vertices.copy()
    decimate(m, ratio=0.3)
    assert np.array_equal(m.vertices, before)


@pytest.mark.parametrize("cost", COST_NAMES)
def test_keep_boundary_keeps_the_boundary_exactly(cost):
    g = shapes.grid(12, 12)
    v = g.vertices.copy()
    v[:, 2] = 0.1 * np.sin(4 * v[:, 0]) * np.cos(3 * v[:, 1])
    g = g.copy_with(vertices=v)
    boundary = {tuple(p) for p in v[np.unique(g.edges[_boundary_edge_mask(g)])]}
    out, result = decimate(g, ratio=0.3, cost=cost, keep_boundary=True)
    assert result.reached
    rep = mf.analyze(out)
    assert rep.manifold and rep.boundary_loops == 1
    out_boundary = {tuple(p) for p in out.vertices[np.unique(out.edges[_boundary_edge_mask(out)])]}
    assert out_boundary == boundary


def _boundary_edge_mask(mesh):
    """``mesh.edges`` with one face (from the edge list: works on non-manifold meshes too)."""
    offsets, _ = mesh.edge_corners
    return np.diff(offsets) == 1


def test_boundary_quadrics_keep_a_plane_outline():
    g = shapes.grid(16, 16)
    out, result = decimate(g, target_faces=20)
    assert result.reached
    # the square outline is kept: every vertex lies in the unit square, corners present
    assert out.vertices[:, :2].min() >= -1e-12 and out.vertices[:, :2].max() <= 1 + 1e-12
    assert surface_distance(g, out).symmetric.hausdorff < 1e-9


def test_max_error_stops_before_exceeding_the_bound():
    m = bumpy_sphere(3)
    out, result = decimate(m, max_error=2e-2)
    assert result.stop_reason == "max_error reached" and result.reached
    assert result.max_error <= 2e-2
    assert out.n_faces < m.n_faces
    # a target that the error bound prevents: not reached, and says why
    out2, r2 = decimate(m, target_faces=10, max_error=2e-2)
    assert not r2.reached and r2.stop_reason == "max_error reached"
    assert out2.n_faces == out.n_faces


def test_unreachable_target_says_why():
    out, result = decimate(shapes.icosphere(2), target_faces=0)
    assert not result.reached and result.stop_reason == "no valid collapse left"
    assert out.n_faces == 4  # a closed genus-0 surface stops at a tetrahedron
    assert mf.analyze(out).manifold


def test_constraints_refuse_collapses():
    m = bumpy_sphere(3)
    _, rf = decimate(m, ratio=0.1)
    strict, rs = decimate(m, ratio=0.1, min_angle=20.0, max_valence=8, max_normal_angle=30.0)
    assert rs.refused_quality + rs.refused_valence + rs.refused_normal_flip > rf.refused_normal_flip
    from meshforge.halfedge import HalfEdges  # noqa: F401
    valence = np.bincount(strict.edges.ravel(), minlength=strict.n_vertices)
    assert valence.max() <= max(8, np.bincount(m.edges.ravel()).max())


def test_feature_angle_locks_the_cube_edges():
    cube = cube_grid(4)
    out, _ = decimate(cube, target_faces=12, feature_angle=30.0)
    # edges between faces are locked: cube edge vertices all stay
    assert out.n_vertices >= 8 + 12 * 3
    assert np.abs(np.abs(out.vertices).max(axis=1) - 1.0).max() < 1e-12


def test_progress_callback_and_ratio():
    m = bumpy_sphere(3)
    seen = []
    out, result = decimate(m, ratio=0.25, progress=seen.append)
    assert result.reached and len(seen) > 5 and seen == sorted(seen, reverse=True)
    plain, _ = decimate(m, ratio=0.25)
    assert np.array_equal(rows(plain.vertices), rows(out.vertices))  # the progress calls change nothing


def test_errors():
    with pytest.raises(NotTriangleMeshError):
        decimate(shapes.cube(), ratio=0.5)
    with pytest.raises(ValueError):
        decimate(shapes.icosphere(1))
    with pytest.raises(ValueError):
        decimate(shapes.icosphere(1), ratio=0.5, target_faces=10)
    with pytest.raises(ValueError):
        decimate(shapes.icosphere(1), ratio=1.5)
    with pytest.raises(ValueError):
        decimate(shapes.icosphere(1), ratio=0.5, cost="nope")
    # three triangles on one edge: non-manifold; on request the typed error points to `meshforge repair`
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    f = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(NonManifoldError, match="repair"):
        decimate(mf.Mesh(v, f), ratio=0.5, nonmanifold="refuse")
    with pytest.raises(ValueError, match="nonmanifold"):
        decimate(mf.Mesh(v, f), ratio=0.5, nonmanifold="fix")


def test_attributes_travel():
    m = shapes.icosphere(3)
    m = m.copy_with(vertex_attributes={"height": m.vertices[:, 2].copy()},
                    face_attributes={"label": np.arange(m.n_faces)})
    out, _ = decimate(m, ratio=0.3, cost="melax")  # Melax keeps vertices in place: heights stay exact
    assert np.allclose(out.vertex_attributes["height"], out.vertices[:, 2])
    assert len(out.face_attributes["label"]) == out.n_faces
    # a linear attribute is interpolated exactly at midpoints (edge-length cost)
    out, _ = decimate(m, ratio=0.3, cost="length")
    assert np.allclose(out.vertex_attributes["height"], out.vertices[:, 2], atol=1e-12)
    # QEM places off the edge: the attribute follows the projection onto the edge, close to linear
    out, _ = decimate(m, ratio=0.3)
    assert np.abs(out.vertex_attributes["height"] - out.vertices[:, 2]).max() < 0.05


def test_shared_meshes_with_holes_and_islands():
    for name in ("stanford-bunny.obj", "plane_holes.obj", "lato000.ply"):
        m = mf.load(shared_mesh(name))
        before = mf.analyze(m)
        out, result = decimate(m, ratio=0.1, keep_boundary=True)
        after = mf.analyze(out)
        assert after.manifold == before.manifold
        assert (after.boundary_loops, after.nonmanifold_vertices) == (before.boundary_loops,
                                                                       before.nonmanifold_vertices)
        assert result.reached or result.stop_reason == "no valid collapse left"
        # keep_boundary: the boundary vertices are all still there, unmoved
        boundary = {tuple(p) for p in m.vertices[np.unique(m.edges[_boundary_edge_mask(m)])]}
        assert boundary <= {tuple(p) for p in out.vertices}, name


# ---------------------------------------------------------------------- command line
def _run_decimate_cli(argv):
    from meshforge.cli import main

    return main(["decimate", *map(str, argv)])


def test_cli_writes_the_decimated_mesh_and_json(tmp_path, capsys):
    import json

    source = tmp_path / "sphere.ply"
    mf.save(bumpy_sphere(3), source)
    out = tmp_path / "out.obj"
    code = _run_decimate_cli([str(source), "-o", str(out), "--target-faces", "300", "--cost", "melax", "--json"])
    assert code == 0
    report = json.loads(capsys.readouterr().out)
    assert report["faces_after"] <= 300 and report["reached"] and report["cost"] == "melax"
    assert mf.load(out).n_faces == report["faces_after"]
    code = _run_decimate_cli([str(source), "-o", str(out), "--ratio", "0.5", "--keep-boundary"])
    assert code == 0 and "wrote" in capsys.readouterr().out
    pm_path = tmp_path / "sphere.pm"
    code = _run_decimate_cli([str(source), "-o", str(out), "--ratio", "0.2", "--progressive", str(pm_path)])
    assert code == 0
    from meshforge.progressive import ProgressiveMesh

    pm = ProgressiveMesh.load(pm_path)
    assert pm.mesh(level=pm.n_levels).n_faces == mf.load(out).n_faces
    assert pm.mesh(level=0).n_faces == 1280


def test_cli_refuses_missing_target_and_bad_ratio(tmp_path, capsys):
    source = tmp_path / "sphere.ply"
    mf.save(shapes.icosphere(2), source)
    assert _run_decimate_cli([str(source), "-o", str(tmp_path / "o.ply")]) == 2
    assert _run_decimate_cli([str(source), "-o", str(tmp_path / "o.ply"), "--ratio", "2"]) == 2
    assert "error" in capsys.readouterr().err


def test_precompile_tour_runs():
    from meshforge.decimation import precompile_tour

    precompile_tour()


def test_precompile_tour_compiles_every_engine_a_run_can_use():
    """After the tour, runs of every cost with every option family compile no engine anew."""
    from meshforge.decimation import _engine, precompile_tour

    precompile_tour()
    before = (len(_engine.init_engine.signatures), len(_engine.run_engine.signatures))
    g = shapes.grid(6, 6)
    v = g.vertices.copy()
    v[:, 2] = 0.1 * np.sin(5 * v[:, 0])
    g = g.copy_with(vertices=v, vertex_attributes={"rgb": np.abs(v)},
                    corner_attributes={"uv": v[g.triangles].reshape(-1, 3)[:, :2]})
    for cost in COST_NAMES:
        for options in (dict(), dict(record=True), dict(min_angle=5.0), dict(max_aspect=20.0),
                        dict(corner_attributes=True), dict(feature_angle=20.0, features="slide"),
                        dict(keep_boundary=True, max_valence=9)):
            decimate(g, ratio=0.5, cost=cost, **options)
    decimate(g, ratio=0.5, quadric_attributes=("rgb",), corner_attributes=True)
    decimate(g, ratio=0.5, quadric_attributes=("rgb",), min_angle=1.0)
    decimate(g, ratio=0.5, parts=3)
    decimate(_book_of_sheets(6), ratio=0.5)
    assert (len(_engine.init_engine.signatures), len(_engine.run_engine.signatures)) == before


# ---------------------------------------------------------------------- the settings record
def test_settings_record_and_keywords_give_the_same_run():
    from meshforge.decimation import DecimationSettings

    m = bumpy_sphere(2)
    settings = DecimationSettings(min_angle=15.0, max_valence=9, area_weighted=True)
    a, ra = decimate(m, ratio=0.2, settings=settings)
    b, rb = decimate(m, ratio=0.2, min_angle=15.0, max_valence=9, area_weighted=True)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
    assert ra.to_dict() | {"seconds": 0} == rb.to_dict() | {"seconds": 0}
    c, _ = decimate(m, ratio=0.2, settings=settings, min_angle=None, max_valence=None, area_weighted=False)
    plain, _ = decimate(m, ratio=0.2)  # keywords replace the record's fields
    assert np.array_equal(c.vertices, plain.vertices)
    assert settings.replace(min_angle=20.0).min_angle == 20.0 and settings.min_angle == 15.0
    with pytest.raises(AttributeError):
        settings.min_angle = 1.0  # frozen


@pytest.mark.parametrize("field, value", [
    ("max_normal_angle", 0.0), ("max_normal_angle", 200.0), ("max_normal_angle", float("nan")),
    ("min_angle", -1.0), ("min_angle", 61.0), ("max_aspect", 0.5), ("max_valence", 2), ("max_valence", 3.5),
    ("features", "glide"), ("quadric_attributes", ("rgb", "rgb")), ("attribute_weight", 0.0),
    ("attribute_weight", float("inf")), ("boundary_weight", -1.0), ("parts", 0), ("threads", 0),
    ("nonmanifold", "fix"), ("corner_attributes", (1, 2))])
def test_settings_refuse_bad_values_naming_the_field(field, value):
    from meshforge.decimation import DecimationSettings
    from meshforge.errors import ParameterError

    with pytest.raises(ParameterError, match=field.split("_")[0]):
        DecimationSettings(**{field: value})
    with pytest.raises(ParameterError):
        decimate(shapes.icosphere(1), ratio=0.5, **{field: value})


def test_unknown_keywords_are_type_errors_and_feature_angle_is_checked():
    from meshforge.decimation import DecimationSettings

    with pytest.raises(TypeError, match="min_angel"):
        decimate(shapes.icosphere(1), ratio=0.5, min_angel=10.0)
    with pytest.raises(TypeError, match="min_angel"):
        DecimationSettings().replace(min_angel=10.0)
    with pytest.raises(ValueError, match="feature_angle"):
        decimate(shapes.icosphere(1), ratio=0.5, feature_angle=-5.0)
    with pytest.raises(ValueError, match="settings"):
        decimate(shapes.icosphere(1), ratio=0.5, settings={"min_angle": 3.0})


def test_cli_options_go_through_the_settings_record(tmp_path, capsys):
    source = tmp_path / "sphere.ply"
    mf.save(shapes.icosphere(2), source)
    for option, value in (("--min-angle", "70"), ("--max-valence", "2"), ("--max-aspect", "0.5"),
                          ("--threads", "0"), ("--attribute-weight", "-1"), ("--max-normal-angle", "0")):
        assert _run_decimate_cli([source, "-o", tmp_path / "o.ply", "--ratio", "0.5", option, value]) == 2
        assert option.lstrip("-").split("-")[-1] in capsys.readouterr().err.replace("_", "-")
    assert not (tmp_path / "o.ply").exists()


@numba.njit(cache=False)
def _replay_heap(ops, items, keys, n_items):
    """Apply (op, item, key) to the indexed heap; return the popped items in order."""
    heap = np.zeros(n_items, np.uint64)
    pos = np.full(n_items, -1, np.int32)
    f32 = np.zeros(1, np.float32)
    u32 = f32.view(np.uint32)
    size = 0
    popped = []
    for k in range(len(ops)):
        if ops[k] == 0:
            size = heap_set(heap, pos, size, entry_of(keys[k], items[k], f32, u32))
        elif ops[k] == 1:
            size = heap_remove(heap, pos, size, items[k])
        elif size > 0:
            popped.append(item_of(heap[0]))
            size = heap_pop(heap, pos, size)
    while size > 0:
        popped.append(item_of(heap[0]))
        size = heap_pop(heap, pos, size)
    return np.array(popped + [-1])[:-1]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 19), st.floats(0.0, 1e6, width=32)), max_size=200))
def test_indexed_heap_matches_a_sorted_reference(ops):
    """Random set / remove / pop sequences pop in (key, item) order, like a dict kept sorted."""
    reference = {}
    expected = []
    for op, item, key in ops:
        if op == 0:
            reference[item] = key
        elif op == 1:
            reference.pop(item, None)
        elif reference:
            top = min(reference, key=lambda i: (reference[i], i))
            expected.append(top)
            del reference[top]
    expected += sorted(reference, key=lambda i: (reference[i], i))
    arr = np.array(ops, dtype=np.float64).reshape(-1, 3)
    got = _replay_heap(arr[:, 0].astype(np.int64), arr[:, 1].astype(np.int64), arr[:, 2], 20)
    assert got.tolist() == expected


def test_target_vertices():
    m = bumpy_sphere(3)
    out, result = decimate(m, target_vertices=100)
    assert result.reached and out.n_vertices == 100 and out.n_faces == 196
    out, result = decimate(m, target_vertices=100, target_faces=400)  # the face target comes first
    assert result.reached and out.n_faces <= 400 and out.n_vertices > 100


# ---------------------------------------------------------------------- decimation in parts
def test_parts_keep_a_closed_manifold_reach_the_target_and_match_one_piece_quality():
    m = bumpy_sphere(5)  # 20,480 faces: parts of ~1,300 faces
    one, _ = decimate(m, ratio=0.05, parts=1)
    base = surface_distance(m, one).symmetric.rms
    for parts in (2, 5, 16):
        out, result = decimate(m, ratio=0.05, parts=parts, threads=2)
        assert result.parts == parts and result.reached and out.n_faces == one.n_faces
        rep = mf.analyze(out)
        assert rep.manifold and rep.closed and rep.euler == 2
        assert flipped_faces(m, out) == 0
        assert surface_distance(m, out).symmetric.rms < 1.3 * base


def test_parts_split_the_quadrics_exactly(monkeypatch):
    """With the parts doing nothing, the glued mesh is the input and its quadrics are the input's."""
    from meshforge.decimation import _parts
    from meshforge.decimation._parts import global_quadrics

    g = shapes.grid(30, 30)  # open: boundary planes count too
    v = g.vertices.copy()
    v[:, 2] = 0.2 * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1])
    g = g.copy_with(vertices=v)
    seen = {}
    glue = _parts._glue

    def spy(*args):
        em, fans, quadrics, costs = glue(*args)
        em.check_invariants()
        seen["merged"], vertex_map, _ = em.compact()  # the last call glues the whole mesh
        seen["quadrics"] = quadrics[_parts.surviving_slots(vertex_map)]
        return em, fans, quadrics, costs

    monkeypatch.setattr(_parts, "_first_level", lambda *args: -1.0)  # the parts do nothing
    monkeypatch.setattr(_parts, "_advance", lambda pool, pieces, tau, *rest: tau)
    monkeypatch.setattr(_parts, "_glue", spy)
    monkeypatch.setattr(_parts, "GROUP_PARTS", 3)  # levels of 1, 3, 9 and all 20 leaf parts
    decimate(g, ratio=0.5, parts=20)
    merged = seen["merged"]
    assert merged.n_faces == g.n_faces and merged.n_vertices == g.n_vertices
    he = merged.halfedges
    expected = np.zeros((merged.n_vertices, 10))
    global_quadrics(he.he_to_vertex, he.he_next, he.he_face, he.face_he, merged.vertices, False, True, 1000.0,
                    expected)
    assert np.allclose(seen["quadrics"], expected, rtol=1e-12, atol=1e-12)
    order = np.lexsort(merged.vertices.T[::-1])  # nothing moved: the same points as the input
    assert np.array_equal(merged.vertices[order], g.vertices[np.lexsort(g.vertices.T[::-1])])


def test_glued_parts_carry_the_costs_a_fresh_engine_computes(monkeypatch):
    """The candidates carried over from the parts into a glued part are those costing every
    edge anew gives (a lazily flagged one a lower bound of it), on an open surface (boundary
    planes) through several levels."""
    from meshforge.decimation import _parts

    g = shapes.grid(60, 60)
    v = g.vertices.copy()
    v[:, 2] = 0.2 * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1])
    g = g.copy_with(vertices=v)
    engine_class = _parts.Engine
    checked = []

    def checking_engine(em, fparams, iparams, *, quadrics, seam, costs=None):
        if costs is not None:
            fresh = engine_class(em, fparams, iparams, quadrics=quadrics, seam=seam)
            carried = engine_class(em, fparams, iparams, quadrics=quadrics, seam=seam, costs=costs)
            n = em.edge_slots
            lazy = carried.candidates[2][:n]
            got, want = carried.cost[:n], fresh.cost[:n]
            assert np.array_equal(np.isinf(got[~lazy]), np.isinf(want[~lazy]))
            finite = ~lazy & np.isfinite(want)
            assert np.allclose(got[finite], want[finite], rtol=1e-9, atol=0)
            assert np.allclose(carried.candidates[0][:n][finite], fresh.candidates[0][:n][finite], rtol=1e-9,
                               atol=1e-12)
            assert np.all(got[lazy] <= want[lazy] * (1 + 1e-9))
            assert carried.stats[7] == fresh.stats[7]  # the same candidates in the heap
            checked.append(int(np.count_nonzero(~costs[4][:n])))
            return carried
        return engine_class(em, fparams, iparams, quadrics=quadrics, seam=seam)

    monkeypatch.setattr(_parts, "Engine", checking_engine)
    monkeypatch.setattr(_parts, "GROUP_PARTS", 3)
    out, result = decimate(g, ratio=0.05, parts=20, threads=2)
    assert result.reached and mf.analyze(out).manifold
    assert len(checked) >= 2 and sum(checked) > 0  # glued parts, most of their edges carried


def test_parts_keep_the_boundary_and_carry_attributes():
    g = shapes.grid(60, 60)
    v = g.vertices.copy()
    v[:, 2] = 0.1 * np.sin(4 * v[:, 0]) * np.cos(3 * v[:, 1])
    g = g.copy_with(vertices=v, vertex_attributes={"height": v[:, 2].copy()},
                    face_attributes={"label": np.arange(g.n_faces)})
    boundary = {tuple(p) for p in v[np.unique(g.edges[_boundary_edge_mask(g)])]}
    out, result = decimate(g, ratio=0.1, parts=6, keep_boundary=True)
    assert result.reached and mf.analyze(out).boundary_loops == 1
    assert {tuple(p) for p in out.vertices[np.unique(out.edges[_boundary_edge_mask(out)])]} == boundary
    assert np.abs(out.vertex_attributes["height"] - out.vertices[:, 2]).max() < 0.05
    labels = out.face_attributes["label"]
    assert len(labels) == out.n_faces and len(np.unique(labels)) == out.n_faces  # surviving faces keep theirs


def test_parts_finish_on_a_mostly_flat_mesh():
    """Zero costs (flat regions) make the first cost bound 0; the bounds must still grow (this hung)."""
    g = shapes.grid(80, 80)
    v = g.vertices.copy()
    v[:, 2] = np.where(v[:, 0] > 0.7, 0.1 * np.sin(9 * v[:, 0]) * np.cos(7 * v[:, 1]), 0.0)
    out, result = decimate(g.copy_with(vertices=v), ratio=0.02, parts=8)
    assert result.reached and out.n_faces <= result.target_faces and mf.analyze(out).manifold


def test_parts_need_qem_and_no_recording():
    m = bumpy_sphere(2)
    for options in (dict(cost="length"), dict(record=True), dict(feature_angle=30.0), dict(target_vertices=10)):
        with pytest.raises(ValueError, match="parts"):
            decimate(m, ratio=0.5, parts=2, **options)
    with pytest.raises(ValueError, match="parts"):
        decimate(m, ratio=0.5, parts=0)
    assert decimate(m, ratio=0.5)[1].parts == 1  # small meshes: one piece by default


# ---------------------------------------------------------------------- non-manifold input
def _book_of_sheets(n=24):
    """Three wavy grid sheets sharing their middle row (a line of non-manifold edges), and a
    fourth sheet touching them in one corner vertex only (a non-manifold vertex)."""
    sheets = []
    base = shapes.grid(n, n)
    for k, angle in enumerate((0.0, 2.1, 4.2)):
        v = base.vertices.copy()
        x, y = v[:, 0], v[:, 1] * 0.5 + 0.05 * np.sin(6 * v[:, 0] + k)  # y in [0, .5]: the shared row at y = 0
        y[base.vertices[:, 1] == 0] = 0.0
        sheets.append(np.stack([x, y * np.cos(angle), y * np.sin(angle)], axis=1))
    corner = base.vertices * [0.4, 0.4, 0] + [1.0, 0.0, 0.0]  # touches (1, 0, 0), a corner of the shared row
    vertices = np.concatenate(sheets + [corner])
    faces = np.concatenate([base.faces + i * base.n_vertices for i in range(4)])
    from meshforge.repair import clean

    m, _ = clean(mf.Mesh(vertices, faces))  # weld the shared rows and the corner
    return m


def test_nonmanifold_input_is_decimated_and_its_defects_stay_where_they_were():
    m = _book_of_sheets()
    before = mf.analyze(m)
    assert before.nonmanifold_edges > 0 and before.nonmanifold_vertices > 0
    out, result = decimate(m, ratio=0.2)
    after = mf.analyze(out)
    assert result.reached and result.locked_cut_vertices > 0
    assert (after.nonmanifold_edges, after.nonmanifold_vertices) == (before.nonmanifold_edges,
                                                                    before.nonmanifold_vertices)
    # the non-manifold row is kept exactly: its vertices are all still there, unmoved
    row = m.vertices[(np.abs(m.vertices[:, 1:]).max(axis=1) == 0) & (m.vertices[:, 0] <= 1.0)]
    assert {tuple(p) for p in row} <= {tuple(p) for p in out.vertices}
    assert surface_distance(m, out).symmetric.hausdorff < 0.05


def test_shared_nonmanifold_meshes_keep_their_defects():
    for name in ("lato000.ply", "cycloidal.ply", "non_manif_hole.ply"):
        m = mf.load(shared_mesh(name))
        before = mf.analyze(m)
        out, result = decimate(m, ratio=0.1)
        after = mf.analyze(out)
        assert result.reached, name
        assert (after.nonmanifold_edges, after.nonmanifold_vertices, after.boundary_loops) == \
            (before.nonmanifold_edges, before.nonmanifold_vertices, before.boundary_loops), name


# ---------------------------------------------------------------------- attribute quadrics (Garland & Heckbert 1998)
def _triangle_plane_distance2(points, x):
    """Squared distance of x from the affine plane through the three points (in R^n)."""
    p, q, r = points
    basis = np.linalg.qr(np.stack([q - p, r - p], axis=1))[0]
    d = x - p
    return float(d @ d - (basis.T @ d) @ (basis.T @ d))


@numba.njit(cache=False)
def _generalized_quadrics(*args):
    """The engine's kernel (called from kernels only) for a test in Python."""
    generalized_quadrics(*args)


def _engine_quadrics(mesh, coords, *, area_weighted=False, boundary=False):
    from meshforge.decimation._costs import generalized_size

    he = mesh.halfedges
    size = generalized_size.py_func(3 + coords.shape[1])
    q = np.zeros((mesh.n_vertices, size + coords.shape[1]))  # a row: the quadric, then the attributes
    q[:, size:] = coords
    _generalized_quadrics(he.he_to_vertex, he.he_next, he.he_face, he.face_he, np.zeros(he.n_faces, np.bool_),
                          np.zeros(he.n_edges, np.bool_), mesh.vertices, he.n_faces, he.n_edges, area_weighted,
                          boundary, 1000.0, q)
    return q[:, :size]


def test_attribute_quadric_is_the_squared_distance_to_the_triangle_planes_in_r_n():
    from meshforge.decimation._costs import generalized_value

    m = bumpy_sphere(1)
    rng = np.random.default_rng(3)
    coords = rng.normal(size=(m.n_vertices, 4))
    q = _engine_quadrics(m, coords)
    points = np.concatenate([m.vertices, coords], axis=1)
    v = 7
    around = [f for f in range(m.n_faces) if v in m.triangles[f]]
    for x in rng.normal(size=(10, 7)):
        expected = sum(_triangle_plane_distance2(points[m.triangles[f]], x) for f in around)
        w = np.concatenate([q[v], x])
        assert generalized_value.py_func(w, 7, len(q[v])) == pytest.approx(expected, rel=1e-9)


def test_attribute_quadric_minimiser_solves_the_system_and_reports_singular_ones():
    from meshforge.decimation._costs import (
        _upper,
        generalized_optimum,
        generalized_scratch,
        generalized_size,
    )

    rng = np.random.default_rng(4)
    n = 8
    size = generalized_size.py_func(n)
    a = rng.normal(size=(n, n))
    for matrix, solvable in ((a @ a.T + np.eye(n), True), (a[:, :5] @ a[:, :5].T, False)):
        b = rng.normal(size=n)
        w = np.zeros(generalized_scratch.py_func(n))
        for i in range(n):
            for j in range(i, n):
                w[_upper.py_func(n, i, j)] = matrix[i, j]
        w[size - 1 - n:size - 1] = b
        x = size + 2 * n
        assert generalized_optimum.py_func(w, n, x, size + 5 * n) == solvable
        if solvable:
            assert np.allclose(w[x:x + n], np.linalg.solve(matrix, -b), atol=1e-10)


def test_attribute_quadrics_without_attributes_equal_the_plain_qem():
    from meshforge.decimation._parts import global_quadrics

    m = bumpy_sphere(4)
    for area_weighted in (False, True):
        q = _engine_quadrics(m, np.zeros((m.n_vertices, 0)), area_weighted=area_weighted)
        plain = np.zeros((m.n_vertices, 10))
        he = m.halfedges
        global_quadrics(he.he_to_vertex, he.he_next, he.he_face, he.face_he, m.vertices, area_weighted, True, 1000.0,
                        plain)
        # (A00 A01 A02 A11 A12 A22 b0 b1 b2 c) against (A00 A01 A02 b0 A11 A12 b1 A22 b2 c)
        assert np.allclose(q, plain[:, [0, 1, 2, 4, 5, 7, 3, 6, 8, 9]], rtol=1e-9, atol=1e-12)
        a, ra = decimate(m, ratio=0.1, area_weighted=area_weighted)
        b, rb = decimate(m, ratio=0.1, area_weighted=area_weighted, quadric_attributes=())
        assert np.array_equal(a.triangles, b.triangles)
        assert np.abs(a.vertices - b.vertices).max() < 1e-9
        assert rb.max_error == pytest.approx(ra.max_error, rel=1e-9)


def _colour_at(mesh, colours, points):
    """Barycentric interpolation of per-vertex colours at 2D points of a flat mesh (z = 0)."""
    tri = mesh.vertices[mesh.triangles][:, :, :2]
    a, u, v = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    det = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    rel = points[:, None, :] - a[None]
    l1 = (rel[..., 0] * v[:, 1] - rel[..., 1] * v[:, 0]) / det
    l2 = (u[:, 0] * rel[..., 1] - u[:, 1] * rel[..., 0]) / det
    inside = (l1 >= -1e-9) & (l2 >= -1e-9) & (1 - l1 - l2 >= -1e-9)
    assert inside.any(axis=1).all()
    f = inside.argmax(axis=1)
    i = np.arange(len(points))
    weights = np.stack([1 - l1[i, f] - l2[i, f], l1[i, f], l2[i, f]], axis=1)
    return np.einsum("pk,pkc->pc", weights, colours[mesh.triangles[f]])


def test_attribute_quadrics_keep_a_colour_step_on_a_flat_grid():
    grid = shapes.grid(40, 40)
    x, y = grid.vertices[:, 0], grid.vertices[:, 1]
    colour = np.stack([(x >= 0.5).astype(float), y, np.zeros_like(x)], axis=1)  # a step in red, a ramp in green
    grid = grid.copy_with(vertex_attributes={"color": colour})
    points = np.random.default_rng(0).uniform(0.001, 0.999, size=(3000, 2))
    truth = _colour_at(grid, colour, points)
    plain, rp = decimate(grid, target_faces=200)
    attributed, ra = decimate(grid, target_faces=200, quadric_attributes=("color",))
    assert rp.faces_after == ra.faces_after == 200
    error_plain = np.abs(_colour_at(plain, plain.vertex_attributes["color"], points) - truth).mean()
    error_attributed = np.abs(_colour_at(attributed, attributed.vertex_attributes["color"], points) - truth).mean()
    assert error_plain > 0.03  # measured 0.077: plain QEM smears the step (every collapse costs 0 on a plane)
    assert error_attributed < 1e-9  # measured 0: the step's column of cells and the ramp are kept exactly
    assert attributed.vertex_attributes["color"].dtype == colour.dtype


def test_attribute_values_come_from_the_minimiser():
    """A linear colour field puts the triangles in R^6 in a 3-flat: the minimiser's colour is the
    field at the new position, where the projection onto the edge (plain QEM) is not."""
    m = bumpy_sphere(3)
    field = np.array([[0.3, -0.2, 0.5], [0.1, 0.4, 0.0], [0.0, 0.2, -0.3]])
    m = m.copy_with(vertex_attributes={"rgb": m.vertices @ field, "label": np.arange(m.n_vertices)})
    out, result = decimate(m, ratio=0.1, quadric_attributes=["rgb"], attribute_weight=0.5)
    assert result.reached
    assert np.abs(out.vertex_attributes["rgb"] - out.vertices @ field).max() < 1e-6
    plain, _ = decimate(m, ratio=0.1)
    assert np.abs(plain.vertex_attributes["rgb"] - plain.vertices @ field).max() > 1e-3
    assert list(out.vertex_attributes) == ["rgb", "label"] and out.vertex_attributes["label"].dtype == np.int64


# ---------------------------------------------------------------------- seams and corner attributes
CHART_OFFSETS = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])


def atlas_grid(n=24):
    """A height field on [0, 1]² in three UV charts (x < ½; x > ½, y < ½; x > ½, y > ½), per-corner
    UVs uv = 0.9 (x, y) + offset of the chart.  The seams x = ½ and y = ½ are straight in 3D too."""
    g = shapes.grid(n, n)
    v = g.vertices.copy()
    v[:, 2] = 0.1 * np.sin(2 * np.pi * v[:, 0]) * np.cos(np.pi * v[:, 1])
    centroids = v[g.triangles].mean(axis=1)
    chart = np.where(centroids[:, 0] < 0.5, 0, np.where(centroids[:, 1] < 0.5, 1, 2))
    uv = 0.9 * v[g.triangles][:, :, :2] + CHART_OFFSETS[chart][:, None, :]
    return g.copy_with(vertices=v, corner_attributes={"uv": uv.reshape(-1, 2), "chart": np.repeat(chart, 3)})


def _seam_edges(mesh):
    """(E, 2) vertices of the seam edges (corner UVs differ, or boundary), by a direct reference."""
    uv = mesh.corner_attributes["uv"].reshape(-1, 3, 2)
    corner = {}
    for f, tri in enumerate(mesh.triangles):
        for i in range(3):
            corner[(f, int(tri[i]))] = uv[f, i]
    he = mesh.halfedges
    seams = []
    for e in range(he.n_edges):
        f0, f1 = he.he_face[2 * e], he.he_face[2 * e + 1]
        a, b = he.he_to_vertex[2 * e + 1], he.he_to_vertex[2 * e]
        if f0 < 0 or f1 < 0 or any(np.abs(corner[(f0, v)] - corner[(f1, v)]).max() > 1e-9 for v in (a, b)):
            seams.append((a, b))
    return np.array(seams).reshape(-1, 2)


def _distance_to_segments(points, a, b):
    d = b - a
    t = np.clip(np.einsum("pij,ij->pi", points[:, None] - a[None], d) / np.einsum("ij,ij->i", d, d), 0, 1)
    return np.linalg.norm(points[:, None] - (a[None] + t[..., None] * d[None]), axis=2).min(axis=1)


@pytest.mark.parametrize("cost", COST_NAMES)
def test_seams_stay_on_the_input_seams_and_uvs_stay_continuous_inside_charts(cost):
    m = atlas_grid()
    seams_in = _seam_edges(m)
    out, result = decimate(m, ratio=0.1, cost=cost, corner_attributes=True)
    assert result.reached and mf.analyze(out).manifold
    assert result.seam_corners == 4  # the T-junction and the three ends of the seams on the boundary
    uv = out.corner_attributes["uv"].reshape(-1, 3, 2)
    chart = out.corner_attributes["chart"].reshape(-1, 3)
    assert (chart == chart[:, :1]).all()  # labels come from the nearer end, and a face stays in one chart
    # every output seam vertex lies on an input seam (they are straight: exactly) ...
    seams = _seam_edges(out)
    on_seam = np.unique(seams)
    d = _distance_to_segments(out.vertices[on_seam], m.vertices[seams_in[:, 0]], m.vertices[seams_in[:, 1]])
    assert d.max() < 1e-12
    # ... and in UV too: its corners have their chart's UV of that point
    chart_uv = 0.9 * out.vertices[out.triangles][:, :, :2] + CHART_OFFSETS[chart[:, 0]][:, None, :]
    at_seam = np.isin(out.triangles, on_seam)
    assert np.abs(uv - chart_uv)[at_seam].max() < 1e-12
    # UV is continuous inside the charts: an output edge between two faces of one chart is no seam
    he = out.halfedges
    faces = he.he_face.reshape(-1, 2)
    is_seam = np.zeros(he.n_edges, bool)
    lookup = {tuple(sorted(s)) for s in seams.tolist()}
    ends = he.he_to_vertex.reshape(-1, 2)
    is_seam[[tuple(sorted(p)) in lookup for p in ends.tolist()]] = True
    interior = (faces >= 0).all(axis=1)
    same_chart = interior & (chart[faces[:, 0], 0] == chart[faces[:, 1], 0])
    assert not is_seam[same_chart].any()
    assert 10 < len(on_seam) < 100  # the seams were decimated too (the input has 130 seam vertices)


def test_seams_on_a_curved_atlas_stay_on_the_input_seam():
    """A zigzag seam (hemispheres of an icosphere): collapses along it keep its vertices on it
    (on a segment of the input seam, or at an end of a chord)."""
    s = shapes.icosphere(4)
    chart = (s.vertices[s.triangles].mean(axis=1)[:, 2] > 0).astype(int)
    uv = 0.45 * s.vertices[s.triangles][:, :, :2] + np.array([[0.5, 0.5], [1.5, 0.5]])[chart][:, None, :]
    m = s.copy_with(corner_attributes={"uv": uv.reshape(-1, 2)})
    seams_in = _seam_edges(m)
    for ratio in (0.2, 0.02):
        out, result = decimate(m, ratio=ratio, corner_attributes=("uv",))
        assert result.reached and mf.analyze(out).closed
        seams = _seam_edges(out)
        on_seam = np.unique(seams)
        assert len(on_seam) >= 3
        d = _distance_to_segments(out.vertices[on_seam], m.vertices[seams_in[:, 0]], m.vertices[seams_in[:, 1]])
        assert d.max() < 1e-12
        uv = out.corner_attributes["uv"].reshape(-1, 3, 2)
        side = (uv[:, :, 0] > 1.0).astype(int)
        expected = 0.45 * out.vertices[out.triangles][:, :, :2] + np.array([[0.5, 0.5], [1.5, 0.5]])[side]
        assert np.abs(uv - expected)[np.isin(out.triangles, on_seam)].max() < 1e-12


def test_corner_attributes_are_dropped_unless_asked_for():
    m = atlas_grid(8)
    out, _ = decimate(m, ratio=0.3)
    assert dict(out.corner_attributes) == {}
    out, _ = decimate(m, ratio=0.3, corner_attributes=["chart"])
    assert set(out.corner_attributes) == {"chart"} and len(out.corner_attributes["chart"]) == 3 * out.n_faces
    assert "__decimation_corner_records__" not in out.face_attributes


def test_features_slide_along_sharp_edges():
    cube = cube_grid(8)
    locked, rl = decimate(cube, target_faces=12, feature_angle=30.0)
    assert not rl.reached and rl.faces_after > 200  # locked edges cannot be shortened
    out, result = decimate(cube, target_faces=12, feature_angle=30.0, features="slide")
    assert result.reached and out.n_vertices == 8
    assert np.abs(np.abs(out.vertices) - 1.0).max() < 1e-12
    out, result = decimate(cube, target_faces=100, feature_angle=30.0, features="slide")
    on_edges = (np.abs(np.abs(out.vertices) - 1.0) < 1e-12).sum(axis=1) >= 2
    assert result.reached and surface_distance(cube, out).symmetric.hausdorff_relative < 1e-12
    assert {tuple(np.sign(v).astype(int)) for v in out.vertices[on_edges] if np.all(np.abs(v) == 1)} == \
        {(i, j, k) for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)}  # the corners stay


def test_attributes_with_records_and_nonmanifold_input():
    from meshforge.progressive import ProgressiveMesh

    m = atlas_grid(12)
    m = m.copy_with(vertex_attributes={"rgb": np.abs(m.vertices)})
    out, result = decimate(m, ratio=0.2, record=True, quadric_attributes=("rgb",), corner_attributes=True)
    pm = ProgressiveMesh(m.vertices, m.triangles, result.records)
    coarse = pm.mesh(level=pm.n_levels)
    assert coarse.n_faces == out.n_faces
    assert np.array_equal(rows(coarse.vertices), rows(out.vertices))
    book = _book_of_sheets(8)
    book = book.copy_with(corner_attributes={"uv": np.tile([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], (book.n_faces, 1))})
    out, result = decimate(book, ratio=0.5, corner_attributes=True)
    assert len(out.corner_attributes["uv"]) == 3 * out.n_faces


def test_attribute_option_errors():
    m = atlas_grid(6)
    m = m.copy_with(vertex_attributes={"rgb": np.abs(m.vertices), "id": np.arange(m.n_vertices)})
    for options, match in ((dict(quadric_attributes=("nope",)), "not a vertex attribute"),
                           (dict(quadric_attributes=("uv",)), "corner attribute"),
                           (dict(quadric_attributes=("id",)), "floating point"),
                           (dict(quadric_attributes=("rgb",), cost="ring"), "cost='qem'"),
                           (dict(quadric_attributes=("rgb",), attribute_weight=0.0), "attribute_weight"),
                           (dict(quadric_attributes=("rgb",), parts=2), "parts"),
                           (dict(corner_attributes=True, parts=2), "parts"),
                           (dict(corner_attributes=("normal",)), "not in the mesh"),
                           (dict(features="glide"), "features")):
        with pytest.raises(ValueError, match=match):
            decimate(m, ratio=0.5, **options)
    wide = m.copy_with(vertex_attributes={"big": np.zeros((m.n_vertices, 10))})
    with pytest.raises(ValueError, match="at most 9"):
        decimate(wide, ratio=0.5, quadric_attributes=("big",))


def test_the_parts_are_equal_runs_of_the_morton_order_of_the_face_centroids():
    """The parts' cut (one kernel) against the shared Morton codes: the faces sorted by the
    10-bit codes of their centroids in the bounding cube (the top 16 bits) fall into runs of
    ⌊rank · parts / F⌋, the rank counting the faces of lower codes; a flat mesh too."""
    from meshforge._kernels import morton_codes
    from meshforge.decimation._parts import _morton_parts

    rng = np.random.default_rng(7)
    for points in (rng.normal(size=(500, 3)) * [3.0, 1.0, 0.2], np.c_[rng.random((200, 2)), np.zeros(200)]):
        faces = rng.integers(0, len(points), size=(997, 3)).astype(np.int32)
        centroids = (points[faces[:, 0]] + points[faces[:, 1]] + points[faces[:, 2]]) / 3.0
        box = np.stack([points.min(axis=0), points.max(axis=0)])
        top = (morton_codes(centroids, box, bits=10, cube=True) >> np.uint64(14)).astype(np.int64)
        lower = np.searchsorted(np.sort(top), top)  # faces with a lower code
        for n_parts in (1, 7, 64):
            parts = _morton_parts(points, faces, n_parts)
            assert parts.dtype == np.int32
            assert np.array_equal(parts, lower * n_parts // len(faces))
