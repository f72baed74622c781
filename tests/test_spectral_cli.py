"""``meshforge spectral`` and ``meshforge sharpen``: output files and JSON reports agree with the library."""

from __future__ import annotations

import json

import numpy as np

import meshforge as mf
from meshforge import shapes
from meshforge.cli import main
from meshforge.filters import sharpen
from meshforge.spectral import low_pass


def _run(argv, capsys):
    code = main([str(a) for a in argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_spectral_with_every_mode_writes_the_input_back(tmp_path, capsys):
    sphere = shapes.icosphere(1)   # 42 vertices: the dense solver takes all of them
    source, out = tmp_path / "in.ply", tmp_path / "out.ply"
    mf.save(sphere, source)
    code, stdout, _ = _run(["spectral", source, "-o", out, "--modes", sphere.n_vertices, "--json"], capsys)
    assert code == 0
    report = json.loads(stdout)
    assert report["modes"] == 42 and report["method"] == "dense" and report["error"] < 1e-12
    assert len(report["eigenvalues"]) == 42 and abs(report["eigenvalues"][0]) < 1e-9
    assert np.abs(mf.load(out).vertices - sphere.vertices).max() < 1e-9


def test_spectral_low_pass_file_matches_the_library(tmp_path, capsys):
    mesh = shapes.icosphere(2)
    source, out = tmp_path / "in.ply", tmp_path / "out.ply"
    mf.save(mesh, source)
    assert _run(["spectral", source, "-o", out, "--modes", 9], capsys)[0] == 0
    assert np.allclose(mf.load(out).vertices, low_pass(mf.load(source), modes=9).vertices, atol=1e-6)


def test_spectral_enhance_reports_its_band_and_gain(tmp_path, capsys):
    mesh = shapes.icosphere(2)
    source, out = tmp_path / "in.ply", tmp_path / "out.ply"
    mf.save(mesh, source)
    code, stdout, _ = _run(["spectral", source, "-o", out, "--modes", 20, "--filter", "enhance", "--band", 4, 19,
                            "--gain", 1.5, "--json"], capsys)
    assert code == 0
    report = json.loads(stdout)
    assert report["filter"] == "enhance" and report["details"]["band"] == [4, 19] and report["details"]["gain"] == 1.5


def test_spectral_refuses_band_without_enhance_and_too_many_modes(tmp_path, capsys):
    source, out = tmp_path / "in.ply", tmp_path / "out.ply"
    mf.save(shapes.icosphere(1), source)
    code, _, err = _run(["spectral", source, "-o", out, "--modes", 5, "--band", 1, 3], capsys)
    assert code == 2 and "--band applies only to --filter enhance" in err
    code, _, err = _run(["spectral", source, "-o", out, "--modes", 43], capsys)
    assert code == 2 and "modes must lie in 1..42" in err
    assert not out.exists()


def test_sharpen_file_matches_the_library_and_reports_the_strength(tmp_path, capsys):
    mesh = shapes.icosphere(2)
    mesh = mesh.copy_with(vertices=mesh.vertices * (1 + 0.01 * np.sin(7 * mesh.vertices[:, :1])))
    source, out = tmp_path / "in.ply", tmp_path / "out.ply"
    mf.save(mesh, source)
    code, stdout, _ = _run(["sharpen", source, "-o", out, "--strength", 1.5, "--lambda", 0.3, "--json"], capsys)
    assert code == 0
    report = json.loads(stdout)
    assert report["strength"] == 1.5 and report["smoothing"]["lam"] == 0.3 and report["iterations"] == 1
    expected = sharpen(mf.load(source), strength=1.5, lam=0.3).vertices
    assert np.allclose(mf.load(out).vertices, expected, atol=1e-6)


def test_sharpen_refuses_an_option_of_another_smoother(tmp_path, capsys):
    source, out = tmp_path / "in.ply", tmp_path / "out.ply"
    mf.save(shapes.icosphere(1), source)
    code, _, err = _run(["sharpen", source, "-o", out, "--mu", -0.6], capsys)
    assert code == 2 and "--mu does not apply to --method laplacian" in err


def test_sharpen_and_spectral_run_as_pipeline_steps(tmp_path, capsys):
    mesh = shapes.icosphere(2)
    source, out, pipeline = tmp_path / "in.ply", tmp_path / "out.ply", tmp_path / "steps.toml"
    mf.save(mesh, source)
    pipeline.write_text('[[step]]\ncommand = "spectral"\nmodes = 30\n\n[[step]]\ncommand = "sharpen"\nstrength = 0.5\n')
    assert _run(["run", pipeline, source, "-o", out], capsys)[0] == 0
    expected = sharpen(low_pass(mf.load(source), modes=30), strength=0.5).vertices
    assert np.allclose(mf.load(out).vertices, expected, atol=1e-6)
