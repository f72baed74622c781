"""`meshforge subdivide`, run through the command line's one entry point (``cli.main``)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import meshforge as mf
from meshforge.cli import main
from meshforge.subdivision import catmull_clark, loop


def run(argv, capsys=None):
    return main(["subdivide", *map(str, argv)])


@pytest.fixture
def capsule(tmp_path):
    path = tmp_path / "capsule.obj"
    mf.save(mf.data.load("hole_capsule"), path)
    return path


def test_subdivide_writes_the_scheme_result_and_a_json_report(capsule, tmp_path, capsys):
    out = tmp_path / "cc.ply"
    assert run([str(capsule), "-o", str(out), "--scheme", "catmull-clark", "--levels", "2", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    expected = catmull_clark(mf.load(capsule), levels=2)
    assert (report["vertices"], report["faces"]) == (expected.n_vertices, expected.n_faces)
    written = mf.load(out)
    assert np.abs(written.vertices - expected.vertices).max() < 1e-6
    assert np.array_equal(written.faces, expected.faces)


def test_subdivide_reads_a_crease_file_and_a_feature_angle(capsule, tmp_path, capsys):
    mesh = mf.load(capsule).triangulate()
    tri = tmp_path / "tri.off"
    mf.save(mesh, tri)
    edges = mesh.edges[:6]
    creases = tmp_path / "creases.txt"
    creases.write_text("# i j sharpness\n" + "\n".join(f"{i} {j} 2.5" for i, j in edges[:3])
                       + "\n" + "\n".join(f"{i},{j}" for i, j in edges[3:]) + "\n")
    out = tmp_path / "loop.obj"
    assert run([str(tri), "-o", str(out), "--scheme", "loop", "--levels", "2", "--creases", str(creases),
                "--feature-angle", "60", "--vertex-rule", "warren"]) == 0
    sharp = np.column_stack([edges, [2.5, 2.5, 2.5, np.inf, np.inf, np.inf]])
    expected = loop(mesh, levels=2, creases=sharp, feature_angle=60, vertex_rule="warren")
    assert np.abs(mf.load(out).vertices - expected.vertices).max() < 1e-6
    assert "wrote" in capsys.readouterr().out


def test_subdivide_reports_bad_input_in_one_line(capsule, tmp_path, capsys):
    out = str(tmp_path / "x.obj")
    assert run([str(capsule), "-o", out, "--scheme", "loop"]) == 2  # the CLI main prints it as one line
    assert "triangulate" in capsys.readouterr().err
    assert run([str(capsule), "-o", out, "--scheme", "sqrt3", "--triangulate", "--levels", "2"]) == 0
    assert run([str(capsule), "-o", out, "--scheme", "butterfly", "--feature-angle", "30"]) == 2
    assert "apply to loop and catmull-clark" in capsys.readouterr().err
    assert run([str(capsule), "-o", out, "--scheme", "catmull-clark", "--shape-factor", "0.5"]) == 2
    assert "--shape-factor applies to --scheme phong" in capsys.readouterr().err
    bad = tmp_path / "bad.txt"
    bad.write_text("0 88\n")  # not an edge
    assert run([str(capsule), "-o", out, "--scheme", "catmull-clark", "--creases", str(bad)]) == 2
    assert "not edges" in capsys.readouterr().err
    bad.write_text("0 x\n")
    assert run([str(capsule), "-o", out, "--scheme", "catmull-clark", "--creases", str(bad)]) == 2
    assert "line 1" in capsys.readouterr().err


def test_old_option_names_still_work_with_a_one_line_notice(capsule, tmp_path, capsys):
    """--crease-angle, --beta (loop) and --alpha (phong) are hidden aliases of --feature-angle,
    --vertex-rule and --shape-factor: same result, one deprecation line each on stderr."""
    tri = tmp_path / "tri.off"
    mf.save(mf.load(capsule).triangulate(), tri)
    for old, new, scheme in ((["--crease-angle", "40", "--beta", "warren"],
                              ["--feature-angle", "40", "--vertex-rule", "warren"], "loop"),
                             (["--alpha", "0.5"], ["--shape-factor", "0.5"], "phong")):
        paths = tmp_path / f"old_{scheme}.obj", tmp_path / f"new_{scheme}.obj"
        assert run([str(tri), "-o", str(paths[0]), "--scheme", scheme, *old]) == 0
        notices = [line for line in capsys.readouterr().err.splitlines() if "deprecated" in line]
        assert len(notices) == len(old) // 2
        assert all(line.startswith("meshforge subdivide: --") and "use --" in line for line in notices)
        assert run([str(tri), "-o", str(paths[1]), "--scheme", scheme, *new]) == 0
        assert "deprecated" not in capsys.readouterr().err
        assert np.array_equal(mf.load(paths[0]).vertices, mf.load(paths[1]).vertices)
