"""The package passes ``mypy --strict`` with the project's configuration (``[tool.mypy]`` in pyproject.toml).

What is checked and why: docs/typing.md.  mypy keeps its incremental cache in the temporary folder, so a
second run in the same environment re-checks only the changed modules.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "meshforge"

#: Parts of the package whose annotations are not finished yet: their errors are left out of the assertion.
#: Remove an entry once ``mypy src/meshforge/<entry>`` (from the repository root) reports none for it.
PENDING: tuple[str, ...] = ()


_ERROR = re.compile(r"^(?P<path>[^:\n]+):\d+(?::\d+)?: error: .*$", re.M)


def _relative(path: str) -> str:
    try:
        return Path(path).resolve().relative_to(PACKAGE).as_posix()
    except ValueError:  # outside the package (a stub or a library): reported as it is
        return path


def test_package_passes_mypy_strict(monkeypatch: pytest.MonkeyPatch) -> None:
    api = pytest.importorskip("mypy.api", reason="mypy is not installed (pip install 'meshforge[test]')")
    if not PACKAGE.is_dir() or not (ROOT / "pyproject.toml").is_file():
        pytest.skip("needs the source tree (src/meshforge and pyproject.toml)")
    monkeypatch.chdir(ROOT)  # the configuration's paths are relative to the repository root
    cache = Path(tempfile.gettempdir()) / "meshforge-mypy-cache"
    stdout, stderr, status = api.run(["--config-file", str(ROOT / "pyproject.toml"), "--cache-dir", str(cache),
                                      "--no-error-summary", "--hide-error-context", str(PACKAGE)])
    assert status in (0, 1), f"mypy did not run (status {status}):\n{stderr}{stdout}"
    errors = [match.group(0) for match in _ERROR.finditer(stdout)
              if not _relative(match.group("path")).startswith(PENDING)]
    assert not errors, f"{len(errors)} mypy --strict errors:\n" + "\n".join(errors)


def _public_callables():
    """(qualified name, function) for every function a user imports and every public method of the
    classes a user imports: the names in each public subpackage's ``__all__`` (not the command line)."""
    import inspect

    import meshforge as mf
    from meshforge._numba import LazyKernel

    for package in mf.SUBPACKAGES:
        if package == "cli":
            continue
        module = getattr(mf, package)
        for name in getattr(module, "__all__", ()):
            value = getattr(module, name)
            if isinstance(value, LazyKernel):
                value = value.py_func
            if inspect.isfunction(value):
                yield f"meshforge.{package}.{name}", value
            elif inspect.isclass(value) and value.__module__.startswith("meshforge"):
                for attribute, member in vars(value).items():
                    if attribute.startswith("_") and attribute != "__init__":
                        continue
                    member = member.fget if isinstance(member, property) else member
                    if isinstance(member, (staticmethod, classmethod)):
                        member = member.__func__
                    if inspect.isfunction(member):
                        yield f"meshforge.{package}.{name}.{attribute}", member


def test_every_public_function_and_method_is_fully_annotated() -> None:
    """What mypy --strict needs of the public API: every parameter and every return annotated."""
    import inspect

    missing = []
    for qualified, function in _public_callables():
        signature = inspect.signature(function)
        parameters = [p for p in signature.parameters.values() if p.name not in ("self", "cls")]
        bare = [p.name for p in parameters if p.annotation is inspect.Parameter.empty]
        returns = signature.return_annotation is not inspect.Signature.empty or function.__name__ == "__init__"
        if bare or not returns:
            missing.append(f"{qualified}: " + ", ".join(bare + ([] if returns else ["return"])))
    assert not missing, f"{len(missing)} public functions with missing annotations:\n" + "\n".join(missing)


USER_SCRIPT = '''
import numpy as np
from numpy.typing import NDArray

import meshforge as mf
from meshforge.decimation import decimate
from meshforge.geometry.spatial import BVH
from meshforge.remeshing import isotropic

mesh: mf.Mesh = mf.load("bunny.ply")
smoothed = mf.smoothing.taubin(mesh, iterations=10)
assert isinstance(smoothed, mf.Mesh)  # Mesh | (Mesh, SmoothingReport): return_report=False gives the Mesh
remeshed, report = isotropic(mesh, edge_length=0.01)
faces: int = report.faces_after
coarse = decimate(mesh, target_faces=1000)
distance, face, closest, bary = BVH.of(mesh).closest_point(mesh.vertices)
points: NDArray[np.float64] = mesh.vertices
mf.save(remeshed, "out.ply")
version: str = mf.__version__
'''


def test_a_user_script_of_the_public_api_passes_mypy_strict(tmp_path: Path) -> None:
    """The public API as a user's type checker sees it: calls checked against typed signatures."""
    api = pytest.importorskip("mypy.api", reason="mypy is not installed (pip install 'meshforge[test]')")
    if not PACKAGE.is_dir():
        pytest.skip("needs the source tree (src/meshforge)")
    script = tmp_path / "user.py"
    script.write_text(USER_SCRIPT)
    cache = Path(tempfile.gettempdir()) / "meshforge-mypy-cache-user"
    stdout, stderr, status = api.run(["--strict", "--cache-dir", str(cache), "--no-error-summary",
                                      "--ignore-missing-imports", str(script)])
    assert status == 0, f"mypy --strict on a user script:\n{stdout}{stderr}"
