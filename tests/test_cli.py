"""The command line: info (text and JSON), convert, demo, precompile, error reporting and start-up."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

import meshforge as mf
from meshforge import shapes
from meshforge.cli import main


def run_cli(capsys, *args):
    code = main([*map(str, args)])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_info_json_has_plainly_named_keys(capsys):
    code, out, _ = run_cli(capsys, "info", mf.data.path("hole_capsule"), "--json")
    assert code == 0
    report = json.loads(out)
    for key in ("vertices", "faces", "edges", "boundary_loops", "nonmanifold_edges", "nonmanifold_vertices",
                "components", "oriented", "closed", "euler", "geometry", "face_degrees"):
        assert key in report
    assert (report["vertices"], report["faces"], report["boundary_loops"]) == (89, 76, 3)
    assert report["geometry"]["volume"] is None  # open mesh: no volume


def test_info_text_names_problems_and_the_fix(capsys):
    code, out, _ = run_cli(capsys, "info", mf.data.path("joined_tetrahedra"))
    assert code == 0
    assert "non-manifold 3" in out
    assert "meshforge repair" in out


def test_info_reports_volume_of_closed_mesh(capsys, tmp_path):
    path = tmp_path / "sphere.ply"
    mf.save(shapes.icosphere(3), path)
    code, out, _ = run_cli(capsys, "info", path, "--json")
    report = json.loads(out)
    assert report["closed"] and report["genus"] == [0]
    assert report["geometry"]["volume"] == pytest.approx(shapes.icosphere(3).volume)


def test_info_on_a_missing_file_is_one_clear_line(capsys, tmp_path):
    code, _, err = run_cli(capsys, "info", tmp_path / "nope.obj")
    assert code == 2
    assert "nope.obj" in err and "Traceback" not in err


def test_info_on_a_malformed_file_names_the_line(capsys, tmp_path):
    path = tmp_path / "bad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    code, _, err = run_cli(capsys, "info", path)
    assert code == 2
    assert "bad.obj" in err and "line 4" in err


def test_convert_triangulates_and_writes_atomically(capsys, tmp_path):
    out = tmp_path / "spot.stl"
    code, text, _ = run_cli(capsys, "convert", mf.data.path("spot"), "-o", out, "--triangulate")
    assert code == 0 and out.exists()
    m = mf.load(out)
    assert m.is_triangle_mesh and m.n_faces == 2 * 2928
    assert not [p for p in tmp_path.iterdir() if p.name != "spot.stl"]  # no temporary left behind


def test_convert_still_takes_the_positional_output_with_a_deprecation_line(capsys, tmp_path):
    out = tmp_path / "cube.ply"
    code, _, err = run_cli(capsys, "convert", mf.data.path("chamfer_cube"), out, "--ascii")
    assert code == 0 and out.read_bytes().startswith(b"ply\nformat ascii")
    notices = [line for line in err.splitlines() if "compiling kernels" not in line]  # a cold kernel cache says so
    assert notices == ["meshforge convert: the positional OUT is deprecated since meshforge 0.2, use -o OUT"]
    code, _, err = run_cli(capsys, "convert", mf.data.path("chamfer_cube"), out, "-o", tmp_path / "other.ply")
    assert code == 2 and "give the output once" in err
    code, _, err = run_cli(capsys, "convert", mf.data.path("chamfer_cube"))
    assert code == 2 and "-o OUT" in err


def test_demo_writes_its_results(capsys, tmp_path):
    folder = tmp_path / "demo"
    code, out, _ = run_cli(capsys, "demo", "--output", folder, "--json")
    assert code == 0
    summary = json.loads(out)
    assert summary["vertices"] == 2930 and summary["faces"] == 2928 and summary["genus"] == [0]
    for path in summary["written"]:
        assert (folder / path.split("/")[-1]).exists()
    assert json.loads((folder / "info.json").read_text())["closed"] is True


def test_precompile_reaches_every_kernel(capsys):
    code, out, _ = run_cli(capsys, "precompile", "--json")
    result = json.loads(out)
    assert result["not_reached"] == [] and code == 0


def test_console_script_help_lists_commands():
    result = subprocess.run([sys.executable, "-m", "meshforge.cli", "--help"], capture_output=True, text=True)
    assert result.returncode == 0
    for command in ("info", "convert", "demo", "precompile"):
        assert command in result.stdout


def test_lod_extracts_any_face_count_from_a_progressive_mesh(capsys, tmp_path):
    source = tmp_path / "sphere.ply"
    mf.save(shapes.icosphere(3), source)
    code, _, _ = run_cli(capsys, "decimate", source, "-o", tmp_path / "small.ply", "--ratio", "0.1",
                         "--progressive", tmp_path / "sphere.pm")
    assert code == 0
    code, out, _ = run_cli(capsys, "lod", tmp_path / "sphere.pm", "--faces", "600", "-o", tmp_path / "lod.obj",
                           "--json")
    assert code == 0 and json.loads(out)["faces"] == mf.load(tmp_path / "lod.obj").n_faces
    assert abs(json.loads(out)["faces"] - 600) <= 2
    run_cli(capsys, "lod", tmp_path / "sphere.pm", "--faces", "99999", "-o", tmp_path / "full.obj")
    full = mf.load(tmp_path / "full.obj")
    assert full.n_faces == 1280 and np.allclose(np.sort(full.vertices, axis=0), np.sort(shapes.icosphere(3).vertices, axis=0))


def test_lod_on_a_file_that_is_not_a_progressive_mesh_is_one_clear_line(capsys, tmp_path):
    bad = tmp_path / "x.pm"
    bad.write_text("not a progressive mesh")
    code, _, err = run_cli(capsys, "lod", bad, "--faces", "3", "-o", tmp_path / "y.obj")
    assert code == 2 and "x.pm" in err and "Traceback" not in err


def test_decimate_by_vertex_removal_and_on_nonmanifold_input(capsys, tmp_path):
    sphere = tmp_path / "sphere.ply"
    mf.save(shapes.icosphere(3), sphere)
    code, out, _ = run_cli(capsys, "decimate", sphere, "-o", tmp_path / "vr.ply", "--ratio", "0.25",
                           "--operator", "vertex-removal", "--json")
    assert code == 0
    report = json.loads(out)
    assert report["cost"] == "vertex-removal" and report["faces_after"] <= 320 and report["reached"]
    assert mf.analyze(mf.load(tmp_path / "vr.ply")).manifold
    # joined tetrahedra: three non-manifold edges; decimated around them by default, refused on request
    path = mf.data.path("joined_tetrahedra")
    code, out, _ = run_cli(capsys, "decimate", path, "-o", tmp_path / "jt.obj", "--ratio", "0.5", "--json")
    assert code == 0 and json.loads(out)["locked_cut_vertices"] == 3
    assert mf.analyze(mf.load(tmp_path / "jt.obj")).nonmanifold_edges == 3
    code, _, err = run_cli(capsys, "decimate", path, "-o", tmp_path / "jt2.obj", "--ratio", "0.5",
                           "--nonmanifold", "refuse")
    assert code == 2 and "meshforge repair" in err and not (tmp_path / "jt2.obj").exists()


def test_python_dash_m_meshforge_runs_the_cli():
    done = subprocess.run([sys.executable, "-m", "meshforge", "--version"], capture_output=True, text=True, check=False)
    assert done.returncode == 0 and done.stdout.startswith("meshforge ")


def test_decimate_carries_corner_uvs_and_colour_quadrics(capsys, tmp_path):
    """Per-corner UVs with a seam (PLY keeps them per corner) survive decimation; colours can join the quadric."""
    g = shapes.grid(12, 12)
    corners = g.vertices[g.faces]
    uv = corners[..., :2] + np.where(corners[..., :1] < 0.5, 0.0, 1.0)  # two charts: a seam at x = 0.5
    mesh = g.copy_with(corner_attributes={"uv": uv.reshape(-1, 2)},
                       vertex_attributes={"color": np.repeat(g.vertices[:, :1], 3, axis=1)})
    path = tmp_path / "g.ply"
    mf.save(mesh, path)
    for extra, kept in ((["--corner-attributes"], "uv"), (["--quadric-attributes", "color"], "color")):
        out_path = tmp_path / f"out_{kept}.ply"
        code, out, _ = run_cli(capsys, "decimate", path, "-o", out_path, "--ratio", "0.3", *extra, "--json")
        assert code == 0 and json.loads(out)["reached"]
        result = mf.load(out_path)
        assert kept in (result.corner_attributes if kept == "uv" else result.vertex_attributes)


def _fresh_cache_run(cache, *argv):
    # an installed wheel's shipped kernels would load instead of compiling: a fresh cache without them
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "MESHFORGE_SHIPPED_KERNELS": "0"}
    return subprocess.run([sys.executable, "-m", "meshforge", *map(str, argv)], capture_output=True, text=True,
                          env=env, timeout=600)


def test_first_compilation_is_announced_once_on_stderr_and_never_with_json(tmp_path):
    source, target = tmp_path / "t.off", tmp_path / "t.ply"
    mf.save(shapes.tetrahedron(), source)
    notice = "meshforge: compiling kernels for the first run (cached afterwards) …"
    first = _fresh_cache_run(tmp_path / "cache", "convert", source, "-o", target)
    assert first.returncode == 0 and first.stderr.splitlines() == [notice]
    again = _fresh_cache_run(tmp_path / "cache", "convert", source, "-o", target)
    assert again.returncode == 0 and again.stderr == ""  # loaded from the cache: nothing to announce
    quiet = _fresh_cache_run(tmp_path / "cache_json", "convert", source, "-o", target, "--json")
    assert quiet.returncode == 0 and quiet.stderr == "" and json.loads(quiet.stdout)["faces"] == 4


def test_library_code_compiles_silently_unless_asked(tmp_path):
    script = ("import meshforge as mf\n"
              "from meshforge._numba import kernel\n"
              "@kernel\n"
              "def plus_one(x):\n"
              "    return x + 1\n"
              "plus_one(1)\n"
              "mf.compile_notice(True)\n"
              "plus_one(1.5)\n"          # a second signature: compiles, announced
              "plus_one(2j)\n")          # once per process only
    (tmp_path / "library_user.py").write_text(script)  # numba caches kernels of files only
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "library_user.py"], capture_output=True, text=True, env=env,
                          timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == ["meshforge: compiling kernels for the first run (cached afterwards) …"]


def test_import_meshforge_loads_no_numerical_library_and_a_command_only_what_it_uses():
    script = ("import sys, meshforge as mf\n"
              "heavy = lambda: sorted({m.split('.')[0] for m in sys.modules} & {'numpy', 'scipy', 'numba', 'rich'})\n"
              "print(heavy())\n"
              "print(mf.repair.repair.__name__, mf.decimation.decimate.__name__, mf.load.__name__, mf.Mesh.__name__)\n"
              "from meshforge.cli import build_parser\n"
              "build_parser('info').parse_args(['info', 'x.obj'])\n"
              "print(sorted(m for m in sys.modules if m.startswith('meshforge.cli.')))\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    first, names, commands = done.stdout.splitlines()
    assert first == "[]"
    assert names == "repair decimate load Mesh"
    assert commands == "['meshforge.cli._common', 'meshforge.cli.info']"


def test_every_public_module_is_reachable_right_after_import_meshforge():
    script = ("import meshforge as mf\n"
              "mf.smoothing.taubin\n"  # imports meshforge.geometry.laplacian, not through mf.geometry
              "print(mf.geometry.distance.surface_distance.__name__, mf.geometry.spatial.BVH.__name__)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["surface_distance", "BVH"]
