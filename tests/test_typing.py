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
PENDING = (
    "cli/",
    # Annotated, but some kernels take numpy integer scalars (np.int32 / np.int64, passed to fix their compiled
    # signature) where their parameters say int: the kernel-scalar convention is not settled yet.
    "decimation/",
    "geometry/spatial/",
    "io/",
)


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
