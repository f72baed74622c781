"""Metro-style surface distance against analytic cases (a polyhedron inscribed in a sphere), sampling, the CLI command."""

import json
import math

import numpy as np
import pytest

from meshforge import Mesh, save, shapes
from meshforge.cli import main
from meshforge.geometry.distance import sample_surface, surface_distance


def unit_sphere_distance(points):
    return np.abs(np.linalg.norm(points, axis=1) - 1.0)


def test_plane_offset_by_d_gives_exactly_d_in_every_figure():
    d = 0.37
    a = shapes.grid(12, 9, size=(2.0, 1.5))
    b = shapes.grid(5, 7, size=(2.0, 1.5))  # another tessellation of the same rectangle
    b = Mesh(b.vertices + [0, 0, d], b.triangles)
    report = surface_distance(a, b)
    for figures in (report.a_to_b, report.b_to_a, report.symmetric):
        for value in (figures.hausdorff, figures.mean, figures.rms):
            assert value == pytest.approx(d, abs=1e-12)
    assert report.diagonal == pytest.approx(2.5)
    assert report.a_to_b.hausdorff_relative == pytest.approx(d / 2.5, abs=1e-12)
    assert report.a_to_b.samples == 10 * a.n_faces and report.a_to_b.vertex_samples == a.n_vertices


def test_half_plane_one_sided_and_symmetric_figures():
    a = shapes.grid(10, 10)  # [0, 1]^2
    b = shapes.grid(5, 10, size=(0.5, 1.0))  # [0, 1/2] x [0, 1]
    report = surface_distance(a, b, samples=400_000)
    # from A: d = max(x − 1/2, 0): max 1/2, mean 1/8, RMS sqrt(1/24); from B: 0
    assert report.a_to_b.hausdorff == pytest.approx(0.5, abs=1e-12)  # reached at A's vertices x = 1
    assert report.a_to_b.mean == pytest.approx(1 / 8, rel=1e-2)
    assert report.a_to_b.rms == pytest.approx(math.sqrt(1 / 24), rel=1e-2)
    assert report.b_to_a.hausdorff == pytest.approx(0.0, abs=1e-12)
    # symmetric: integrals over A ∪ B (areas 1 and 1/2)
    assert report.symmetric.hausdorff == pytest.approx(0.5, abs=1e-12)
    assert report.symmetric.mean == pytest.approx((1 / 8) / 1.5, rel=1e-2)
    assert report.symmetric.rms == pytest.approx(math.sqrt((1 / 24) / 1.5), rel=1e-2)
    one_sided = surface_distance(a, b, samples=1000, symmetric=False)
    assert one_sided.b_to_a is None and one_sided.symmetric is None and one_sided.overall is one_sided.a_to_b


def test_icosphere_to_exact_sphere_matches_circumradius_formula_and_quadrature():
    """e(A, sphere) = max_f R − sqrt(R² − ρ_f²); mean = area-weighted face mean of R − |p|."""
    mesh = shapes.icosphere(2)
    report = surface_distance(mesh, unit_sphere_distance, samples=200 * mesh.n_faces, symmetric=False)
    corners = mesh.vertices[mesh.triangles]
    sides = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2)
    rho = sides.prod(axis=1) / (4 * mesh.face_areas)
    exact_max = np.max(1 - np.sqrt(1 - rho**2))
    assert exact_max * 0.97 <= report.a_to_b.hausdorff <= exact_max + 1e-12
    # midpoint rule on the n² equal sub-triangles of each face
    n = 40
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    up, down = i + j <= n - 1, i + j <= n - 2
    u = np.concatenate([(i[up] + 1 / 3) / n, (i[down] + 2 / 3) / n])
    v = np.concatenate([(j[up] + 1 / 3) / n, (j[down] + 2 / 3) / n])
    points = np.einsum("qk,fkd->fqd", np.stack([1 - u - v, u, v], axis=1), corners)
    per_face = (1 - np.linalg.norm(points, axis=2)).mean(axis=1)
    exact_mean = np.sum(per_face * mesh.face_areas) / mesh.area
    assert report.a_to_b.mean == pytest.approx(exact_mean, rel=1e-2)


def test_function_target_needs_one_sided():
    with pytest.raises(ValueError, match="symmetric=False"):
        surface_distance(shapes.icosphere(1), unit_sphere_distance)


def test_sample_surface_is_area_uniform_and_reproducible():
    # two triangles of areas 1 and 3 in the plane z = 0
    mesh = Mesh([[0, 0, 0], [2, 0, 0], [0, 1, 0], [3, 0, 0], [5, 0, 0], [3, 3, 0]], [[0, 1, 2], [3, 4, 5]])
    points, faces = sample_surface(mesh, count=40_000, seed=3)
    assert np.mean(faces == 1) == pytest.approx(0.75, abs=0.01)
    for f in (0, 1):
        np.testing.assert_allclose(points[faces == f].mean(axis=0), mesh.vertices[mesh.triangles[f]].mean(axis=0),
                                   atol=0.02)
    # every point lies in its face: non-negative barycentric coordinates
    a, b, c = (mesh.vertices[mesh.triangles[faces, k]] for k in range(3))
    cross = lambda u, v: u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]  # noqa: E731
    for p, q in ((a, b), (b, c), (c, a)):
        assert np.all(cross(q - p, points - p) >= -1e-12)
    again, _ = sample_surface(mesh, count=40_000, seed=3)
    np.testing.assert_array_equal(points, again)
    assert len(sample_surface(mesh, density=100.0)[0]) == 400
    assert len(sample_surface(mesh)[0]) == 20


def test_report_to_dict_is_plain_json():
    report = surface_distance(shapes.icosphere(1), shapes.icosphere(2))
    d = json.loads(json.dumps(report.to_dict()))
    assert set(d) == {"diagonal", "a_to_b", "b_to_a", "symmetric"}
    assert set(d["symmetric"]) >= {"hausdorff", "mean", "rms", "hausdorff_relative", "samples"}


def _run_cli(argv, capsys):
    assert main(["distance", *map(str, argv)]) == 0
    return capsys.readouterr().out


def test_cli_prints_both_directions_and_json(tmp_path, capsys):
    a, b = tmp_path / "a.off", tmp_path / "b.obj"
    save(shapes.grid(4, 4), a)
    save(Mesh(shapes.grid(3, 3, quads=True).vertices + [0, 0, 0.5], shapes.grid(3, 3, quads=True).faces), b)
    text = _run_cli([str(a), str(b), "--samples", "500"], capsys)
    assert "A -> B" in text and "B -> A" in text and "symmetric" in text
    assert "0.5 (35.36%)" in text
    data = json.loads(_run_cli([str(a), str(b), "--json", "--one-sided"], capsys))
    assert data["a_to_b"]["hausdorff"] == pytest.approx(0.5) and data["b_to_a"] is None
