"""`meshforge smooth`: options per method, JSON report, errors (run through ``cli.main``)."""

import json

import numpy as np
import pytest

import meshforge as mf
from meshforge import shapes
from meshforge.cli import main
from meshforge.smoothing import METHODS


def run_smooth(capsys, *argv):
    code = main(["smooth", *map(str, argv)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


@pytest.fixture
def noisy_file(tmp_path):
    sphere = shapes.icosphere(3)
    rng = np.random.default_rng(0)
    noisy = sphere.copy_with(vertices=sphere.vertices * (1 + 0.01 * rng.standard_normal((sphere.n_vertices, 1))))
    path = tmp_path / "noisy.ply"
    mf.save(noisy, path)
    return path


@pytest.mark.parametrize("method", list(METHODS))
def test_every_method_writes_a_smoother_mesh_and_a_json_report(capsys, tmp_path, noisy_file, method):
    out = tmp_path / f"{method}.obj"
    code, stdout, _ = run_smooth(capsys, noisy_file, "-o", out, "--method", method, "--json")
    assert code == 0
    report = json.loads(stdout)
    assert report["method"] == method and report["output"] == str(out)
    assert report["vertices"] == report["moved_vertices"] == 642
    assert 0.8 < report["volume_ratio"] < 1.1   # a coarse sphere: plain Laplacian shrinks it
    radius = np.linalg.norm(mf.load(out).vertices, axis=1)
    noisy_radius = np.linalg.norm(mf.load(noisy_file).vertices, axis=1)
    assert radius.std() < noisy_radius.std()


def test_parameters_reach_the_smoother(capsys, tmp_path, noisy_file):
    _, stdout, _ = run_smooth(capsys, noisy_file, "-o", tmp_path / "t.ply", "--method", "taubin",
                              "--iterations", "3", "--lambda", "0.6307", "--mu", "-0.6732", "--weights",
                              "inverse-length", "--json")
    report = json.loads(stdout)
    assert report["iterations"] == 3
    assert report["details"] == pytest.approx({"lam": 0.6307, "mu": -0.6732, "pass_band": 1 / 0.6307 - 1 / 0.6732,
                                               "weights": "inverse-length"})


def test_text_output_names_the_file_and_the_volume_change(capsys, tmp_path, noisy_file):
    code, stdout, _ = run_smooth(capsys, noisy_file, "-o", tmp_path / "h.off", "--method", "hc")
    assert code == 0 and "h.off" in stdout and "volume x" in stdout


def test_options_that_do_not_apply_and_bad_values_are_errors(capsys, tmp_path, noisy_file):
    code, _, err = run_smooth(capsys, noisy_file, "-o", tmp_path / "g.ply", "--method", "global", "--iterations", "4")
    assert code == 2 and "--iterations does not apply to --method global" in err
    code, _, err = run_smooth(capsys, noisy_file, "-o", tmp_path / "t.ply", "--method", "taubin", "--mu", "0.6")
    assert code == 2 and "mu < -lam" in err
    assert not (tmp_path / "t.ply").exists()


def test_cotan_on_a_polygon_mesh_is_a_typed_error(tmp_path, capsys):
    path = tmp_path / "cube.obj"
    mf.save(shapes.cube(), path)
    code, _, err = run_smooth(capsys, path, "-o", tmp_path / "c.obj", "--method", "laplacian", "--weights", "cotan")
    assert code == 2 and "triangle" in err and "Traceback" not in err


def test_global_weights_have_their_own_names_and_the_old_ones_still_work(capsys, tmp_path, noisy_file):
    """--barycenter-weight / --anchor-weight reach global_laplacian_smoothing; --beta / --alpha with
    --method global still mean them, with a deprecation line; --alpha means nothing to taubin."""
    from meshforge.smoothing import global_laplacian_smoothing

    expected = global_laplacian_smoothing(mf.load(noisy_file), barycenter_weight=0.03, anchor_weight=2.0)
    for flags, deprecated in ((["--barycenter-weight", "0.03", "--anchor-weight", "2"], 0),
                              (["--beta", "0.03", "--alpha", "2"], 2)):
        out = tmp_path / f"global_{deprecated}.ply"
        code, _, err = run_smooth(capsys, noisy_file, "-o", out, "--method", "global", *flags)
        assert code == 0
        assert sum("deprecated" in line for line in err.splitlines()) == deprecated
        assert np.abs(mf.load(out).vertices - expected.vertices).max() < 1e-9
    code, _, err = run_smooth(capsys, noisy_file, "-o", tmp_path / "t.ply", "--method", "taubin", "--alpha", "0.5")
    assert code == 2 and "--alpha does not apply to --method taubin" in err


def test_json_report_is_the_only_output(capsys, tmp_path, noisy_file):
    code, out, err = run_smooth(capsys, noisy_file, "-o", tmp_path / "j.ply", "--method", "laplacian", "--json")
    assert code == 0 and json.loads(out)["method"] == "laplacian" and err == ""
