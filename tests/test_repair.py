"""meshforge.repair: split_nonmanifold / weld / clean / repair against hand-counted fixtures, brute-force
Python references on random face soups, the shared meshes' manifest, and the `meshforge repair` command."""

import json
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from conftest import shared_mesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import meshforge as mf
from meshforge.cli import main
from meshforge.editing import EditableMesh
from meshforge.errors import DegenerateFaceError, InconsistentOrientationError
from meshforge.halfedge import HalfEdges
from meshforge.orientation import flip_faces
from meshforge.repair import clean, repair, split_nonmanifold, weld

PROPERTY = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
REPAIRED_MESHES = ("lato000.ply", "non_manif_hole.ply", "joined_tetrahedra.obj", "conrod.stl", "multibody.stl",
                   "cycloidal.ply", "stanford-bunny.obj")


# ---------------------------------------------------------------------- brute-force references, plain Python
def reference_fans(faces, *, cut_inconsistent=True):
    """{vertex: number of fans}, fans joined through edges with two opposite sides (or same-direction
    ones when not cutting those), found by joining faces around each vertex one pair at a time."""
    sides = defaultdict(list)
    for fi, f in enumerate(faces):
        for i, a in enumerate(f):
            sides[frozenset((a, f[(i + 1) % len(f)]))].append((fi, a))
    joined = {e: s for e, s in sides.items()
              if len(s) == 2 and (s[0][1] != s[1][1] or not cut_inconsistent)}
    def find(group, x):
        while group[x] != x:
            x = group[x]
        return x

    counts = {}
    for v in {v for f in faces for v in f}:
        around = [fi for fi, f in enumerate(faces) if v in f]
        group = {fi: fi for fi in around}
        for e, s in joined.items():
            if v in e:
                group[find(group, s[0][0])] = find(group, s[1][0])
        counts[v] = len({find(group, fi) for fi in around})
    return counts


def reference_clean(vertices, faces):
    """Surviving faces (as input vertex ids of the first vertex at each position) after an exact merge,
    dropping repeated-vertex faces and later faces with the same vertex set."""
    first = {}
    for i, p in enumerate(map(tuple, vertices.tolist())):
        first.setdefault(tuple(0.0 + x for x in p), i)
    rep = [first[tuple(0.0 + x for x in p)] for p in map(tuple, vertices.tolist())]
    kept, seen = [], set()
    for fi, f in enumerate(faces):
        g = [rep[v] for v in f]
        key = tuple(sorted(g))
        if len(set(g)) < len(g) or key in seen:
            continue
        seen.add(key)
        kept.append((fi, g))
    return kept, sorted({v for _, g in kept for v in g})


# ---------------------------------------------------------------------- fixtures
def bowtie():
    v = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]]
    return mf.Mesh(v, [[0, 1, 2], [0, 3, 4]])


def book():
    """Three triangles on the edge 0–1, like the pages of a book."""
    v = [[0, 0, 0], [0, 0, 1], [1, 0, 0], [-1, 0, 0], [0, 1, 0]]
    return mf.Mesh(v, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])


def inconsistent_pair():
    """Two triangles running their shared edge 0 → 1 the same way (orientable: one is just mis-wound)."""
    v = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0]]
    return mf.Mesh(v, [[0, 1, 2], [0, 1, 3]])


def moebius(n=12):
    """A triangulated Möbius band: no orientation makes every edge consistent."""
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = []
    for s in (-0.3, 0.3):
        ring.append(np.stack([(1 + s * np.cos(t / 2)) * np.cos(t), (1 + s * np.cos(t / 2)) * np.sin(t),
                              s * np.sin(t / 2)], axis=1))
    v = np.concatenate(ring)  # i: lower rail, n + i: upper rail
    faces = []
    for i in range(n):
        j = (i + 1) % n
        lo_j, hi_j = (j, n + j) if j else (n, 0)  # the half twist swaps the rails at the seam
        faces += [[i, lo_j, hi_j], [i, hi_j, n + i]]
    return mf.Mesh(v, faces)


def unwelded_cube():
    cube = mf.shapes.cube()
    corners = cube.face_indices
    return mf.Mesh(cube.vertices[corners], np.arange(len(corners)).reshape(-1, 4))


def assert_builds_halfedges(mesh):
    HalfEdges.from_mesh(mesh)
    EditableMesh.from_mesh(mesh)
    report = mf.analyze(mesh)
    assert report.manifold and report.oriented


# ---------------------------------------------------------------------- split_nonmanifold
def test_bowtie_splits_its_pinch_vertex_into_two_edge_connected_triangles():
    mesh = bowtie()
    assert mf.analyze(mesh).nonmanifold_vertex_list.tolist() == [0]
    out, report = split_nonmanifold(mesh)
    assert (report.split_vertices, report.added_vertices, report.nonmanifold_edges) == (1, 1, 0)
    assert out.faces.tolist() == [[0, 1, 2], [5, 3, 4]]  # the fan of the lowest corner keeps the index
    assert report.vertex_origin.tolist() == [0, 1, 2, 3, 4, 0]
    assert np.array_equal(out.vertices[5], mesh.vertices[0])
    after = mf.analyze(out)
    assert after.components == after.components_edge == 2 and after.nonmanifold_vertices == 0
    assert_builds_halfedges(out)


def test_book_cuts_its_spine_into_three_separate_pages():
    out, report = split_nonmanifold(book())
    assert report.nonmanifold_edges == 1 and report.split_vertices == 2 and report.added_vertices == 4
    after = mf.analyze(out)
    assert (out.n_vertices, after.components, after.boundary_loops, after.edges) == (9, 3, 3, 9)
    assert_builds_halfedges(out)


def test_joined_tetrahedra_cut_into_cones_and_the_shared_faces():
    mesh = mf.data.load("joined_tetrahedra")  # two tetrahedra glued on a face stored twice
    raw, raw_report = split_nonmanifold(mesh)
    # each of the 3 shared vertices has 4 fans: top cone, bottom cone, and each copy of the shared face
    assert (raw_report.nonmanifold_edges, raw_report.split_vertices, raw_report.added_vertices) == (3, 3, 9)
    assert mf.analyze(raw).components == 4
    assert_builds_halfedges(raw)
    cleaned, clean_report = clean(mesh)
    assert clean_report.duplicate_faces == 1 and cleaned.n_faces == 7
    out, report = split_nonmanifold(cleaned)
    assert (report.nonmanifold_edges, report.split_vertices, report.added_vertices) == (3, 3, 6)
    after = mf.analyze(out)
    assert (out.n_vertices, after.components, after.euler) == (11, 3, 3)  # two open cones and a triangle
    assert_builds_halfedges(out)


def test_inconsistent_pair_is_cut_only_when_asked():
    mesh = inconsistent_pair()
    out, report = split_nonmanifold(mesh)
    assert (report.inconsistent_edges, report.split_vertices, report.added_vertices) == (1, 2, 2)
    assert mf.analyze(out).components == 2
    assert_builds_halfedges(out)
    kept, kept_report = split_nonmanifold(mesh, cut_inconsistent=False)
    assert kept_report.added_vertices == 0 and kept_report.inconsistent_edges == 0
    with pytest.raises(InconsistentOrientationError):
        HalfEdges.from_mesh(kept)


def test_two_tetrahedra_on_one_edge_come_apart_as_two_closed_surfaces():
    # each tetrahedron's two faces at the cut edge stay joined around both its ends, so they share a copy again
    v = [[0, 0, 1], [0, 0, -1], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]]
    a = [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]]
    b = [[0, 4, 1], [0, 5, 4], [0, 1, 5], [1, 4, 5]]
    mesh = mf.Mesh(v, a + b)
    assert mf.analyze(mesh).nonmanifold_edge_list.tolist() == [[0, 1]]
    out, report = split_nonmanifold(mesh)
    after = mf.analyze(out)
    assert (report.split_vertices, report.added_vertices) == (2, 2)
    assert after.closed and after.components == 2 and after.genus == (0, 0)
    assert_builds_halfedges(out)


def test_split_refuses_degenerate_faces_and_names_clean():
    mesh = mf.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 1, 1]], allow_degenerate_faces=True)
    with pytest.raises(DegenerateFaceError, match="clean") as error:
        split_nonmanifold(mesh)
    assert error.value.elements.tolist() == [1]


def test_split_keeps_attributes_unreferenced_vertices_and_the_input():
    mesh = bowtie()
    mesh = mf.Mesh(np.concatenate([mesh.vertices, [[9, 9, 9]]]), mesh.faces,
                   vertex_attributes={"label": np.arange(6)}, face_attributes={"part": [7, 8]},
                   corner_attributes={"uv": np.arange(12.0).reshape(6, 2)})
    before = mesh.face_indices.copy()
    out, report = split_nonmanifold(mesh)
    assert np.array_equal(mesh.face_indices, before)
    assert out.vertex_attributes["label"].tolist() == [0, 1, 2, 3, 4, 5, 0]
    assert out.face_attributes["part"].tolist() == [7, 8]
    assert np.array_equal(out.corner_attributes["uv"], mesh.corner_attributes["uv"])
    assert report.vertex_origin[5] == 5  # the unreferenced vertex maps to itself


def face_soups():
    """Random triangles and quads over a few vertices: bow-ties, books, mis-wound pairs, duplicates."""
    @st.composite
    def build(draw):
        n = draw(st.integers(3, 7))
        faces = draw(st.lists(st.integers(3, 4).flatmap(
            lambda k: st.permutations(range(n)).map(lambda p: list(p[:k]))), min_size=1, max_size=12))
        rng = np.random.default_rng(draw(st.integers(0, 2**31)))
        return mf.Mesh(rng.normal(size=(n, 3)), faces)

    return build()


@PROPERTY
@given(face_soups())
def test_split_of_any_face_soup_is_a_manifold_that_welds_back_exactly(mesh):
    out, report = split_nonmanifold(mesh)
    HalfEdges.from_mesh(out)
    origin = report.vertex_origin
    assert np.array_equal(origin[out.face_indices], mesh.face_indices)
    assert np.array_equal(out.face_offsets, mesh.face_offsets)
    assert np.array_equal(out.vertices, mesh.vertices[origin])
    fans = reference_fans([f.tolist() for f in mesh.polygons()])
    assert report.split_vertices == sum(c > 1 for c in fans.values())
    assert report.added_vertices == sum(c - 1 for c in fans.values())
    back = weld(out, report)
    assert np.array_equal(back.vertices, mesh.vertices) and np.array_equal(back.face_indices, mesh.face_indices)
    assert np.array_equal(weld(*split_nonmanifold(mesh)).face_indices, mesh.face_indices)


@PROPERTY
@given(face_soups())
def test_split_without_cutting_inconsistent_edges_is_manifold_and_orient_finishes_it(mesh):
    out, report = split_nonmanifold(mesh, cut_inconsistent=False)
    fans = reference_fans([f.tolist() for f in mesh.polygons()], cut_inconsistent=False)
    assert report.added_vertices == sum(c - 1 for c in fans.values())
    assert mf.analyze(out).manifold
    fixed, _ = repair(mesh)
    HalfEdges.from_mesh(fixed)


def test_weld_numbers_by_origin_and_takes_the_first_copy():
    mesh = mf.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], [[0, 1, 2], [3, 1, 2]],
                   vertex_attributes={"w": [10, 11, 12, 13]})
    out = weld(mesh, [2, 0, 1, 2])
    assert out.faces.tolist() == [[2, 0, 1], [2, 0, 1]]
    assert out.vertices.tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 0]]
    assert out.vertex_attributes["w"].tolist() == [11, 12, 10]
    with pytest.raises(ValueError, match="one non-negative integer per vertex"):
        weld(mesh, [0, 1])


# ---------------------------------------------------------------------- clean
def test_unwelded_cube_merges_to_eight_vertices_and_a_closed_sphere():
    soup = unwelded_cube()
    assert soup.n_vertices == 24 and mf.analyze(soup).components == 6
    out, report = clean(soup)
    assert (out.n_vertices, out.n_faces, report.merged_vertices) == (8, 6, 16)
    after = mf.analyze(out)
    assert after.euler == 2 and after.closed and after.genus == (0,)
    assert np.array_equal(out.vertices[out.faces], soup.vertices[soup.faces])  # nothing moved


def test_merge_distance_joins_jittered_vertices_and_zero_does_not():
    soup = unwelded_cube()
    jitter = np.random.default_rng(1).uniform(-1e-7, 1e-7, size=soup.vertices.shape)
    noisy = soup.copy_with(vertices=soup.vertices + jitter)
    assert clean(noisy)[0].n_vertices == 24
    out, report = clean(noisy, merge_distance=1e-5)
    assert out.n_vertices == 8 and mf.analyze(out).euler == 2
    assert np.array_equal(out.vertices, noisy.vertices[report.vertex_source])  # the lowest vertex of a group stays
    with pytest.raises(ValueError, match="merge_distance"):
        clean(noisy, merge_distance=-1)


def test_duplicate_faces_in_any_rotation_or_orientation_keep_the_first():
    v = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    mesh = mf.Mesh(v, [[0, 1, 2], [1, 2, 0], [2, 1, 0], [0, 1, 3]], face_attributes={"id": [0, 1, 2, 3]})
    out, report = clean(mesh)
    assert report.duplicate_faces == 2 and out.faces.tolist() == [[0, 1, 2], [0, 1, 3]]
    assert out.face_attributes["id"].tolist() == [0, 3]
    assert report.face_map.tolist() == [0, -1, -1, 1] and report.face_source.tolist() == [0, 3]


def test_faces_degenerate_after_merging_are_dropped_and_unreferenced_vertices_with_them():
    v = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [7, 7, 7]]  # 3 repeats 1; 4 is unused
    mesh = mf.Mesh(v, [[0, 1, 2], [1, 3, 2]], vertex_attributes={"id": [0, 1, 2, 3, 4]})
    out, report = clean(mesh)
    assert (report.merged_vertices, report.degenerate_faces, report.unreferenced_vertices) == (1, 1, 1)
    assert out.faces.tolist() == [[0, 1, 2]] and out.vertex_attributes["id"].tolist() == [0, 1, 2]
    assert report.vertex_map.tolist() == [0, 1, 2, 1, -1]
    kept, _ = clean(mesh, remove_degenerate=False, remove_unreferenced=False)
    assert kept.faces.tolist() == [[0, 1, 2], [1, 1, 2]] and kept.n_vertices == 4


def test_zero_area_faces_go_only_with_an_area_tolerance():
    v = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]]
    mesh = mf.Mesh(v, [[0, 1, 2], [0, 1, 3]], corner_attributes={"uv": np.arange(12.0).reshape(6, 2)})
    assert clean(mesh)[0].n_faces == 2
    out, report = clean(mesh, area_tolerance=1e-12)
    assert report.zero_area_faces == 1 and out.n_faces == 1 and out.n_vertices == 3
    assert out.corner_attributes["uv"].tolist() == [[6, 7], [8, 9], [10, 11]]


@st.composite
def dirty_soups(draw):
    """Faces over a few positions, some vertices sharing a position exactly."""
    n = draw(st.integers(3, 8))
    positions = draw(st.lists(st.integers(0, 3), min_size=n, max_size=n))
    v = np.array([[p, p * p, 0.5 * p] for p in positions], float) + np.array([[0, 0, 1.0]]) * (np.arange(n) % 2)[:, None]
    faces = draw(st.lists(st.permutations(range(n)).map(lambda p: list(p[:3])), min_size=1, max_size=10))
    return mf.Mesh(v, faces)


@PROPERTY
@given(dirty_soups())
def test_clean_matches_a_brute_force_reference(mesh):
    out, report = clean(mesh)
    kept, used = reference_clean(mesh.vertices, [f.tolist() for f in mesh.polygons()])
    assert report.face_source.tolist() == [fi for fi, _ in kept]
    assert report.vertex_source.tolist() == used
    assert out.faces.reshape(-1, 3).tolist() == [[used.index(v) for v in g] for _, g in kept]
    r = mf.analyze(out)
    assert r.duplicate_vertices == r.degenerate_faces == r.duplicate_faces == r.unreferenced_vertices == 0


# ---------------------------------------------------------------------- repair
def test_repair_reunites_a_mis_wound_pair_instead_of_cutting_it():
    out, report = repair(inconsistent_pair())
    assert report.split.added_vertices == 0 and report.orientation.flipped_faces == 1
    assert out.n_vertices == 4 and mf.analyze(out).components_edge == 1
    assert_builds_halfedges(out)
    cut, cut_report = repair(inconsistent_pair(), orient=False)
    assert cut_report.orientation is None and cut_report.split.inconsistent_edges == 1
    assert_builds_halfedges(cut)


def test_repair_cuts_a_moebius_band_where_no_orientation_agrees():
    band = moebius()
    assert not mf.analyze(band).oriented
    out, report = repair(band)
    assert report.orientation.non_orientable_patches == 1 and report.split.inconsistent_edges >= 1
    same_vertices = np.sort(report.split.vertex_origin[out.faces], axis=1) == np.sort(band.faces, axis=1)
    assert out.n_faces == band.n_faces and same_vertices.all()
    assert_builds_halfedges(out)


def test_repair_of_an_unwelded_scrambled_sphere_gives_the_sphere_back():
    sphere = mf.shapes.icosphere(2)
    scrambled = flip_faces(sphere, np.random.default_rng(0).random(sphere.n_faces) < 0.5)
    soup = mf.Mesh(scrambled.vertices[scrambled.face_indices], np.arange(scrambled.n_corners).reshape(-1, 3))
    out, report = repair(soup)
    assert out.n_vertices == sphere.n_vertices and report.clean.merged_vertices == soup.n_vertices - sphere.n_vertices
    assert out.volume == pytest.approx(sphere.volume)
    assert report.split.added_vertices == 0 and report.orientation.flipped_faces > 0
    json.dumps(report.to_dict())


# ---------------------------------------------------------------------- the shared meshes
@pytest.mark.shared
@pytest.mark.parametrize("name", REPAIRED_MESHES)
def test_repair_makes_every_shared_mesh_manifold_and_oriented(name):
    mesh = mf.load(shared_mesh(name))
    out, report = repair(mesh)
    after = mf.analyze(out)
    assert after.manifold and after.oriented and after.nonmanifold_edges == after.nonmanifold_vertices == 0
    assert after.degenerate_faces == after.duplicate_faces == after.unreferenced_vertices == 0
    assert out.n_faces == mesh.n_faces - report.clean.degenerate_faces - report.clean.duplicate_faces
    HalfEdges.from_mesh(out)


@pytest.mark.shared
@pytest.mark.parametrize("name", ["lato000.ply", "non_manif_hole.ply"])
def test_split_count_equals_the_manifests_non_manifold_vertices(name):
    path = shared_mesh(name)
    manifest = {m["name"]: m["stats"] for m in json.loads((Path(path).parent / "manifest.json").read_text())}
    mesh = mf.load(path)
    out, report = split_nonmanifold(mesh)
    assert report.split_vertices == manifest[name]["nonmanifold_vertices"] == mf.analyze(mesh).nonmanifold_vertices
    assert report.added_vertices == report.split_vertices  # each pinch here joins exactly two fans
    assert mf.analyze(out).nonmanifold_vertices == 0


@pytest.mark.shared
def test_conrod_keeps_every_face_but_the_three_duplicates_and_agrees_with_its_stored_normals():
    path = shared_mesh("conrod.stl")
    mesh = mf.load(path)
    out, report = repair(mesh)
    assert report.clean.duplicate_faces == 3 and report.split.nonmanifold_edges == 3
    raw = np.fromfile(path, dtype=np.uint8)
    record = np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    stored = np.frombuffer(raw[84: 84 + 50 * mesh.n_faces].tobytes(), dtype=record)["n"].astype(float)
    agree = np.einsum("ij,ij->i", out.face_normals, stored[report.clean.face_source]) > 0
    assert agree.mean() > 0.999


# ---------------------------------------------------------------------- the command
def run_cli(capsys, *args):
    code = main([*map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_repair_command_writes_a_manifold_mesh_and_says_what_it_did(capsys, tmp_path):
    out = tmp_path / "fixed.ply"
    code, text, _ = run_cli(capsys, "repair", mf.data.path("joined_tetrahedra"), "-o", out)
    assert code == 0 and "1 duplicate faces" in text and "cut 3 non-manifold" in text and "manifold" in text
    assert len(text.strip().splitlines()) == 2
    code, info, _ = run_cli(capsys, "info", out, "--json")
    report = json.loads(info)
    assert report["manifold"] and report["oriented"] and report["nonmanifold_edges"] == 0


def test_repair_command_json_nests_the_step_reports(capsys, tmp_path):
    code, text, _ = run_cli(capsys, "repair", mf.data.path("multibody"), "-o", tmp_path / "m.obj", "--json")
    report = json.loads(text)
    assert code == 0 and set(report) >= {"clean", "split", "orientation", "result", "warnings"}
    assert report["orientation"]["flipped_faces"] > 0 and report["result"]["manifold"]
    code, text, _ = run_cli(capsys, "repair", mf.data.path("multibody"), "-o", tmp_path / "n.obj", "--json",
                            "--no-split", "--no-orient")
    report = json.loads(text)
    assert report["split"] is None and report["orientation"] is None


def test_repair_command_warns_that_stl_welds_the_split_back(capsys, tmp_path):
    code, text, _ = run_cli(capsys, "repair", mf.data.path("joined_tetrahedra"), "-o", tmp_path / "t.stl")
    assert code == 0 and "STL stores no connectivity" in text


def test_repair_command_help_explains_every_option(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["repair", "--help"])
    text = capsys.readouterr().out
    assert exit_.value.code == 0
    for option in ("--merge-distance", "--no-split", "--no-orient", "--consistent-only", "--json", "--output"):
        assert option in text


def test_repair_command_on_a_missing_file_is_one_clear_line(capsys, tmp_path):
    code, _, err = run_cli(capsys, "repair", tmp_path / "nope.ply", "-o", tmp_path / "out.ply")
    assert code == 2 and "nope.ply" in err and "Traceback" not in err


@pytest.mark.shared
@pytest.mark.parametrize("name", REPAIRED_MESHES)
def test_info_reports_the_repaired_shared_meshes_manifold(capsys, tmp_path, name):
    out = tmp_path / (Path(name).stem + ".ply")
    assert run_cli(capsys, "repair", shared_mesh(name), "-o", out)[0] == 0
    report = json.loads(run_cli(capsys, "info", out, "--json")[1])
    assert report["manifold"] and report["oriented"] and report["nonmanifold_vertices"] == 0
