"""The pass engine of ``decimate`` (``engine="passes"``): passes of endpoint-disjoint QEM collapses.

Oracles: invariants (closed manifold, Euler characteristic, orientation, no flipped faces, the
boundary vertex set, the non-manifold spots of the input), the face target, and the quality of
the greedy engine on the same input (RMS of the Metro distance within a few per cent).
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_mesh
from test_decimation import _book_of_sheets, _boundary_edge_mask, bumpy_sphere, flipped_faces

import meshforge as mf
from meshforge import shapes
from meshforge.decimation import decimate
from meshforge.errors import ParameterError
from meshforge.geometry.distance import surface_distance


@pytest.mark.parametrize("ratio", [0.2, 0.02])
def test_passes_keep_a_closed_manifold_of_euler_characteristic_two_and_reach_the_target(ratio):
    m = bumpy_sphere(4)  # 5,120 faces
    target = round(ratio * m.n_faces)
    out, result = decimate(m, target_faces=target, engine="passes")
    assert result.reached and result.stop_reason == "target reached"
    assert target - 1 <= out.n_faces <= target  # a collapse removes two faces of a closed mesh
    report = mf.analyze(out)
    assert report.manifold and report.closed and report.oriented
    assert report.euler == 2
    assert flipped_faces(m, out) == 0


@pytest.mark.parametrize("ratio", [0.1, 0.02])
def test_passes_match_the_greedy_engines_rms_error(ratio):
    """The RMS Metro distance of the pass engine is within 5 % of the greedy order's (or lower)."""
    m = bumpy_sphere(4)
    greedy, _ = decimate(m, ratio=ratio)
    passes, _ = decimate(m, ratio=ratio, engine="passes")
    rms_greedy = surface_distance(m, greedy).symmetric.rms
    rms_passes = surface_distance(m, passes).symmetric.rms
    assert rms_passes <= 1.05 * rms_greedy


def test_passes_keep_the_boundary_exactly_and_carry_vertex_attributes():
    g = shapes.grid(14, 14)
    v = g.vertices.copy()
    v[:, 2] = 0.1 * np.sin(4 * v[:, 0]) * np.cos(3 * v[:, 1])
    # a linear attribute: interpolation along the collapsed edges reproduces it at every output vertex
    g = g.copy_with(vertices=v, vertex_attributes={"ramp": 2.0 * v[:, 0] - v[:, 1]})
    boundary = {tuple(p) for p in v[np.unique(g.edges[_boundary_edge_mask(g)])]}
    out, result = decimate(g, ratio=0.3, keep_boundary=True, engine="passes")
    assert result.reached
    report = mf.analyze(out)
    assert report.manifold and report.boundary_loops == 1
    assert {tuple(p) for p in out.vertices[np.unique(out.edges[_boundary_edge_mask(out)])]} == boundary
    ramp = out.vertex_attributes["ramp"]
    moved = out.vertices
    # the placement is projected onto the edge for the interpolation: exact for the x and y of
    # points on the segment, so compare with the value at the output position only loosely
    assert np.allclose(ramp, 2.0 * moved[:, 0] - moved[:, 1], atol=0.05)


def test_passes_keep_the_cube_corners_and_a_plane_at_zero_error():
    from test_decimation import cube_grid

    m = cube_grid(8)
    out, result = decimate(m, target_faces=12, engine="passes")
    assert result.reached and out.n_faces == 12
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    assert np.abs(np.sort(out.vertices, axis=0) - np.sort(corners, axis=0)).max() < 1e-9


def test_passes_stop_at_max_error():
    m = bumpy_sphere(3)
    out, result = decimate(m, max_error=1e-3, engine="passes")
    assert result.stop_reason == "max_error reached"
    assert result.max_error <= 1e-3
    assert mf.analyze(out).manifold


def test_passes_on_nonmanifold_input_keep_its_defects():
    m = _book_of_sheets()
    before = mf.analyze(m)
    out, result = decimate(m, ratio=0.2, engine="passes")
    after = mf.analyze(out)
    assert result.reached and result.locked_cut_vertices > 0
    assert (after.nonmanifold_edges, after.nonmanifold_vertices) == (before.nonmanifold_edges,
                                                                    before.nonmanifold_vertices)


def test_passes_refuse_the_options_they_do_not_support():
    m = bumpy_sphere(2)
    for options in (dict(cost="melax"), dict(min_angle=10.0), dict(max_valence=8), dict(record=True),
                    dict(parts=4)):
        with pytest.raises(ParameterError, match="engine='passes'"):
            decimate(m, ratio=0.5, engine="passes", **options)
    with pytest.raises(ParameterError, match="engine"):
        decimate(m, ratio=0.5, engine="heap")


def test_passes_on_the_shared_bunny_stay_manifold_at_greedy_quality():
    path = shared_mesh("bunny.obj")
    m = mf.load(path)
    m = mf.Mesh(m.vertices, m.faces)
    greedy, _ = decimate(m, target_faces=660)
    passes, result = decimate(m, target_faces=660, engine="passes")
    assert result.reached
    report = mf.analyze(passes)
    assert report.manifold and report.closed and report.euler == mf.analyze(m).euler
    assert surface_distance(m, passes).symmetric.rms <= 1.05 * surface_distance(m, greedy).symmetric.rms


def test_precompile_tour_compiles_the_pass_engine():
    """After the tour, pass-engine runs with locks, attributes and a cut input compile nothing anew."""
    from meshforge.decimation import _passes, precompile_tour

    precompile_tour()
    before = len(_passes.run_passes.signatures)
    g = shapes.grid(6, 6)
    g = g.copy_with(vertex_attributes={"rgb": np.abs(g.vertices)})
    decimate(g, ratio=0.5, engine="passes", keep_boundary=True)
    decimate(g, ratio=0.5, engine="passes", feature_angle=20.0, max_error=0.5)
    decimate(_book_of_sheets(6), ratio=0.5, engine="passes")
    assert len(_passes.run_passes.signatures) == before
