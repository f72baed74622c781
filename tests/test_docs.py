"""Every fenced ```python block of README.md and docs/*.md runs as written.

The blocks of one page run in order in one namespace (a later block may use an earlier block's
names), in a fresh Python process started from a temporary working folder, as a reader who
copies them would.  A ``DeprecationWarning`` raised by the page's own code is an error: the docs
use the current names.

The files the pages read are written into that folder first, from the meshes bundled in
``meshforge.data`` (so the test runs on a fresh clone):

=======================================  =====================================================
file name in the docs                    written from
=======================================  =====================================================
``bunny.ply``, ``bunny.obj``             ``spot_control`` triangulated: 360 closed triangles
``scan.ply``, ``igea.ply``               ``spot`` triangulated: 5,856 closed triangles, with a
                                         per-vertex ``color`` (from the position)
``textured.obj``                         ``spot`` triangulated, with its per-corner UVs
``part.stl``                             ``multibody``: two solids, one inside out
``cycloidal.ply``                        ``joined_tetrahedra``: three non-manifold edges
=======================================  =====================================================
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import meshforge as mf

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

_FENCE = re.compile(r"^```python[ \t]*\n(.*?)^```[ \t]*$", re.S | re.M)


def python_blocks(page: Path) -> list[tuple[int, str]]:
    """(first line number, code) of every fenced ```python block of ``page``."""
    text = page.read_text(encoding="utf-8")
    return [(text.count("\n", 0, m.start(1)) + 1, m.group(1)) for m in _FENCE.finditer(text)]


def write_doc_files(folder: Path) -> None:
    """The files the docs read, from the bundled meshes (see the table above)."""
    small = mf.data.load("spot_control").triangulate()
    spot = mf.data.load("spot").triangulate()
    low, high = spot.vertices.min(axis=0), spot.vertices.max(axis=0)
    coloured = spot.copy_with(vertex_attributes={"color": (spot.vertices - low) / (high - low)},
                              corner_attributes={}, face_attributes={})
    files = {
        "bunny.ply": small, "bunny.obj": small,
        "scan.ply": coloured, "igea.ply": coloured,
        "textured.obj": spot,
        "part.stl": mf.data.load("multibody"),
        "cycloidal.ply": mf.data.load("joined_tetrahedra"),
    }
    for name, mesh in files.items():
        mf.save(mesh, folder / name)


_RUNNER = r"""
import json, sys, warnings
blocks = json.load(open(sys.argv[1], encoding="utf-8"))
page = sys.argv[2]
warnings.filterwarnings("error", category=DeprecationWarning, module="__docs__")
namespace = {"__name__": "__docs__"}
for line, code in blocks:
    # blank lines in front keep the page's line numbers in a traceback
    exec(compile("\n" * (line - 1) + code, page, "exec"), namespace)
"""

# Pages whose blocks cannot run until another helper's change lands: page -> (owner file: what).
EXPECTED_FAILURES: dict[str, str] = {}

PAGES_WITH_CODE = [page for page in PAGES if python_blocks(page)]


def _param(page: Path):
    name = page.relative_to(ROOT).as_posix()
    reason = EXPECTED_FAILURES.get(name)
    marks = [pytest.mark.xfail(strict=True, reason=reason)] if reason else []
    return pytest.param(page, id=name, marks=marks)


@pytest.mark.parametrize("page", [_param(page) for page in PAGES_WITH_CODE])
def test_python_blocks_of_the_page_run_as_written(page, tmp_path):
    write_doc_files(tmp_path)
    blocks = tmp_path / "blocks.json"
    blocks.write_text(json.dumps(python_blocks(page)), encoding="utf-8")
    src = Path(mf.__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(src), os.environ.get("PYTHONPATH", "")])}
    done = subprocess.run([sys.executable, "-c", _RUNNER, str(blocks), str(page)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=900)
    if done.returncode != 0:
        pytest.fail(f"a python block of {page.name} fails:\n{done.stderr[-4000:]}", pytrace=False)


def test_the_readme_and_the_capability_pages_have_python_examples():
    names = {page.relative_to(ROOT).as_posix() for page in PAGES_WITH_CODE}
    assert {"README.md", "docs/io.md", "docs/smoothing.md", "docs/subdivision.md", "docs/decimation.md"} <= names


def test_block_extraction_keeps_line_numbers(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# t\n\n```python\nx = 1\n```\n\n```bash\nls\n```\n```python\ny = x + 1\n```\n")
    assert python_blocks(page) == [(4, "x = 1\n"), (11, "y = x + 1\n")]
