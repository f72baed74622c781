"""``meshforge remesh``: the command writes a remeshed file, reports it as JSON, and refuses options
that do not apply (one error line, exit 2)."""

from __future__ import annotations

import json

import meshforge as mf
from meshforge import shapes
from meshforge.cli import main


def test_remesh_writes_the_mesh_and_a_json_report(tmp_path, capsys):
    source, out = tmp_path / "torus.ply", tmp_path / "out.ply"
    mf.save(shapes.torus(n_major=40, n_minor=8), source)
    assert main(["remesh", str(source), "-o", str(out), "--relative", "0.8", "--iterations", "3", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    remeshed = mf.load(out)
    assert report["faces_after"] == remeshed.n_faces
    assert report["method"] == "isotropic" and report["iterations"] == 3
    assert 0 < report["quality"]["q_mean"] <= 1
    assert remeshed.n_vertices - len(remeshed.edges) + remeshed.n_faces == 0  # still a torus


def test_remesh_adaptive_and_its_options(tmp_path, capsys):
    source, out = tmp_path / "sphere.obj", tmp_path / "out.obj"
    mf.save(shapes.icosphere(3), source)
    assert main(["remesh", str(source), "-o", str(out), "--adaptive", "--max-error", "0.002", "--iterations", "2",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["method"] == "adaptive"


def test_remesh_refuses_options_that_do_not_apply(tmp_path, capsys):
    source, out = tmp_path / "sphere.obj", tmp_path / "out.obj"
    mf.save(shapes.icosphere(1), source)
    assert main(["remesh", str(source), "-o", str(out), "--max-error", "0.1"]) == 2
    assert "--max-error applies only with --adaptive" in capsys.readouterr().err
    assert main(["remesh", str(source), "-o", str(out), "--adaptive", "--edge-length", "0.1"]) == 2
    assert "--adaptive takes" in capsys.readouterr().err
    assert not out.exists()
