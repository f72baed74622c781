"""Self-intersection detection against an exact all-pairs test in rational arithmetic, against
libigl / PyMeshLab on shared meshes, and the cut-and-fill removal."""

from __future__ import annotations

from fractions import Fraction
from itertools import combinations

import numpy as np
import pytest

import meshforge as mf
from meshforge import repair
from meshforge.errors import ParameterError
from conftest import shared_mesh


# ------------------------------------------------------------------------------ exact oracle
def _sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _orient3d(a, b, c, d):
    return _dot(_cross(_sub(b, a), _sub(c, a)), _sub(d, a))


def _sign(x):
    return (x > 0) - (x < 0)


def _project(normal):
    """The two coordinates kept when dropping the normal's largest component."""
    axis = max(range(3), key=lambda k: abs(normal[k]))
    return [k for k in range(3) if k != axis]


def _orient2d(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _on_segment2d(a, b, p):
    return min(a[0], b[0]) <= p[0] <= max(a[0], b[0]) and min(a[1], b[1]) <= p[1] <= max(a[1], b[1])


def _segments_meet2d(p, q, a, b):
    d1, d2, d3, d4 = _orient2d(a, b, p), _orient2d(a, b, q), _orient2d(p, q, a), _orient2d(p, q, b)
    if _sign(d1) * _sign(d2) < 0 and _sign(d3) * _sign(d4) < 0:
        return True
    return ((d1 == 0 and _on_segment2d(a, b, p)) or (d2 == 0 and _on_segment2d(a, b, q))
            or (d3 == 0 and _on_segment2d(p, q, a)) or (d4 == 0 and _on_segment2d(p, q, b)))


def _in_triangle2d(p, a, b, c):
    s = [_sign(_orient2d(a, b, p)), _sign(_orient2d(b, c, p)), _sign(_orient2d(c, a, p))]
    return not (1 in s and -1 in s)


def _segment_meets_triangle(p, q, a, b, c):
    """Closed segment pq and closed (non-degenerate) triangle abc share a point — exactly."""
    op, oq = _orient3d(a, b, c, p), _orient3d(a, b, c, q)
    if _sign(op) * _sign(oq) > 0:
        return False
    keep = _project(_cross(_sub(b, a), _sub(c, a)))
    a2, b2, c2 = ([v[k] for k in keep] for v in (a, b, c))
    if op == 0 and oq == 0:
        p2, q2 = [p[k] for k in keep], [q[k] for k in keep]
        return (_in_triangle2d(p2, a2, b2, c2) or _in_triangle2d(q2, a2, b2, c2)
                or any(_segments_meet2d(p2, q2, u, v) for u, v in ((a2, b2), (b2, c2), (c2, a2))))
    t = op / (op - oq)
    x = [p[k] + t * (q[k] - p[k]) for k in range(3)]
    return _in_triangle2d([x[k] for k in keep], a2, b2, c2)


def _exact_intersect(points, f, g):
    """Triangles f and g (vertex ids) share a point beyond the vertices they have in common."""
    shared = set(f) & set(g)
    P = lambda v: points[v]  # noqa: E731
    if len(shared) == 3:
        return True
    if len(shared) == 0:
        return (any(_segment_meets_triangle(P(f[i]), P(f[(i + 1) % 3]), *map(P, g)) for i in range(3))
                or any(_segment_meets_triangle(P(g[i]), P(g[(i + 1) % 3]), *map(P, f)) for i in range(3)))
    if len(shared) == 1:
        (v,) = shared
        fo = [u for u in f if u != v]
        go = [u for u in g if u != v]
        return (_segment_meets_triangle(P(fo[0]), P(fo[1]), *map(P, g))
                or _segment_meets_triangle(P(go[0]), P(go[1]), *map(P, f)))
    a, b = sorted(shared)
    x = next(u for u in f if u not in shared)
    y = next(u for u in g if u not in shared)
    if _orient3d(P(a), P(b), P(x), P(y)) != 0:
        return False
    keep = _project(_cross(_sub(P(b), P(a)), _sub(P(x), P(a))))
    a2, b2, x2, y2 = ([P(v)[k] for k in keep] for v in (a, b, x, y))
    return _sign(_orient2d(a2, b2, x2)) * _sign(_orient2d(a2, b2, y2)) > 0


def _brute_force(vertices, faces):
    points = [tuple(Fraction(float(c)) for c in p) for p in vertices]
    return {(i, j) for i, j in combinations(range(len(faces)), 2) if _exact_intersect(points, faces[i], faces[j])}


def _random_soup(rng, integer: bool):
    n_v = int(rng.integers(6, 10))
    vertices = rng.integers(0, 4, (n_v, 3)).astype(float) if integer else rng.uniform(0, 1, (n_v, 3))
    faces = []
    while len(faces) < 10:
        f = rng.choice(n_v, 3, replace=False)
        if np.linalg.norm(np.cross(vertices[f[1]] - vertices[f[0]], vertices[f[2]] - vertices[f[0]])) > 0:
            faces.append(tuple(int(v) for v in f))
    return vertices, faces


@pytest.mark.parametrize("integer", [False, True], ids=["random", "integer-grid"])
def test_detection_equals_exact_all_pairs_test_on_random_soups(integer):
    """Small soups with shared vertices and edges; on an integer grid also coplanar, touching and
    collinear configurations (where float arithmetic is exact, so the answers must agree)."""
    rng = np.random.default_rng(7 if integer else 11)
    checked = 0
    for _ in range(60):
        vertices, faces = _random_soup(rng, integer)
        mesh = mf.Mesh(vertices, np.array(faces))
        found = {tuple(p) for p in repair.self_intersections(mesh).tolist()}
        assert found == _brute_force(vertices, faces)
        checked += len(found)
    assert checked > 30  # the soups do intersect


def test_shared_edge_and_vertex_neighbours():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0.2, 0.2, 0], [0.5, 0.5, 1.0], [0, 0, 1]], float)
    flat_pair = mf.Mesh(p, np.array([[0, 1, 2], [1, 0, 3]]))  # a plane folded out: no intersection
    assert len(repair.self_intersections(flat_pair)) == 0
    folded = mf.Mesh(p, np.array([[0, 1, 2], [1, 0, 4]]))  # the second lies on the first
    assert repair.self_intersections(folded).tolist() == [[0, 1]]
    hinge = mf.Mesh(p, np.array([[0, 1, 2], [0, 1, 6]]))  # at right angles along the edge
    assert len(repair.self_intersections(hinge)) == 0
    pierced = mf.Mesh(np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [0.5, 0.5, -1], [0.5, 0.5, 1], [3, 3, 3.0]]),
                      np.array([[0, 1, 2], [0, 3, 4]]))  # one vertex shared, the other crosses through
    assert repair.self_intersections(pierced).tolist() == [[0, 1]]


def test_closed_clean_meshes_have_no_self_intersections():
    for mesh in (mf.shapes.icosphere(3), mf.shapes.torus(), mf.data.load("spot")):
        assert len(repair.self_intersections(mesh)) == 0


def test_polygon_pairs_are_reported_by_polygon():
    quads = mf.shapes.grid(2, 1, quads=True)
    v = np.array(quads.vertices)
    crossing = mf.Mesh(np.concatenate([v, v + [0.25, 0.25, 0.0]]),
                       np.concatenate([quads.faces, quads.faces + len(v)]))
    pairs = repair.self_intersections(crossing)
    assert len(pairs) > 0 and pairs.max() < crossing.n_faces and (pairs[:, 0] < pairs[:, 1]).all()


def test_filled_patches_introduce_no_self_intersections():
    sphere = mf.shapes.icosphere(4)
    c = sphere.vertices[sphere.faces].mean(axis=1)
    holed, _ = repair.clean(mf.Mesh(sphere.vertices, sphere.faces[(c[:, 2] < 0.7) & (c[:, 0] < 0.8)]))
    out, _ = repair.fill_holes(holed)
    assert len(repair.self_intersections(out)) == 0


def test_self_intersecting_faces_agree_with_pymeshlab_on_shared_meshes():
    pymeshlab = pytest.importorskip("pymeshlab")
    for name in ("conrod.stl", "lato000.ply", "stanford-bunny.obj", "plane_holes.obj"):
        # cleaned, not cut: copies of a split vertex touch (and are reported), which MeshLab cannot see
        mesh, _ = repair.clean(mf.load(shared_mesh(name)))
        ms = pymeshlab.MeshSet()
        ms.add_mesh(pymeshlab.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces, dtype=np.int32)))
        ms.compute_selection_by_self_intersections_per_face()
        theirs = np.flatnonzero(ms.current_mesh().face_selection_array())
        ours = np.unique(repair.self_intersections(mesh))
        assert set(ours.tolist()) == set(theirs.tolist()), name
        assert name != "conrod.stl" or len(ours) == 15  # the STL's genuine crossings


# ------------------------------------------------------------------------------ removal
def _pushed_through_sphere():
    """A sphere whose top vertex was pushed through to below the bottom: its fan of long faces
    crosses the bottom of the sphere."""
    sphere = mf.shapes.icosphere(3)
    v = np.array(sphere.vertices)
    v[np.argmax(v[:, 2])] = [0.0, 0.0, -1.3]
    return sphere.copy_with(vertices=v)


def test_remove_self_intersections_leaves_a_closed_manifold_without_crossings():
    mesh = _pushed_through_sphere()
    assert len(repair.self_intersections(mesh)) > 0
    out, result = repair.remove_self_intersections(mesh)
    assert result.pairs_before > 0 and result.pairs_after == 0 and result.faces_removed > 0
    assert len(repair.self_intersections(out)) == 0
    topology = mf.analyze(out)
    assert topology.manifold and topology.oriented and topology.closed and topology.euler == 2
    assert set(result.to_dict()) >= {"pairs_before", "pairs_after", "rounds"}


def test_remove_on_a_clean_mesh_changes_nothing():
    sphere = mf.shapes.icosphere(2)
    out, result = repair.remove_self_intersections(sphere)
    assert out is sphere and result.rounds == 0 and result.pairs_before == 0


@pytest.mark.parametrize("kwargs", [{"rings": -1}, {"max_rounds": 0}, {"tolerance": -1.0}])
def test_bad_parameters_raise_parameter_error(kwargs):
    with pytest.raises(ParameterError, match=next(iter(kwargs))):
        repair.remove_self_intersections(mf.shapes.icosphere(1), **kwargs)


def test_info_counts_the_crossing_faces_and_says_when_it_skips(tmp_path, capsys, monkeypatch):
    import json

    from meshforge.cli import info, main

    # Two triangles that pierce each other (an X seen from the side): one crossing pair, two faces.
    crossing = mf.Mesh(np.array([[0, 0, 0], [2, 0, 0], [1, 2, 0], [1, 1, -1], [1, 1, 1], [1, -1, 0.5]], float),
                       np.array([[0, 1, 2], [3, 4, 5]]))
    path = tmp_path / "x.ply"
    mf.save(crossing, path)
    assert main(["info", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["self_intersections"] == {"pairs": 1, "faces": 2}
    monkeypatch.setattr(info, "SELF_INTERSECTION_LIMIT", 1)
    assert main(["info", str(path), "--json"]) == 0
    assert "skipped" in json.loads(capsys.readouterr().out)["self_intersections"]
    assert main(["info", str(path), "--no-self-intersections"]) == 0
    assert "self-intersections  not counted" in capsys.readouterr().out
