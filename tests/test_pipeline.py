"""Pipelines: steps checked against the commands' own parsers before any file is read, run in memory
through the same operation as the command, with the same result as the commands run one by one."""

from __future__ import annotations

import json
import sys
import types

import numpy as np
import pytest

import meshforge as mf
from meshforge import cli, pipeline, shapes
from meshforge.errors import ParameterError

CHAIN = ["repair", "decimate --ratio 0.5", {"command": "smooth", "method": "taubin", "iterations": 4}]


def _same(a, b):
    return np.array_equal(a.vertices, b.vertices) and np.array_equal(np.asarray(a.faces), np.asarray(b.faces))


def test_a_step_gives_exactly_the_library_functions_result():
    sphere = shapes.icosphere(3)
    out, report = pipeline.run(sphere, [{"command": "decimate", "ratio": 0.25, "cost": "melax"}])
    expected, result = mf.decimation.decimate(sphere, ratio=0.25, cost="melax")
    assert _same(out, expected)
    assert report.steps[0].record["faces_after"] == result.faces_after == out.n_faces


def test_a_pipeline_equals_the_commands_run_one_after_the_other(tmp_path):
    source = tmp_path / "in.ply"
    mf.save(shapes.torus(n_major=24, n_minor=8), source)
    commands = [["repair"], ["decimate", "--ratio", "0.5"], ["smooth", "--method", "taubin", "--iterations", "4"],
                ["subdivide", "--scheme", "loop"]]
    current = source
    for i, words in enumerate(commands):
        target = tmp_path / f"step{i}.ply"
        assert cli.main([words[0], str(current), "-o", str(target), *words[1:], "--json"]) == 0
        current = target
    out, report = pipeline.run(mf.load(source), [" ".join(words) for words in commands])
    assert _same(out, mf.load(current))
    assert [s.command for s in report.steps] == ["repair", "decimate", "smooth", "subdivide"]


def test_the_report_gives_each_steps_counts_time_and_the_commands_own_record(capsys):
    sphere = shapes.icosphere(2)
    out, report = pipeline.run(sphere, CHAIN)
    assert (report.vertices_before, report.faces_before) == (sphere.n_vertices, sphere.n_faces)
    assert report.steps[1].faces == report.steps[1].record["faces_after"] == sphere.n_faces // 2
    assert report.steps[-1].faces == out.n_faces and report.steps[-1].vertices == out.n_vertices
    assert all(s.seconds > 0 for s in report.steps)
    assert report.steps[0].record["result"]["manifold"] is True  # repair's own --json record
    assert report.steps[2].record["method"] == "taubin" and report.steps[2].record["iterations"] == 4
    json.dumps(report.to_dict())
    assert capsys.readouterr().out == ""  # the steps print nothing


def test_the_input_mesh_is_not_changed():
    sphere = shapes.icosphere(2)
    before = sphere.vertices.copy()
    pipeline.run(sphere, CHAIN)
    assert np.array_equal(sphere.vertices, before)


def test_toml_keys_are_the_long_options_without_dashes(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text('[[step]]\ncommand = "decimate"\ntarget-faces = 100\nkeep-boundary = true\n'
                    'max-normal-angle = 45\n\n[[step]]\ncommand = "normals"\nweights = "area"\n')
    steps = pipeline.read(path)
    assert [str(s) for s in steps] == ["decimate --target-faces 100 --keep-boundary --max-normal-angle 45",
                                      "normals --weights area"]
    assert steps[0].args.keep_boundary is True and steps[0].args.target_faces == 100
    out, _ = pipeline.run(shapes.icosphere(3), steps)
    assert out.n_faces <= 100 and "normal" in out.vertex_attributes


@pytest.mark.parametrize("spec, words", [
    (["decimat"], ["step 1", "unknown command 'decimat'"]),
    (["repair", "render"], ["step 2 (render)", "writes no mesh"]),
    (["repair", {"command": "decimate", "rattio": 0.1}], ["step 2 (decimate)", "unknown option 'rattio'", "ratio"]),
    ([{"command": "decimate", "ratio": "lots"}], ["step 1 (decimate)", "--ratio", "invalid float value"]),
    ([{"command": "decimate", "ratio": 0.1, "target-faces": 50}], ["step 1 (decimate)", "not allowed"]),
    ([{"command": "decimate"}], ["step 1 (decimate)", "give --target-faces"]),
    (["repair", {"command": "decimate", "ratio": 0.5, "keep-boundary": "yes"}], ["step 2 (decimate)", "true or false"]),
    ([{"command": "subdivide"}], ["step 1 (subdivide)", "--scheme"]),
    ([{"command": "smooth", "method": "global", "iterations": 3}], ["step 1 (smooth)", "--iterations"]),
    ([{"command": "decimate", "ratio": 0.5, "output": "x.ply"}], ["step 1 (decimate)", "'output'"]),
    (["decimate --ratio 0.5 --json"], ["step 1 (decimate)", "--json"]),
    ([{"command": "subdivide", "scheme": "catmull-clark"}, "smooth", "decimate --ratio 0.5"],
     ["step 3 (decimate)", "step 1 (subdivide --scheme catmull-clark)", "polygons", "triangle"]),
    ([{"command": "subdivide", "scheme": "doo-sabin"}, {"command": "subdivide", "scheme": "loop"}],
     ["step 2 (subdivide)", "triangles"]),
    ([], ["at least one step"]),
])
def test_a_bad_pipeline_is_refused_naming_the_step(spec, words):
    with pytest.raises(ParameterError) as error:
        pipeline.steps(spec)
    assert all(word in str(error.value) for word in words), str(error.value)


def test_triangulating_between_polygons_and_triangles_makes_the_order_valid():
    steps = pipeline.steps([{"command": "subdivide", "scheme": "catmull-clark"},
                            {"command": "convert", "triangulate": True}, "decimate --ratio 0.5"])
    out, _ = pipeline.run(shapes.cube(), steps)
    assert out.is_triangle_mesh


def test_meshforge_run_checks_the_whole_pipeline_before_reading_or_writing(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[[step]]\ncommand = "repair"\n\n[[step]]\ncommand = "smooth"\nmethod = "nope"\n')
    out = tmp_path / "out.ply"
    assert cli.main(["run", str(bad), str(tmp_path / "missing.ply"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "step 2 (smooth)" in err and "missing.ply" not in err and not out.exists()


def test_meshforge_run_writes_the_result_and_a_json_report(tmp_path, capsys):
    source, target, toml = tmp_path / "in.obj", tmp_path / "out.obj", tmp_path / "p.toml"
    mf.save(shapes.icosphere(3), source)
    toml.write_text('[[step]]\ncommand = "decimate"\nratio = 0.1\n\n[[step]]\ncommand = "orient"\n')
    assert cli.main(["run", str(toml), str(source), "-o", str(target), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert mf.load(target).n_faces == report["faces"] == report["steps"][-1]["faces"] == 128
    assert [s["command"] for s in report["steps"]] == ["decimate", "orient"]


def test_a_pipeline_file_that_is_not_toml_is_an_error_naming_the_file(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("[[step]\ncommand = repair\n")
    with pytest.raises(mf.errors.MeshIOError, match="p.toml"):
        pipeline.read(path)
    path.write_text('[[steps]]\ncommand = "repair"\n')
    with pytest.raises(ParameterError, match="steps"):
        pipeline.read(path)


@pytest.fixture
def new_command(monkeypatch):
    """A command module added the way a new command is (no prepare): it joins through its run()."""
    module = types.ModuleType("meshforge.cli.flipfaces")
    module.__doc__ = "Flip every face (a test command)."
    module.NAME, module.HELP = "flipfaces", "flip every face"

    def add_arguments(parser):
        parser.add_argument("input")
        parser.add_argument("-o", "--output", required=True)
        parser.add_argument("--times", type=int, default=1)
        parser.add_argument("--ascii", action="store_true")
        parser.add_argument("--json", action="store_true")

    def run(args):
        from meshforge.cli._common import print_json

        mesh = mf.load(args.input)
        faces = np.asarray(mesh.faces)
        for _ in range(args.times):
            faces = faces[:, ::-1]
        mf.save(mesh.copy_with(faces=np.ascontiguousarray(faces)), args.output, binary=not args.ascii)
        print_json({"input": args.input, "output": args.output, "flipped": int(len(faces)) * args.times})
        return 0

    module.add_arguments, module.run = add_arguments, run
    monkeypatch.setitem(sys.modules, "meshforge.cli.flipfaces", module)
    monkeypatch.setattr(cli, "COMMAND_NAMES", (*cli.COMMAND_NAMES, "flipfaces"))
    return module


def test_a_command_added_without_prepare_joins_the_pipeline_through_its_own_run(new_command):
    sphere = shapes.icosphere(2)
    assert "flipfaces" in pipeline.step_commands()
    steps = pipeline.steps(["decimate --ratio 0.5", {"command": "flipfaces", "times": 1}])
    assert steps[1].in_memory is False
    out, report = pipeline.run(sphere, steps)
    expected, _ = mf.decimation.decimate(sphere, ratio=0.5)
    assert np.array_equal(np.asarray(out.faces), np.asarray(expected.faces)[:, ::-1])
    assert np.array_equal(out.vertices, expected.vertices)  # positions through the scratch file, exactly
    assert report.steps[1].record == {"flipped": expected.n_faces}
    with pytest.raises(ParameterError, match=r"step 1 \(flipfaces\).*--times"):
        pipeline.steps([{"command": "flipfaces", "times": "twice"}])
