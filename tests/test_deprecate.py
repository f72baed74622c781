"""Renamed public names: the old spelling still works, warns with the new name, and cannot be mixed with it."""

import warnings

import pytest

from meshforge._deprecate import renamed_function, renamed_keyword
from meshforge.errors import ParameterError


@renamed_keyword("crease_angle", "feature_angle")
def _threshold(x, *, feature_angle=45.0):
    return x + feature_angle


def test_old_keyword_is_passed_on_as_the_new_one_with_a_warning():
    with pytest.warns(DeprecationWarning, match="'crease_angle' is deprecated.*use 'feature_angle'"):
        assert _threshold(1.0, crease_angle=2.0) == 3.0


def test_new_keyword_gives_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert _threshold(1.0, feature_angle=2.0) == 3.0


def test_old_and_new_keyword_together_are_a_parameter_error():
    with pytest.raises(ParameterError, match="feature_angle"):
        _threshold(1.0, crease_angle=2.0, feature_angle=3.0)


def test_renamed_function_warns_and_forwards():
    old = renamed_function(_threshold, "meshforge.old_threshold")
    with pytest.warns(DeprecationWarning, match="old_threshold is deprecated"):
        assert old(1.0, feature_angle=1.0) == 2.0
    assert old.__name__ == "old_threshold"


def test_stacked_renames_make_one_wrapper_and_warn_at_the_callers_line():
    @renamed_keyword("beta", "vertex_rule")
    @renamed_keyword("crease_angle", "feature_angle")
    def scheme(x, *, feature_angle=0.0, vertex_rule="loop"):
        return x, feature_angle, vertex_rule

    for old, new in (("crease_angle", "feature_angle"), ("beta", "vertex_rule")):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            scheme(1, **{old: 7})
        (warning,) = caught
        assert warning.filename == __file__, (old, warning.filename)  # not a frame inside _deprecate
        assert f"'{old}' is deprecated" in str(warning.message) and f"use '{new}'" in str(warning.message)
    with pytest.warns(DeprecationWarning) as both:
        assert scheme(1, crease_angle=2, beta="warren") == (1, 2, "warren")
    assert len(both) == 2


# ------------------------------------------------------------------- every renamed name of 0.2

import ast  # noqa: E402
import re  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import meshforge as mf  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _tri():
    return mf.shapes.icosphere(1)


def _quads():
    return mf.data.load("spot_control")


def _mesh(obj):
    return mf.data.load("spot_control").triangulate() if obj is None else obj


# (function path, mesh maker, old keyword, new keyword, value): the renamed keywords of 0.2
RENAMED_KEYWORDS = [
    ("geometry.normals.vertex_normals", _tri, "weighting", "weights", "area"),
    ("geometry.normals.corner_normals", _tri, "weighting", "weights", "area"),
    ("geometry.normals.corner_normals", _tri, "crease_angle", "feature_angle", 20.0),
    ("subdivision.loop", _tri, "crease_angle", "feature_angle", 20.0),
    ("subdivision.loop", _tri, "beta", "vertex_rule", "warren"),
    ("subdivision.loop_limit", _tri, "crease_angle", "feature_angle", 20.0),
    ("subdivision.loop_limit", _tri, "beta", "vertex_rule", "warren"),
    ("subdivision.catmull_clark", _quads, "crease_angle", "feature_angle", 20.0),
    ("subdivision.catmull_clark_limit", _quads, "crease_angle", "feature_angle", 20.0),
    ("subdivision.phong", _tri, "alpha", "shape_factor", 0.5),
    ("smoothing.global_laplacian_smoothing", _tri, "alpha", "anchor_weight", 2.0),
    ("smoothing.global_laplacian_smoothing", _tri, "beta", "barycenter_weight", 0.03),
    ("smoothing.tangential_smoothing", _tri, "normal_weighting", "normal_weights", "area"),
]


def _function(path: str):
    module, name = path.rsplit(".", 1)
    target = mf
    for part in module.split("."):
        target = getattr(target, part)
    return getattr(target, name)


def _same(a, b) -> bool:
    if isinstance(a, mf.Mesh):
        return (a.vertices.tobytes() == b.vertices.tobytes() and np.array_equal(a.face_indices, b.face_indices)
                and np.array_equal(a.face_offsets, b.face_offsets))
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return np.array_equal(np.asarray(a), np.asarray(b))


@pytest.mark.parametrize("path, make, old, new, value", RENAMED_KEYWORDS,
                         ids=[f"{p.rsplit('.', 1)[1]}-{old}" for p, _, old, _, _ in RENAMED_KEYWORDS])
def test_each_renamed_keyword_warns_with_its_new_name_and_gives_the_same_result(path, make, old, new, value):
    function, mesh = _function(path), make()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the new name: no warning at all
        expected = function(mesh, **{new: value})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        got = function(mesh, **{old: value})
    deprecations = [w for w in caught if issubclass(w.category, DeprecationWarning)]
    assert len(deprecations) == 1, [str(w.message) for w in caught]
    message = str(deprecations[0].message)
    assert f"'{old}' is deprecated since meshforge 0.2, use '{new}'" in message
    assert deprecations[0].filename == __file__  # attributed to the caller: shown by default in scripts
    assert _same(got, expected)
    with pytest.raises(ParameterError, match=new):
        function(mesh, **{old: value, new: value})


def test_the_renamed_constant_warns_with_its_new_name():
    from meshforge.geometry import normals

    with pytest.warns(DeprecationWarning, match="WEIGHTINGS is deprecated since meshforge 0.2, use WEIGHTS"):
        assert normals.WEIGHTINGS == normals.WEIGHTS


def _documented_renames() -> set[tuple[str, str]]:
    """(old, new) Python keyword pairs of docs/api.md's vocabulary table (CLI options left out)."""
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    pairs = set()
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 4 or not cells[3] or cells[3] == "replaces" or set(cells[3]) <= {"-"}:
            continue
        new = re.findall(r"`([a-z_]+)`", cells[1])
        old = re.findall(r"(?<!of )`([a-z_]+)`", cells[3])  # not "`--faces` of `lod`"
        pairs |= set(zip(old, new))
    return pairs


def test_every_rename_of_the_api_page_is_tested_here():
    documented = _documented_renames()
    assert ("crease_angle", "feature_angle") in documented  # the table was read
    tested = {(old, new) for _, _, old, new, _ in RENAMED_KEYWORDS}
    assert documented <= tested, documented - tested
    assert tested <= documented, f"renames missing from docs/api.md's table: {tested - documented}"


def _decorated_renames() -> dict[str, dict[str, str]]:
    """Function name -> {old: new} of every ``@renamed_keyword`` in src/meshforge."""
    found: dict[str, dict[str, str]] = {}
    for path in (ROOT / "src" / "meshforge").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef):
                for decorator in node.decorator_list:
                    if (isinstance(decorator, ast.Call)
                            and getattr(decorator.func, "id", getattr(decorator.func, "attr", "")) == "renamed_keyword"):
                        old, new = (arg.value for arg in decorator.args[:2])
                        found.setdefault(node.name, {})[old] = new
    return found


def test_every_renamed_keyword_in_the_code_is_tested_here():
    decorated = {(name, old, new) for name, renames in _decorated_renames().items() for old, new in renames.items()}
    tested = {(path.rsplit(".", 1)[1], old, new) for path, _, old, new, _ in RENAMED_KEYWORDS}
    assert decorated == tested


def test_no_code_of_meshforge_calls_a_deprecated_name():
    renamed = _decorated_renames()
    offenders = []
    for folder in ("src/meshforge", "benchmarks", "docs/figures"):
        for path in (ROOT / folder).rglob("*.py"):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Call):
                    name = getattr(node.func, "id", getattr(node.func, "attr", None))
                    offenders += [f"{path.relative_to(ROOT)}:{node.lineno} {name}({kw.arg}=)"
                                  for kw in node.keywords if kw.arg in renamed.get(name, {})]
                if (isinstance(node, (ast.Attribute, ast.alias, ast.Name))
                        and "WEIGHTINGS" in (getattr(node, "attr", None), getattr(node, "name", None),
                                             getattr(node, "id", None))
                        and path.name != "normals.py"):
                    offenders.append(f"{path.relative_to(ROOT)}:{getattr(node, 'lineno', '?')} WEIGHTINGS")
    assert offenders == []


def test_every_command_parser_builds_without_a_deprecation_warning():
    from meshforge.cli import COMMAND_NAMES, command_parser

    with warnings.catch_warnings():
        warnings.filterwarnings("error", category=DeprecationWarning, module=r"meshforge\.")
        for name in COMMAND_NAMES:
            command_parser(name)


# ------------------------------------------------------------ renamed command-line options of 0.2

# (command, options with the old spelling, the same with the new one, the new spelling, input mesh)
RENAMED_OPTIONS = [
    ("normals", ["--crease-angle", "30"], ["--feature-angle", "30"], "--feature-angle", "tri"),
    ("subdivide", ["--scheme", "catmull-clark", "--crease-angle", "30"],
     ["--scheme", "catmull-clark", "--feature-angle", "30"], "--feature-angle", "quads"),
    ("subdivide", ["--scheme", "loop", "--beta", "warren"], ["--scheme", "loop", "--vertex-rule", "warren"],
     "--vertex-rule", "tri"),
    ("subdivide", ["--scheme", "phong", "--alpha", "0.5"], ["--scheme", "phong", "--shape-factor", "0.5"],
     "--shape-factor", "tri"),
    ("smooth", ["--method", "global", "--alpha", "2"], ["--method", "global", "--anchor-weight", "2"],
     "--anchor-weight", "tri"),
    ("smooth", ["--method", "global", "--beta", "0.03"], ["--method", "global", "--barycenter-weight", "0.03"],
     "--barycenter-weight", "tri"),
]
TESTED_ELSEWHERE = {("lod", "--faces"): "tests/test_progressive.py::test_lod_options",
                    ("convert", "OUT"): "tests/test_cli.py::test_convert_still_takes_the_positional_output_with_a_"
                                        "deprecation_line"}


@pytest.mark.parametrize("command, old, new, replacement, kind", RENAMED_OPTIONS,
                         ids=[f"{c}{o[-2]}" if c != "subdivide" else f"{c}{o[-2]}-{o[1]}"
                              for c, o, _, _, _ in RENAMED_OPTIONS])
def test_each_renamed_option_prints_a_notice_naming_the_new_one_and_does_the_same(
        command, old, new, replacement, kind, tmp_path, capsys):
    from meshforge.cli import main

    source = tmp_path / "in.ply"
    mf.save(_tri() if kind == "tri" else _quads(), source)
    assert main([command, str(source), "-o", str(tmp_path / "new.ply"), *new]) == 0
    assert "deprecated" not in capsys.readouterr().err
    assert main([command, str(source), "-o", str(tmp_path / "old.ply"), *old]) == 0
    notices = [line for line in capsys.readouterr().err.splitlines() if "deprecated" in line]
    assert len(notices) == 1 and notices[0].startswith(f"meshforge {command}: {old[-2]} ")
    assert notices[0].endswith(f" is deprecated since meshforge 0.2, use {replacement}")
    assert (tmp_path / "old.ply").read_bytes() == (tmp_path / "new.ply").read_bytes()


def test_every_hidden_old_option_of_the_parsers_is_tested():
    import argparse

    from meshforge.cli import COMMAND_NAMES, command_parser

    hidden = set()
    for name in COMMAND_NAMES:
        for action in command_parser(name)._actions:
            if action.help == argparse.SUPPRESS:
                hidden |= {(name, option) for option in action.option_strings} or {(name, action.metavar)}
    tested = {(command, old[-2]) for command, old, _, _, _ in RENAMED_OPTIONS if command != "smooth"}
    assert hidden == tested | set(TESTED_ELSEWHERE)
