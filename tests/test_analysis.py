"""analyze(): counts on fixtures, agreement with a brute-force reference on random face soups, the shared manifest."""

import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from meshforge import Mesh, shapes
from meshforge.analysis import TopologyReport, analyze
from test_halfedge import bowtie, double_pyramid, fan, flipped, l_shape, one_triangle, random_meshes, \
    two_tetrahedra_at_a_vertex

PROPERTY = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SHARED = Path(__file__).resolve().parents[2] / "shared" / "meshes"
MANIFEST_KEYS = ("vertices", "faces", "edges", "boundary_edges", "nonmanifold_edges", "boundary_loops",
                 "inconsistent_edges", "components", "components_edge", "unreferenced_vertices",
                 "nonmanifold_vertices", "euler", "closed", "degenerate_faces", "duplicate_faces")


# ---------------------------------------------------------------------- a brute-force reference, one Python loop per idea
class _Sets:
    def __init__(self, n):
        self.parent = list(range(n))

    def find(self, x):
        while self.parent[x] != x:
            x = self.parent[x]
        return x

    def join(self, a, b):
        self.parent[self.find(a)] = self.find(b)

    def roots(self, items):
        return {self.find(i) for i in items}


def reference(mesh: Mesh) -> dict:
    faces = [[int(v) for v in f] for f in mesh.polygons()] if mesh.n_faces else []
    n_vertices = mesh.n_vertices
    sides = defaultdict(list)  # edge -> [(face, corner, runs uphill)]
    for fi, f in enumerate(faces):
        for i, a in enumerate(f):
            b = f[(i + 1) % len(f)]
            if a != b:
                sides[(min(a, b), max(a, b))].append((fi, i, a < b))
    edges = sorted(sides)
    boundary = [e for e in edges if len(sides[e]) == 1]
    crowded = [e for e in edges if len(sides[e]) >= 3]
    inconsistent = [e for e in edges if len(sides[e]) == 2 and sides[e][0][2] == sides[e][1][2]]
    referenced = sorted({v for f in faces for v in f})

    by_vertex = _Sets(len(faces) + n_vertices)
    for fi, f in enumerate(faces):
        for v in f:
            by_vertex.join(fi, len(faces) + v)
    by_edge = _Sets(len(faces))
    for e in edges:
        for fi, _, _ in sides[e]:
            by_edge.join(fi, sides[e][0][0])
    loops = _Sets(n_vertices)
    for a, b in boundary:
        loops.join(a, b)

    pinched = []
    for v in referenced:  # nodes: the corners at v; joined when they touch the same edge at v
        corners = [(fi, i) for fi, f in enumerate(faces) for i, u in enumerate(f) if u == v]
        touching = defaultdict(list)
        for k, (fi, i) in enumerate(corners):
            f = faces[fi]
            for w in (f[(i + 1) % len(f)], f[i - 1]):
                if w != v:
                    touching[(min(v, w), max(v, w))].append(k)
        fans = _Sets(len(corners))
        for ks in touching.values():
            for k in ks:
                fans.join(k, ks[0])
        if len(fans.roots(range(len(corners)))) > 1:
            pinched.append(v)

    degenerate = [fi for fi, f in enumerate(faces) if len(set(f)) < len(f)]
    seen, duplicate = set(), []
    for fi, f in enumerate(faces):
        key = tuple(sorted(f))
        if key in seen:
            duplicate.append(fi)
        seen.add(key)
    positions = [tuple(p) for p in (mesh.vertices + 0.0).tolist()]
    duplicate_vertices = len(positions) - len(set(positions))

    manifold, oriented = not crowded and not pinched, not inconsistent
    genus = None
    if manifold and oriented and not degenerate:
        components = sorted(by_vertex.roots(range(len(faces))), key=lambda r: min(
            fi for fi in range(len(faces)) if by_vertex.find(fi) == r))
        genus = []
        for root in components:
            vs = [v for v in referenced if by_vertex.find(len(faces) + v) == root]
            es = [e for e in edges if by_vertex.find(len(faces) + e[0]) == root]
            fs = [fi for fi in range(len(faces)) if by_vertex.find(fi) == root]
            b = len(loops.roots([a for a, _ in boundary if by_vertex.find(len(faces) + a) == root]))
            genus.append((2 - b - (len(vs) - len(es) + len(fs))) // 2)
    degrees = defaultdict(int)
    for f in faces:
        degrees[len(f)] += 1
    return {
        "vertices": n_vertices, "faces": len(faces), "edges": len(edges), "face_degrees": dict(degrees),
        "components": len(by_vertex.roots(range(len(faces)))),
        "components_edge": len(by_edge.roots(range(len(faces)))),
        "boundary_edges": len(boundary), "boundary_loops": len(loops.roots([a for a, _ in boundary])),
        "nonmanifold_edges": len(crowded), "nonmanifold_vertices": len(pinched),
        "inconsistent_edges": len(inconsistent), "oriented": oriented, "closed": not boundary and not crowded,
        "manifold": manifold, "euler": len(referenced) - len(edges) + len(faces), "genus": genus,
        "degenerate_faces": len(degenerate), "duplicate_faces": len(duplicate),
        "unreferenced_vertices": n_vertices - len(referenced), "duplicate_vertices": duplicate_vertices,
        "nonmanifold_edge_list": [list(e) for e in crowded], "nonmanifold_vertex_list": pinched,
        "inconsistent_edge_list": [list(e) for e in inconsistent], "degenerate_face_list": degenerate,
        "duplicate_face_list": duplicate,
    }


@st.composite
def face_soups(draw):
    """Random polygons over a few vertices: non-manifold, flipped, degenerate and duplicate faces galore."""
    n = draw(st.integers(1, 9))
    faces = draw(st.lists(st.lists(st.integers(0, n - 1), min_size=3, max_size=5), max_size=14))
    vertices = np.array(draw(st.lists(st.lists(st.sampled_from([-0.0, 0.0, 1.0, 2.0]), min_size=3, max_size=3),
                                      min_size=n, max_size=n)))
    return Mesh(vertices, faces if faces else None, allow_degenerate_faces=True)


@st.composite
def damaged_meshes(draw):
    """Clean random meshes with some faces flipped, duplicated, or a stray face added."""
    mesh = draw(random_meshes())
    if mesh.n_faces == 0:
        return mesh
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    faces = [list(map(int, f)) for f in mesh.polygons()]
    for i in rng.choice(len(faces), size=min(len(faces), draw(st.integers(0, 3))), replace=False):
        faces[i] = faces[i][::-1]
    for i in rng.choice(len(faces), size=draw(st.integers(0, 2))):
        faces.append(list(np.roll(faces[i], int(rng.integers(3)))))
    if draw(st.booleans()) and mesh.n_vertices >= 3:
        faces.append([int(v) for v in rng.choice(mesh.n_vertices, 3, replace=False)])
    return Mesh(mesh.vertices, faces)


def assert_matches_reference(mesh: Mesh) -> TopologyReport:
    report = analyze(mesh)
    got = report.to_dict(elements=True)
    expected = reference(mesh)
    assert set(got) == set(expected)
    for key, value in expected.items():
        assert got[key] == value, key
    return report


@PROPERTY
@given(face_soups())
def test_face_soup_counts_match_a_brute_force_reference(mesh):
    assert_matches_reference(mesh)


@PROPERTY
@given(damaged_meshes())
def test_damaged_mesh_counts_match_a_brute_force_reference(mesh):
    assert_matches_reference(mesh)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_meshes())
def test_clean_meshes_report_what_the_halfedges_compute(mesh):
    report = assert_matches_reference(mesh)
    if report.manifold:
        he = mesh.halfedges
        assert report.euler == he.euler_characteristic and list(report.genus) == he.genus.tolist()
        assert report.boundary_loops == he.n_boundary_loops and report.components_edge == he.components().count
        assert report.boundary_edges == int(he.is_boundary_edge.sum()) and report.edges == he.n_edges


# ---------------------------------------------------------------------- fixtures
def test_joined_tetrahedra_report_three_non_manifold_edges_and_one_duplicate_face():
    r = analyze(double_pyramid(keep_shared_face_twice=True))
    assert (r.vertices, r.faces, r.edges) == (5, 8, 9)
    assert r.nonmanifold_edges == 3 and r.nonmanifold_edge_list.tolist() == [[0, 1], [0, 2], [1, 2]]
    assert r.duplicate_faces == 1 and r.duplicate_face_list.tolist() == [7]
    assert r.nonmanifold_vertices == 0 and r.boundary_edges == 0
    assert not r.closed and not r.manifold and r.genus is None
    assert r.euler == 4 and r.components == r.components_edge == 1


def test_bowtie_reports_one_pinched_vertex_one_boundary_loop_and_two_edge_components():
    r = analyze(bowtie())
    assert r.nonmanifold_vertex_list.tolist() == [0] and r.nonmanifold_vertices == 1
    assert r.boundary_loops == 1  # the boundary-edge graph is connected through the pinch
    assert r.components == 1 and r.components_edge == 2
    assert not r.manifold and r.oriented and r.genus is None


def test_tetrahedra_sharing_a_vertex_report_the_vertex():
    r = analyze(two_tetrahedra_at_a_vertex())
    assert r.nonmanifold_vertex_list.tolist() == [0] and r.closed and not r.manifold


def test_one_flipped_face_reports_its_three_edges_as_inconsistent():
    mesh = flipped(shapes.icosahedron(), 3)
    r = analyze(mesh)
    assert r.inconsistent_edges == 3 and not r.oriented
    assert r.closed and r.manifold and r.genus is None
    assert sorted(map(tuple, r.inconsistent_edge_list.tolist())) == sorted(
        tuple(sorted((int(a), int(b)))) for a, b in zip(mesh.faces[3], np.roll(mesh.faces[3], -1)))


@pytest.mark.parametrize("make, euler, genus, loops", [
    (one_triangle, 1, (0,), 1),
    (lambda: fan(5, closed=False), 1, (0,), 1),
    (l_shape, 1, (0,), 1),
    (shapes.tetrahedron, 2, (0,), 0),
    (lambda: shapes.icosphere(2), 2, (0,), 0),
    (shapes.torus, 0, (1,), 0),
    (shapes.cylinder, 0, (0,), 2),
])
def test_clean_fixtures_are_closed_manifolds_or_discs_with_the_right_genus(make, euler, genus, loops):
    r = analyze(make())
    assert r.euler == euler and r.genus == genus and r.boundary_loops == loops
    assert r.manifold and r.oriented and r.closed == (loops == 0)
    assert r.nonmanifold_edges == r.nonmanifold_vertices == r.inconsistent_edges == 0


def test_degenerate_duplicate_and_unreferenced_elements_are_counted():
    vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0.0, -0.0, 0], [5, 5, 5]]
    faces = [[0, 1, 2], [1, 3, 2], [2, 1, 0], [1, 1, 3], [3, 2, 1]]
    r = analyze(Mesh(vertices, faces, allow_degenerate_faces=True))
    assert r.degenerate_faces == 1 and r.degenerate_face_list.tolist() == [3]
    assert r.duplicate_faces == 2 and r.duplicate_face_list.tolist() == [2, 4]
    assert r.unreferenced_vertices == 2  # vertices 4 and 5
    assert r.duplicate_vertices == 1  # vertex 4 sits on vertex 0 (-0.0 == 0.0)
    assert r.genus is None


def test_mixed_polygons_count_face_degrees():
    r = analyze(Mesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 2, 0]], [[0, 1, 2, 3], [3, 2, 4]]))
    assert r.face_degrees == {3: 1, 4: 1} and r.edges == 6 and r.euler == 1


def test_mesh_without_faces_reports_every_vertex_unreferenced():
    r = analyze(Mesh(np.zeros((4, 3))))
    assert (r.faces, r.edges, r.components, r.boundary_loops) == (0, 0, 0, 0)
    assert r.unreferenced_vertices == 4 and r.duplicate_vertices == 3 and r.euler == 0
    assert r.face_degrees == {} and r.genus == ()


def test_to_dict_is_plain_json_and_lists_elements_only_when_asked():
    r = analyze(bowtie())
    plain = r.to_dict()
    assert "nonmanifold_vertex_list" not in plain
    assert json.loads(json.dumps(plain))["nonmanifold_vertices"] == 1
    assert all(type(v) in (int, bool, dict, list, type(None)) for v in plain.values())
    full = r.to_dict(elements=True)
    assert full["nonmanifold_vertex_list"] == [0] and full["inconsistent_edge_list"] == []
    json.dumps(full)


def test_report_is_frozen_and_prints_a_readable_summary():
    r = analyze(flipped(shapes.torus(), 0))
    with pytest.raises(AttributeError):
        r.faces = 0
    text = str(r)
    assert "1536" in text and "inconsistent edges" in text and "euler characteristic  0" in text
    assert len(text.splitlines()) >= 8


# ---------------------------------------------------------------------- the shared meshes against manifest.json
def _loader():
    if not (SHARED / "manifest.json").exists():
        pytest.skip(f"{SHARED} not present (../shared/meshes is optional)")
    try:
        from meshforge.io import load
        load(SHARED / "chamfer-cube.off")
    except (ImportError, NotImplementedError) as missing:
        pytest.skip(f"meshforge.io cannot load yet: {missing!r}")
    return load


def _manifest():
    path = SHARED / "manifest.json"
    return json.loads(path.read_text()) if path.exists() else []


@pytest.mark.shared
@pytest.mark.parametrize("entry", _manifest(), ids=lambda e: e["name"])
def test_analyze_reproduces_the_shared_manifest(entry):
    load = _loader()
    report = analyze(load(SHARED / entry["name"])).to_dict()
    assert {k: report[k] for k in MANIFEST_KEYS} == {k: entry["stats"][k] for k in MANIFEST_KEYS}
