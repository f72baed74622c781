"""``meshforge deform``: handles from JSON, the three methods, the region, and errors naming file and entry."""

import json

import numpy as np
import pytest

import meshforge as mf
from meshforge import shapes
from meshforge.cli import main


@pytest.fixture
def tube(tmp_path):
    mesh = shapes.cylinder(radius=0.25, height=2.0, n_around=12, n_along=10)
    path = tmp_path / "tube.ply"
    mf.save(mesh, path)
    z = mesh.vertices[:, 2]
    top, bottom = np.flatnonzero(z > 2 - 1e-9), np.flatnonzero(z < 1e-9)
    handles = {str(v): (mesh.vertices[v] + (0.4, 0.0, 0.0)).tolist() for v in top}
    spec = tmp_path / "handles.json"
    spec.write_text(json.dumps({"handles": handles, "anchors": bottom.tolist()}))
    return mesh, path, spec, top, bottom


@pytest.mark.parametrize("method", ["lse", "naive", "arap"])
def test_deform_moves_handles_to_their_targets_and_keeps_anchors(method, tube, tmp_path, capsys):
    mesh, path, spec, top, bottom = tube
    out = tmp_path / "out.ply"
    assert main(["deform", str(path), "-o", str(out), "--handles", str(spec), "--method", method, "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["method"] == method and record["handles"] == len(top) and record["anchors"] == len(bottom)
    result = mf.load(out)
    np.testing.assert_allclose(result.vertices[top], mesh.vertices[top] + (0.4, 0, 0), atol=1e-6)
    np.testing.assert_allclose(result.vertices[bottom], mesh.vertices[bottom], atol=1e-6)


def test_deform_rings_keep_the_far_vertices_fixed(tube, tmp_path, capsys):
    mesh, path, spec, top, bottom = tube
    out = tmp_path / "out.ply"
    assert main(["deform", str(path), "-o", str(out), "--handles", str(spec), "--rings", "2", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    result = mf.load(out)
    far = mesh.vertices[:, 2] < 2.0 - 2 * 0.2 - 1e-9          # more than two rings below the top ring
    np.testing.assert_allclose(result.vertices[far], mesh.vertices[far], atol=1e-6)
    assert record["moved_vertices"] == 2 * 12


@pytest.mark.parametrize("content, message", [
    ('{"handles": {"5000": [0, 0, 0]}}', 'handles entry "5000": vertex 5000 does not exist'),
    ('{"handles": {"five": [0, 0, 0]}}', 'handles entry "five": the key must be a vertex id'),
    ('{"handles": {"5": [0, 0]}}', 'handles entry "5": the position must be three finite numbers'),
    ('{"handles": {"5": [0, "a", 0]}}', 'handles entry "5": the position must be three finite numbers'),
    ('{"handles": {"5": [0, 0, 1]}, "anchors": [1, -2]}', "anchors entry 1"),
    ('{"handles": {"5": [0, 0, 1]}, "anchors": [1, 5000]}', "anchors entry 5000: vertex 5000 does not exist"),
    ('{"handles": {"5": [0, 0, 1]}, "anchors": [5, 6, 7]}', "vertex 5 is both a handle and an anchor"),
    ('{"handles": {}}', '"handles" must be a non-empty object'),
    ('{"handle": {"5": [0, 0, 1]}}', "expected an object"),
    ('{"handles": {"5": [0, 0, 1]}, "anchor": [1]}', "unknown key 'anchor'"),
    ('{"handles": {"5": ', "not valid JSON"),
])
def test_deform_errors_name_the_file_and_the_entry(content, message, tube, tmp_path, capsys):
    _, path, _, _, _ = tube
    spec = tmp_path / "bad.json"
    spec.write_text(content)
    out = tmp_path / "out.ply"
    assert main(["deform", str(path), "-o", str(out), "--handles", str(spec)]) == 2
    err = capsys.readouterr().err
    assert f"meshforge deform: error: {spec}: " in err and message in err
    assert not out.exists()


@pytest.mark.parametrize("options, message", [
    (["--iterations", "5"], "--iterations applies to --method arap only"),
    (["--omega", "2"], "--omega applies to --constraint soft only"),
    (["--method", "arap", "--energy", "spokes", "--radius", "-1"], "--radius"),
])
def test_deform_refuses_options_that_do_not_apply(options, message, tube, tmp_path, capsys):
    _, path, spec, _, _ = tube
    assert main(["deform", str(path), "-o", str(tmp_path / "out.ply"), "--handles", str(spec), *options]) == 2
    assert message in capsys.readouterr().err


def test_deform_runs_as_a_pipeline_step(tube, tmp_path, capsys):
    mesh, path, spec, top, _ = tube
    pipeline = tmp_path / "steps.toml"
    pipeline.write_text(f'[[step]]\ncommand = "deform"\nhandles = "{spec.as_posix()}"\nmethod = "arap"\n')
    out = tmp_path / "out.ply"
    assert main(["run", str(pipeline), str(path), "-o", str(out), "--json"]) == 0
    np.testing.assert_allclose(mf.load(out).vertices[top], mesh.vertices[top] + (0.4, 0, 0), atol=1e-6)
