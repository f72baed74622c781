"""Every command, run through ``cli.main``, ends in exit 0 or exit 2 with one "error:" line — never an
internal error (exit 1), a traceback or a hang — for a bad value of each numeric option and for each
bundled mesh as input.

The numeric options are read from the parsers (every option whose type is a number), so a new option
is tested without editing this file.  Bad values: negative, zero, NaN, ±inf and huge; an option whose
work grows linearly with its value (``--iterations``) is not given the huge one (it would only run
long, as asked).  An error line must name the option or the parameter it sets.
"""

from __future__ import annotations

import argparse
import math
import signal
import threading

import pytest

import meshforge as mf
from meshforge import shapes
from meshforge.cli import COMMAND_NAMES, command_parser, main

SECONDS_PER_CASE = 120  # a case running longer than this counts as a hang

BAD_INTS = ("-1", "0", "1000000000000")
BAD_FLOATS = ("-1", "0", "nan", "inf", "-inf", "1e300")
NO_HUGE_VALUE = {"--iterations"}

# Options of a command that apply only with some other option: what to add so the value is used.
CONTEXT = {
    "smooth": {
        "--iterations": ["--method", "laplacian"], "--lambda": ["--method", "laplacian"],
        "--mu": ["--method", "taubin"], "--alpha": ["--method", "hc"], "--beta": ["--method", "hc"],
        "--anchor-weight": ["--method", "global"], "--barycenter-weight": ["--method", "global"],
        "--time-step": ["--method", "implicit"], "--sigma": ["--method", "laplacian", "--weights", "gaussian"],
        "--sigma-c": ["--method", "bilateral"], "--sigma-s": ["--method", "bilateral"],
    },
    "subdivide": {"--shape-factor": ["--scheme", "phong"]},
    "spectral": {"--band": ["--filter", "enhance"], "--gain": ["--filter", "enhance"]},
    "sharpen": {"--mu": ["--method", "taubin"], "--alpha": ["--method", "hc"], "--beta": ["--method", "hc"],
                "--time-step": ["--method", "implicit"]},
    "warp": {"--region": ["--bend", "30"]},
    "repair": {flag: ["--volumetric"] for flag in ("--voxel-size", "--resolution", "--close", "--open",
                                                   "--target-faces")},
}

# (command, option, value) cases that fail today because of code outside the command line, with the
# owner file and what is missing there; strict: they must start passing once it is fixed.
KNOWN_FAILURES: dict[tuple[str, str, str], str] = {}

# Cases not run at all: they would take the machine down rather than fail.
NOT_RUN: dict[tuple[str, str, str], str] = {}


def _numeric_options(command: str) -> list[tuple[str, str, type]]:
    """(flag, destination, int or float) of every visible numeric option of ``command``."""
    sub = command_parser(command)
    found = []
    for action in sub._actions:
        if not action.option_strings or action.help == argparse.SUPPRESS or action.type is None:
            continue
        try:
            action.type("0.5")
            kind = float
        except (ValueError, TypeError, argparse.ArgumentTypeError):
            try:
                action.type("1")
            except (ValueError, TypeError, argparse.ArgumentTypeError):
                continue  # not a number
            kind = int
        found.append((max(action.option_strings, key=len), action.dest, kind))
    return found


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli_errors")
    sphere, other = folder / "sphere.ply", folder / "torus.obj"
    mf.save(shapes.icosphere(2), sphere)
    mf.save(shapes.torus(n_major=12, n_minor=6), other)
    assert main(["decimate", str(sphere), "-o", str(folder / "small.ply"), "--ratio", "0.2", "--progressive",
                 str(folder / "sphere.pm")]) == 0
    pipeline = folder / "pipeline.toml"
    pipeline.write_text('[[step]]\ncommand = "repair"\n\n[[step]]\ncommand = "decimate"\nratio = 0.5\n\n'
                        '[[step]]\ncommand = "smooth"\n')
    return {"folder": folder, "sphere": sphere, "other": other, "pm": folder / "sphere.pm", "pipeline": pipeline}


def _base(command: str, flag: str, files) -> list[str]:
    """A valid command line for ``command`` around the option ``flag`` under test."""
    out = str(files["folder"] / "out.ply")
    sphere, other = str(files["sphere"]), str(files["other"])
    base = {
        "info": [sphere], "convert": [sphere, "-o", out], "distance": [sphere, other],
        "normals": [sphere, "-o", out], "orient": [sphere, "-o", out], "repair": [sphere, "-o", out], "holes": [sphere],
        "smooth": [sphere, "-o", out], "subdivide": [sphere, "-o", out, "--scheme", "loop"],
        "spectral": [sphere, "-o", out, "--modes", "10"], "sharpen": [sphere, "-o", out],
        "warp": [sphere, "-o", out, "--twist", "30"], "truncate": [sphere, "-o", out], "bevel": [sphere, "-o", out],
        "decimate": [sphere, "-o", out] + ([] if flag in ("--target-faces", "--ratio") else ["--ratio", "0.5"]),
        "remesh": [sphere, "-o", out, "--iterations", "2"] + (["--adaptive"] if flag in (
            "--max-error", "--min-length", "--max-length") else []),
        "lod": [str(files["pm"]), "-o", out],
        "deform": [sphere, "-o", out, "--handles", _handles_file(files)] + (
            ["--method", "arap"] if flag in ("--iterations", "--tolerance") else
            ["--constraint", "soft"] if flag == "--omega" else []),
        "render": [sphere, "-o", str(files["folder"] / "out.png"), "--size", "64x48"],
        "view": [sphere, "-o", str(files["folder"] / "out.html")],  # without -o it serves until stopped
        "demo": ["-o", str(files["folder"] / "demo")], "precompile": [],
        "voxelize": [sphere, "-o", str(files["folder"] / "out.npz")]
                    + ([] if flag in ("--voxel-size", "--resolution") else ["--resolution", "12"]),
        "isosurface": [_grid_file(files), "-o", out],
        "boolean": [sphere, other, "-o", out, "--op", "union"],
        "crop": [sphere, "-o", out] + ([] if flag in ("--box", "--plane") else ["--box", "-2", "-2", "-2", "2", "2", "0"]),
        "run": [str(files["pipeline"]), sphere, "-o", out],
        "batch": [sphere, "--pipeline", str(files["pipeline"]), "-o", str(files["folder"] / "batch"), "--workers", "1"],
    }[command]
    return [command, *base, *CONTEXT.get(command, {}).get(flag, [])]


def _handles_file(files) -> str:
    """A handles file valid for every test mesh: vertex 0 moves, vertices 1-3 stay."""
    path = files["folder"] / "handles.json"
    if not path.exists():
        path.write_text('{"handles": {"0": [0.1, 0.2, 0.3]}, "anchors": [1, 2, 3]}')
    return str(path)


def _grid_file(files) -> str:
    path = files["folder"] / "grid.npz"
    if not path.exists():
        mf.volume.voxelize(shapes.icosphere(2), resolution=12).save(path)
    return str(path)


def _option_cases():
    for command in COMMAND_NAMES:
        for flag, dest, kind in _numeric_options(command):
            values = BAD_INTS if kind is int else BAD_FLOATS
            for value in values:
                if flag in NO_HUGE_VALUE and value in ("1000000000000", "1e300"):
                    continue
                case = (command, flag, value)
                marks = ([pytest.mark.xfail(strict=True, reason=KNOWN_FAILURES[case])] if case in KNOWN_FAILURES
                         else [pytest.mark.skip(reason=NOT_RUN[case])] if case in NOT_RUN else [])
                yield pytest.param(command, flag, dest, value, id=f"{command} {flag} {value}", marks=marks)


class _Hang(Exception):
    pass


def _run(argv, capsys):
    """(exit status, stderr) of ``main(argv)``; a run longer than SECONDS_PER_CASE fails the test."""
    alarm = threading.current_thread() is threading.main_thread() and hasattr(signal, "SIGALRM")
    if alarm:
        def hang(signum, frame):
            raise _Hang()

        previous = signal.signal(signal.SIGALRM, hang)
        signal.alarm(SECONDS_PER_CASE)
    try:
        code = main(argv)
    except SystemExit as exit:  # argparse's own errors
        code = exit.code
    except _Hang:
        pytest.fail(f"meshforge {' '.join(argv)} ran longer than {SECONDS_PER_CASE} s")
    finally:
        if alarm:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, previous)
    return code, capsys.readouterr().err


def _check(argv, code, err, names=()):
    errors = [line for line in err.splitlines() if ": error: " in line]
    assert code in (0, 2), f"meshforge {' '.join(argv)} -> exit {code}:\n{err}"
    assert "Traceback" not in err and "internal error" not in err, err
    if code == 2:
        assert len(errors) == 1, f"meshforge {' '.join(argv)}: expected one error line, got:\n{err}"
        assert errors[0].startswith(f"meshforge {argv[0]}: error: ")
        if names:
            assert any(name in errors[0] for name in names), \
                f"the error line names none of {names}: {errors[0]}"


@pytest.mark.parametrize("command, flag, dest, value", list(_option_cases()))
def test_a_bad_numeric_value_is_an_error_line_naming_the_option(command, flag, dest, value, files, capsys):
    argv = [*_base(command, flag, files), flag, value]
    code, err = _run(argv, capsys)
    _check(argv, code, err, names=(flag, flag.lstrip("-"), flag.lstrip("-").replace("-", "_"), dest))


def _mesh_cases():
    runs = {
        "info": [[]], "convert": [["-o", "{out}.obj"], ["-o", "{out}.stl", "--triangulate"]],
        "distance": [["{sphere}"]], "normals": [["-o", "{out}.obj"], ["-o", "{out}.obj", "--feature-angle", "30"]],
        "orient": [["-o", "{out}.ply"]],
        "repair": [["-o", "{out}.ply"], ["-o", "{out}.ply", "--fill-holes"],
                   ["-o", "{out}.ply", "--fill-holes", "8", "--self-intersections", "remove"],
                   ["-o", "{out}.ply", "--volumetric", "--resolution", "24"]],
        "holes": [[], ["--json"]],
        "smooth": [["-o", "{out}.ply", "--method", method] for method in
                   ("laplacian", "taubin", "tangential", "hc", "pushback", "implicit", "global", "bilateral")],
        "subdivide": [["-o", "{out}.ply", "--scheme", scheme, *extra] for scheme in
                      ("loop", "catmull-clark", "doo-sabin", "sqrt3", "butterfly", "midpoint", "phong")
                      for extra in ([], ["--triangulate"])],
        "spectral": [["-o", "{out}.ply", "--modes", "10"], ["-o", "{out}.ply", "--modes", "10", "--filter", "enhance"],
                     ["-o", "{out}.ply", "--modes", "10", "--weights", "uniform"]],
        "sharpen": [["-o", "{out}.ply"], ["-o", "{out}.ply", "--method", "taubin", "--iterations", "3"]],
        "warp": [["-o", "{out}.ply", "--twist", "45"], ["-o", "{out}.ply", "--mirror", "--axis", "x", "--bend", "30"]],
        "truncate": [["-o", "{out}.ply"]],
        "bevel": [["-o", "{out}.ply"], ["-o", "{out}.ply", "--feature-angle", "30"]],
        "decimate": [["-o", "{out}.ply", "--ratio", "0.5"], ["-o", "{out}.ply", "--ratio", "0.5", "--operator",
                                                              "vertex-removal"]],
        "remesh": [["-o", "{out}.ply"], ["-o", "{out}.ply", "--adaptive", "--iterations", "3"]],
        "lod": [None],
        "deform": [["-o", "{out}.ply", "--handles", "{handles}", "--method", method] for method in
                   ("lse", "naive", "arap")],
        "render": [["-o", "{out}.png", "--size", "64x48"], ["-o", "{out}.png", "--size", "64x48", "--color", "curvature"]],
        "view": [["-o", "{out}.html"]],
        "demo": [None],
        "voxelize": [["-o", "{out}.npz", "--resolution", "16"], ["-o", "{out}.npz", "--resolution", "16", "--method",
                                                                 "parity", "--directions", "13"]],
        "isosurface": [["-o", "{out}.ply"]],
        "boolean": [["{sphere}", "-o", "{out}.ply", "--op", op] for op in ("union", "difference", "intersection")],
        "crop": [["-o", "{out}.ply", "--plane", "0", "0", "0", "0", "0", "1"]],
        "run": [None], "batch": [None],
    }
    for name in mf.data.names():
        for command, variants in runs.items():
            reason = KNOWN_MESH_FAILURES.get((command, name))
            marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
            for i, extra in enumerate(variants):
                yield pytest.param(name, command, extra, id=f"{command} {name} {i}", marks=marks)


# (command, bundled mesh) pairs that fail today because of code outside the command line.
KNOWN_MESH_FAILURES: dict[tuple[str, str], str] = {}


@pytest.mark.parametrize("name, command, extra", list(_mesh_cases()))
def test_every_command_on_every_bundled_mesh_works_or_says_why(name, command, extra, files, capsys):
    source, folder = str(mf.data.path(name)), files["folder"]
    out = str(folder / f"{command}_{name}")
    if command == "lod":  # a progressive mesh of this mesh first, if it can be decimated at all
        pm = folder / f"{name}.pm"
        code, err = _run(["decimate", source, "-o", f"{out}.ply", "--ratio", "0.5", "--progressive", str(pm)],
                         capsys)
        _check(["decimate", source], code, err)
        if code != 0:
            return
        argv = ["lod", str(pm), "-o", f"{out}_lod.ply", "--target-faces", "4"]
    elif command == "demo":
        argv = ["demo", "--mesh", name, "-o", str(folder / f"demo_{name}"), "--json"]
    elif command == "run":
        argv = ["run", str(files["pipeline"]), source, "-o", f"{out}.ply"]
    elif command == "batch":
        argv = ["batch", source, "--pipeline", str(files["pipeline"]), "-o", f"{out}_batch", "--workers", "1"]
    else:
        argv = [command, source, *(part.format(out=out, sphere=files["sphere"], handles=_handles_file(files))
                                   for part in extra)]
    code, err = _run(argv, capsys)
    _check(argv, code, err)


def test_the_bad_values_cover_every_kind_of_mistake():
    assert {float(v) for v in BAD_FLOATS if not math.isnan(float(v))} >= {-1.0, 0.0, math.inf, -math.inf}
    assert any(math.isnan(float(v)) for v in BAD_FLOATS)
    assert len(list(_option_cases())) > 100  # every command's numeric options were found
