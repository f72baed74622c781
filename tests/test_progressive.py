"""Progressive meshes: records from the decimation engine, replay both ways, exact refinement, files."""

from __future__ import annotations

import numpy as np

import meshforge as mf
from meshforge import shapes
from meshforge.decimation import decimate
from meshforge.progressive import ProgressiveMesh


def bumpy(subdivisions=3):
    s = shapes.icosphere(subdivisions)
    v = s.vertices
    return s.copy_with(vertices=v * (1.0 + 0.1 * np.sin(3 * v[:, 0]) * np.cos(2 * v[:, 1]))[:, None])


def test_coarsest_level_is_the_decimated_mesh_and_refining_reproduces_the_input():
    m = bumpy(3)
    out, result = decimate(m, ratio=0.1, record=True)
    pm = ProgressiveMesh(m.vertices, m.triangles, result.records)
    assert pm.n_levels == result.collapses
    coarse = pm.mesh(level=pm.n_levels)
    assert coarse.n_faces == out.n_faces
    assert np.allclose(np.sort(coarse.vertices, axis=0), np.sort(out.vertices, axis=0))
    full = pm.mesh(level=0)
    assert np.array_equal(full.vertices, m.vertices) and np.array_equal(full.triangles, m.triangles)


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


def test_precompile_tour_runs():
    from meshforge.progressive import precompile_tour

    precompile_tour()
