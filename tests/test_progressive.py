"""Progressive meshes: records from the decimation engine, replay both ways, exact refinement, files,
non-manifold inputs, and records checked against the arrays they index."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_mesh

import meshforge as mf
from meshforge import shapes
from meshforge.decimation import decimate
from meshforge.errors import ParameterError
from meshforge.progressive import ProgressiveMesh


def bumpy(subdivisions=3):
    s = shapes.icosphere(subdivisions)
    v = s.vertices
    return s.copy_with(vertices=v * (1.0 + 0.1 * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1]))[:, None])


def rows(a):
    """The rows of ``a`` sorted as whole rows (lexicographically), not column by column."""
    a = np.asarray(a)
    return a[np.lexsort(a.T[::-1])]


def mesh_rows(mesh):
    """(vertex rows, face rows) of a mesh independent of its vertex and face order and of where each
    face's corner list starts: vertices sorted as rows; each face as the ranks of its corners
    among those rows, rotated to start at the smallest rank (winding kept), then sorted as rows."""
    order = np.lexsort(mesh.vertices.T[::-1])
    rank = np.empty(mesh.n_vertices, np.int64)
    rank[order] = np.arange(mesh.n_vertices)
    faces = rank[mesh.triangles]
    shift = faces.argmin(axis=1)
    faces = np.stack([np.roll(f, -k) for f, k in zip(faces, shift)]) if len(faces) else faces
    return mesh.vertices[order], rows(faces)


def assert_same_mesh(a, b):
    va, fa = mesh_rows(a)
    vb, fb = mesh_rows(b)
    assert np.array_equal(va, vb) and np.array_equal(fa, fb)


def test_coarsest_level_is_the_decimated_mesh_and_refining_reproduces_the_input():
    m = bumpy(3)
    out, result = decimate(m, ratio=0.1, record=True)
    pm = ProgressiveMesh(m.vertices, m.triangles, result.records)
    assert pm.n_levels == result.collapses
    coarse = pm.mesh(level=pm.n_levels)
    assert coarse.n_faces == out.n_faces
    assert np.array_equal(coarse.vertices, out.vertices)  # the same vertices, in the same order
    assert_same_mesh(coarse, out)
    full = pm.mesh(level=0)
    assert np.array_equal(full.vertices, m.vertices) and np.array_equal(full.triangles, m.triangles)


def test_rows_are_compared_as_rows():
    """The comparison the tests use tells a vertex set from its columns shuffled apart."""
    a = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 1.0]])
    b = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])  # same columns as sets, other points
    assert np.array_equal(np.sort(a, axis=0), np.sort(b, axis=0))
    assert not np.array_equal(rows(a), rows(b))


def test_any_level_both_directions_is_manifold():
    m = bumpy(3)
    pm = ProgressiveMesh.build(m)
    assert pm.min_faces == 4  # down to a tetrahedron
    for faces in (2000, 100, 1500, 4, 640, 2560):
        lod = pm.mesh(faces=faces)
        assert lod.n_faces <= faces
        report = mf.analyze(lod)
        assert report.manifold and report.closed and report.euler == 2
    # going up and down gives the same meshes as going straight there
    a = pm.mesh(faces=300)
    pm.set_level(0)
    b = pm.mesh(faces=300)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.triangles, b.triangles)
    assert pm.mesh(faces=pm.max_faces).n_faces == m.n_faces


@pytest.mark.parametrize("faces", [900, 300, 60])
def test_a_level_is_what_decimate_gives_at_that_face_count(faces):
    m = bumpy(3)
    pm = ProgressiveMesh.build(m)
    out, result = decimate(m, target_faces=faces)
    assert result.reached
    lod = pm.mesh(faces=faces)
    assert lod.n_faces == out.n_faces
    assert np.array_equal(lod.vertices, out.vertices)
    assert_same_mesh(lod, out)


def test_save_load_and_lods(tmp_path):
    m = bumpy(2)
    pm = ProgressiveMesh.build(m, keep_boundary=True)
    path = tmp_path / "sphere.pm"
    pm.save(path)
    again = ProgressiveMesh.load(path)
    assert again.n_levels == pm.n_levels
    chain = again.lods([320, 160, 80])
    assert [c.n_faces <= n for c, n in zip(chain, [320, 160, 80])] == [True] * 3
    assert np.array_equal(again.mesh(level=0).triangles, m.triangles)


def test_records_grow_past_their_first_buffer():
    grid = shapes.grid(30, 30)  # boundary collapses remove one face: more records than F/2
    _, result = decimate(grid, target_faces=2, record=True)
    pm = ProgressiveMesh(grid.vertices, grid.triangles, result.records)
    assert pm.mesh(level=pm.n_levels).n_faces == result.faces_after
    assert np.array_equal(pm.mesh(level=0).triangles, grid.triangles)


# ---------------------------------------------------------------------- non-manifold input
def book(n=6, pages=3):
    """``pages`` wavy n × n sheets around one spine: the spine's n edges have ``pages`` faces each."""
    x = np.linspace(0.0, 1.0, n + 1)
    vertices = [np.stack([x, np.zeros(n + 1), np.zeros(n + 1)], axis=1)]
    faces = []
    for k in range(pages):
        angle = 2 * np.pi * k / pages
        ids = np.empty((n + 1, n + 1), np.int64)
        ids[:, 0] = np.arange(n + 1)  # the spine
        start = sum(len(v) for v in vertices)
        ids[:, 1:] = start + np.arange((n + 1) * n).reshape(n + 1, n)
        r = np.linspace(0.0, 0.5, n + 1)[1:]
        xx, rr = np.meshgrid(x, r, indexing="ij")
        bend = 0.03 * np.sin(7 * xx + k)
        page = np.stack([xx, rr * np.cos(angle) - bend * np.sin(angle), rr * np.sin(angle) + bend * np.cos(angle)],
                        axis=2)
        vertices.append(page.reshape(-1, 3))
        a, b, c, d = ids[:-1, :-1], ids[1:, :-1], ids[1:, 1:], ids[:-1, 1:]
        faces += [np.stack([a, b, c], axis=2).reshape(-1, 3), np.stack([a, c, d], axis=2).reshape(-1, 3)]
    return mf.Mesh(np.concatenate(vertices), np.concatenate(faces))


@pytest.mark.parametrize("which", ["book", "joined_tetrahedra", "non_manif_hole.ply", "lato000.ply"])
def test_nonmanifold_input_coarsens_and_refines_back_to_itself_exactly(which):
    if which == "book":
        m = book()
    elif which == "joined_tetrahedra":
        m = mf.data.load("joined_tetrahedra")
    else:
        loaded = mf.load(shared_mesh(which))
        m = mf.Mesh(loaded.vertices, loaded.faces)
    before = mf.analyze(m)
    assert not before.manifold
    out, result = decimate(m, ratio=0.1, record=True)
    assert "vertex_origin" in result.records  # decimate worked on a cut copy
    pm = ProgressiveMesh(m.vertices, m.triangles, result.records)
    coarse = pm.mesh(level=pm.n_levels)
    assert_same_mesh(coarse, out)
    after = mf.analyze(coarse)
    assert (after.nonmanifold_edges, after.nonmanifold_vertices) == (before.nonmanifold_edges,
                                                                    before.nonmanifold_vertices)
    middle = pm.mesh(level=pm.n_levels // 2)
    assert mf.analyze(middle).nonmanifold_edges == before.nonmanifold_edges
    full = pm.mesh(level=0)  # every vertex split undone: the input, unused vertices and all
    assert np.array_equal(full.vertices, m.vertices) and np.array_equal(full.triangles, m.triangles)
    faces = (m.n_faces + out.n_faces) // 2
    target, _ = decimate(m, target_faces=faces, parts=1)  # one piece, as recording runs (lato000 has 87k faces)
    assert_same_mesh(pm.mesh(faces=faces), target)


def test_a_saved_nonmanifold_progressive_mesh_keeps_its_cut(tmp_path):
    m = mf.data.load("joined_tetrahedra")
    pm = ProgressiveMesh.build(m)
    pm.save(tmp_path / "t.pm")
    again = ProgressiveMesh.load(tmp_path / "t.pm")
    assert_same_mesh(again.mesh(level=again.n_levels), pm.mesh(level=pm.n_levels))
    assert np.array_equal(again.mesh(level=0).triangles, m.triangles)


# ---------------------------------------------------------------------- records checked before replay
def test_records_that_do_not_fit_the_mesh_are_refused_before_any_replay():
    m = mf.data.load("joined_tetrahedra")
    _, result = decimate(m, ratio=0.5, record=True)
    records = result.records
    assert records["collapses"][:, :2].max() >= m.n_vertices  # ids of the cut copy's extra vertices
    plain = {k: records[k] for k in ("collapses", "positions", "offsets", "faces")}
    with pytest.raises(ParameterError, match="vertex_origin"):
        ProgressiveMesh(m.vertices, m.triangles, plain)  # the cut's ids on the input's arrays
    with pytest.raises(ParameterError, match="another mesh"):
        ProgressiveMesh(m.vertices, m.triangles[::-1], records)
    s = bumpy(1)
    _, result = decimate(s, ratio=0.5, record=True)
    good = result.records
    for key, change, match in (("collapses", (0, 1, s.n_vertices), "vertices"),
                               ("collapses", (0, 2, s.n_faces), "faces"),
                               ("faces", (0, None, -3), "changed faces"),
                               ("offsets", (1, None, -1), "offsets")):
        bad = {k: np.array(v) for k, v in good.items()}
        row, column, value = change
        if column is None:
            bad[key][row] = value
        else:
            bad[key][row, column] = value
        with pytest.raises(ParameterError, match=match):
            ProgressiveMesh(s.vertices, s.triangles, bad)


def test_replay_kernels_return_the_bad_record_instead_of_writing_past_the_arrays():
    from meshforge.progressive import _coarsen, _refine

    s = bumpy(1)
    _, result = decimate(s, ratio=0.5, record=True)
    r = result.records
    collapses = r["collapses"].copy()
    collapses[2, 0] = s.n_vertices + 5
    faces, alive, points = s.triangles.astype(np.int32).copy(), np.ones(s.n_faces, np.bool_), s.vertices.copy()
    args = (faces, alive, points, collapses, r["positions"], r["offsets"], r["faces"])
    assert _coarsen(*args, 0, len(collapses)) == 2
    assert _refine(*args, 2, 0) == -1  # records 1 and 0 are fine
    assert _refine(*args, 3, 0) == 2


# ---------------------------------------------------------------------- command line
def _cli(argv):
    from meshforge.cli import main

    return main([str(a) for a in argv])


@pytest.mark.parametrize("name", ["sphere", "joined_tetrahedra"])
def test_lod_gives_what_decimate_gives_at_the_same_face_count(tmp_path, name):
    m = bumpy(3) if name == "sphere" else mf.data.load("joined_tetrahedra")
    source = tmp_path / "in.ply"
    mf.save(m, source)
    faces = 400 if name == "sphere" else 6
    assert _cli(["decimate", source, "-o", tmp_path / "direct.ply", "--target-faces", faces]) == 0
    assert _cli(["decimate", source, "-o", tmp_path / "coarse.ply", "--ratio", "0.05", "--progressive",
                 tmp_path / "in.pm"]) == 0
    assert _cli(["lod", tmp_path / "in.pm", "-o", tmp_path / "lod.ply", "--target-faces", faces]) == 0
    direct, lod = mf.load(tmp_path / "direct.ply"), mf.load(tmp_path / "lod.ply")
    assert direct.n_faces == lod.n_faces <= faces
    assert_same_mesh(lod, direct)


def test_lod_options(tmp_path, capsys):
    import json

    m = bumpy(2)
    pm = ProgressiveMesh.build(m)
    pm.save(tmp_path / "s.pm")
    assert _cli(["lod", tmp_path / "s.pm", "-o", tmp_path / "a.ply", "--target-faces", 100, "--ascii",
                 "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["faces"] <= 100 and report["faces_asked"] == 100
    assert (tmp_path / "a.ply").read_bytes().startswith(b"ply\nformat ascii")
    assert _cli(["lod", tmp_path / "s.pm", "-o", tmp_path / "b.ply", "--faces", 100]) == 0  # the old spelling
    captured = capsys.readouterr()
    assert "--faces is deprecated" in captured.err and "--target-faces" in captured.err
    assert mf.load(tmp_path / "b.ply").n_faces == report["faces"]
    assert _cli(["lod", tmp_path / "s.pm", "-o", tmp_path / "c.ply", "--target-faces", -1]) == 2
    assert "target-faces" in capsys.readouterr().err
    (tmp_path / "broken.pm").write_bytes(b"not a progressive mesh")
    assert _cli(["lod", tmp_path / "broken.pm", "-o", tmp_path / "d.ply", "--target-faces", 10]) == 2


def test_precompile_tour_runs():
    from meshforge.progressive import precompile_tour

    precompile_tour()
