"""The warp, truncate and bevel commands: options reach the library, order is kept, reports are right."""

from __future__ import annotations

import json

import numpy as np
import pytest

import meshforge as mf
from meshforge import shapes, warps
from meshforge.cli import main


@pytest.fixture()
def cube_file(tmp_path):
    path = tmp_path / "cube.obj"
    mf.save(shapes.cube(), path)
    return path


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_warp_applies_the_operations_in_command_line_order(cube_file, tmp_path, capsys):
    out = tmp_path / "out.obj"
    code, stdout, _ = _run(capsys, "warp", cube_file, "-o", out, "--scale", "2", "--translate", "1", "0", "0",
                           "--rotate", "90", "--axis", "z", "--center", "0", "0", "0", "--json")
    assert code == 0
    report = json.loads(stdout)
    assert [op["operation"] for op in report["operations"]] == ["scale", "translate", "rotate"]
    expected = warps.rotate(warps.translate(warps.scale(shapes.cube(), factor=2, center=[0, 0, 0]),
                                            offset=[1, 0, 0]), angle=90, axis="z", center=[0, 0, 0])
    np.testing.assert_allclose(mf.load(out).vertices, expected.vertices, atol=1e-12)


def test_warp_mirror_writes_an_outward_mesh(cube_file, tmp_path, capsys):
    out = tmp_path / "mirrored.obj"
    code, stdout, _ = _run(capsys, "warp", cube_file, "-o", out, "--mirror", "--axis", "y", "--json")
    assert code == 0
    assert json.loads(stdout)["volume_after"] == pytest.approx(8.0)
    assert mf.load(out).volume == pytest.approx(8.0)


@pytest.mark.parametrize("argv, names", [
    ([], "give at least one operation"),
    (["--twist", "10", "--region", "0", "1"], "--region applies to --bend"),
    (["--bend", "10", "--toward", "z"], "--toward must differ from --axis"),
    (["--scale", "1", "2"], "--scale takes one factor or three"),
    (["--scale", "0"], "--scale"),
    (["--taper", "9"], "taper factor"),
    (["--bend", "1e6"], "bend angle"),
])
def test_warp_refuses_bad_options_with_one_error_line(cube_file, tmp_path, capsys, argv, names):
    code, _, err = _run(capsys, "warp", cube_file, "-o", tmp_path / "x.obj", *argv)
    assert code == 2
    assert err.startswith("meshforge warp: error: ") and names in err
    assert not (tmp_path / "x.obj").exists()


def test_truncate_command_makes_the_truncated_cube(cube_file, tmp_path, capsys):
    out = tmp_path / "t.obj"
    code, stdout, _ = _run(capsys, "truncate", cube_file, "-o", out, "--fraction", "0.2928932", "--json")
    assert code == 0
    report = json.loads(stdout)
    assert (report["vertices"], report["faces"]) == (24, 14)
    mesh = mf.load(out)
    assert sorted(np.bincount(mesh.face_degrees)[[3, 8]]) == [6, 8]


def test_bevel_command_reports_width_and_limit(cube_file, tmp_path, capsys):
    out = tmp_path / "b.obj"
    code, stdout, _ = _run(capsys, "bevel", cube_file, "-o", out, "--width", "0.4", "--json")
    assert code == 0
    report = json.loads(stdout)
    assert (report["faces"], report["beveled_edges"], report["width"], report["max_width"]) == (26, 12, 0.4, 1.0)
    code, _, err = _run(capsys, "bevel", cube_file, "-o", out, "--width", "2")
    assert code == 2 and "width must be > 0 and < 1" in err


def test_the_three_commands_run_as_pipeline_steps(tmp_path):
    from meshforge import pipeline

    steps = pipeline.steps([{"command": "warp", "twist": 30.0}, {"command": "truncate"},
                            {"command": "bevel", "feature-angle": 10.0}])
    mesh, report = pipeline.run(shapes.cube(), steps)
    assert [step.command for step in report.steps] == ["warp", "truncate", "bevel"]
    assert mesh.halfedges.is_closed and mesh.volume > 0
