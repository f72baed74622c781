"""The package users install: the wheel holds everything, and runs without the source tree.

The wheel tests build the wheel from a copy of the project (``pip wheel --no-deps``), install it
into a fresh virtual environment that does not see this one's packages (its dependencies come
from the wheel's own metadata, through pip and its cache), then run ``meshforge demo`` and a
library call from a folder outside the source tree, on a fresh kernel cache.  They take one to
two minutes, so they run under ``CI=true`` or ``MESHFORGE_TEST_WHEEL=1`` and skip otherwise.

The version tests always run: ``meshforge.__version__`` is the version of ``pyproject.toml``,
read on first use (``import meshforge`` does not pay for ``importlib.metadata``).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

import meshforge as mf

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "meshforge"

RUN_WHEEL_TESTS = os.environ.get("CI", "").lower() == "true" or os.environ.get("MESHFORGE_TEST_WHEEL") == "1"
runs_the_wheel = pytest.mark.skipif(not RUN_WHEEL_TESTS, reason="builds and installs the wheel: set "
                                                               "MESHFORGE_TEST_WHEEL=1 (or CI=true) to run it")


def pyproject_version() -> str:
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    project = re.search(r"^\[project\]$(.*?)(?=^\[|\Z)", text, re.M | re.S).group(1)
    return re.search(r'^version\s*=\s*"([^"]+)"', project, re.M).group(1)


def clean_environment(**extra: str) -> dict[str, str]:
    """This process's environment without anything that would point Python at the source tree."""
    env = {k: v for k, v in os.environ.items()
           if k not in {"PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "VIRTUAL_ENV", "NUMBA_CACHE_DIR"}}
    return {**env, **extra}


def run(command: list[str], **kwargs) -> subprocess.CompletedProcess:
    done = subprocess.run(command, capture_output=True, text=True, **kwargs)
    assert done.returncode == 0, f"{' '.join(map(str, command))} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    return done


# ------------------------------------------------------------------------------------- version


def test_version_is_the_version_of_pyproject():
    assert mf.__version__ == pyproject_version()
    assert re.fullmatch(r"\d+\.\d+\.\d+([.-]?\w+)*", mf.__version__)


def test_import_meshforge_does_not_read_the_package_metadata():
    code = ("import sys, meshforge; assert 'importlib.metadata' not in sys.modules, 'imported at import'; "
            "v = meshforge.__version__; print(v)")
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = run([sys.executable, "-c", code], env=env, cwd=ROOT)
    assert done.stdout.strip() == pyproject_version()


def test_the_changelog_has_a_section_for_this_version():
    changelog = (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")
    assert re.search(rf"^## \[{re.escape(pyproject_version())}\]", changelog, re.M)


def test_the_command_line_prints_the_version():
    from meshforge.cli import main

    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0


def test_the_build_backend_asks_for_the_core_dependencies_to_compile_the_kernels():
    """build_support/backend.py asks for them when a wheel is built with its kernels, not otherwise."""
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    project = re.search(r"^\[project\]$(.*?)(?=^\[|\Z)", text, re.M | re.S).group(1)
    dependencies = re.findall(r'"([^"]+)"', re.search(r"^dependencies = \[(.*?)\]", project, re.M | re.S).group(1))
    sys.path.insert(0, str(ROOT / "build_support"))
    try:
        import backend
    finally:
        sys.path.remove(str(ROOT / "build_support"))
    assert backend.KERNEL_BUILD_REQUIRES == dependencies


# --------------------------------------------------------------------------------------- wheel


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel built from a copy of the project (building in place would leave build/ and egg-info)."""
    work = tmp_path_factory.mktemp("wheel")
    project = work / "project"
    project.mkdir()
    for name in ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md", "LICENSE"):
        shutil.copy2(ROOT / name, project / name)
    shutil.copytree(ROOT / "build_support", project / "build_support", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "src", project / "src", ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "*.egg-info"))
    # Without compiling the kernels into it (minutes): the installed wheel then compiles them on first use, as a
    # wheel built on another machine does.  CI's own install (.ci/run) builds them: see test_kernel_cache.py.
    run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--disable-pip-version-check", "--no-input", "-q",
         "-w", str(work / "dist"), str(project)], timeout=600, env=clean_environment(MESHFORGE_BUILD_KERNELS="0"))
    (built,) = (work / "dist").glob("meshforge-*.whl")
    return built


@pytest.mark.wheel
@runs_the_wheel
def test_the_wheel_holds_every_file_of_the_package_and_its_entry_point(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {path.relative_to(PACKAGE.parent).as_posix() for path in PACKAGE.rglob("*")
                if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc"}
    assert expected - names == set(), "files of src/meshforge missing from the wheel (package-data in pyproject.toml)"
    # what users need beyond the code, named: bundled meshes, the viewer's page, the type-hint marker
    assert {"meshforge/py.typed", "meshforge/viewer/page.html", "meshforge/viewer/viewer.js",
            "meshforge/data/SOURCES.md", "meshforge/data/spot_quadrangulated.obj"} <= names
    assert not any(name.startswith("meshforge/_kernels/") for name in names), "MESHFORGE_BUILD_KERNELS=0 shipped kernels"
    info = f"meshforge-{pyproject_version()}.dist-info"
    entry_points = zipfile.ZipFile(wheel).read(f"{info}/entry_points.txt").decode()
    assert re.search(r"^meshforge\s*=\s*meshforge\.cli:main$", entry_points, re.M)
    metadata = zipfile.ZipFile(wheel).read(f"{info}/METADATA").decode()
    core = [line.split(":", 1)[1].strip() for line in metadata.splitlines()
            if line.startswith("Requires-Dist:") and "extra ==" not in line]
    required = {re.split(r"[<>=!~; ]", line)[0] for line in core if ";" not in line}
    conditional = {re.split(r"[<>=!~; ]", line)[0]: line.split(";", 1)[1].strip() for line in core if ";" in line}
    assert required == {"numpy", "scipy", "numba", "rich"}
    # tomllib's parser for Python 3.10 only (pipeline files are TOML).
    assert set(conditional) == {"tomli"} and "3.11" in conditional["tomli"]


@pytest.mark.wheel
@runs_the_wheel
def test_the_installed_wheel_runs_the_demo_and_the_library_outside_the_source_tree(wheel, tmp_path):
    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", "--without-pip", str(venv)], timeout=120)  # no system site-packages
    python = venv / ("Scripts/python.exe" if os.name == "nt" else "bin/python")
    command = venv / ("Scripts/meshforge.exe" if os.name == "nt" else "bin/meshforge")
    # this environment's pip installs into the new one; dependencies from the wheel's metadata (pip's cache)
    run([sys.executable, "-m", "pip", "--python", str(python), "install", "--disable-pip-version-check",
         "--no-input", "--prefer-binary", "-q", str(wheel)], timeout=900, env=clean_environment())
    outside = tmp_path / "elsewhere"
    outside.mkdir()
    env = clean_environment(NUMBA_CACHE_DIR=str(tmp_path / "kernels"))

    done = run([str(command), "demo", "-o", str(outside / "demo"), "--json"], cwd=outside, env=env, timeout=900)
    report = json.loads(done.stdout)
    assert report["decimation_reached_target"] is True
    assert report["written"], "the demo wrote nothing"
    for written in report["written"]:
        path = Path(written)
        assert path.is_relative_to(outside / "demo") and path.stat().st_size > 0, written
    assert (outside / "demo" / "index.html").is_file()

    check = """
import sys
from pathlib import Path
import meshforge as mf
here = Path(mf.__file__).resolve()
assert here.is_relative_to(Path(sys.prefix).resolve()), here          # the installed copy, not the source tree
assert mf.__version__ == sys.argv[1], (mf.__version__, sys.argv[1])  # from the installed metadata
mesh = mf.data.load("spot").triangulate()                            # bundled data read from the wheel
coarse, result = mf.decimation.decimate(mesh, target_faces=500)
report = mf.analyze(coarse)
assert result.reached and coarse.n_faces <= 500, result
assert report.euler == 2 and report.boundary_loops == 0, report      # a closed sphere-like surface stays one
print(coarse.n_faces)
"""
    done = run([str(python), "-c", check, pyproject_version()], cwd=outside, env=env, timeout=600)
    assert 0 < int(done.stdout) <= 500
