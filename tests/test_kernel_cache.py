"""The kernel cache folder: meshforge imports and runs from a read-only install with no writable HOME."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import meshforge

PACKAGE = Path(meshforge.__file__).resolve().parent

SCRIPT = """
import meshforge, meshforge._numba as k
m = meshforge.data.load("chamfer_cube")
print(k.cache_dir)
print(meshforge.analyze(m).euler)
"""


def _read_only_run(tmp_path: Path, writable_tmp: bool) -> subprocess.CompletedProcess:
    install, home, tmp = tmp_path / "site", tmp_path / "home", tmp_path / "tmp"
    shutil.copytree(PACKAGE, install / "meshforge", ignore=shutil.ignore_patterns("__pycache__", "_kernels"))
    home.mkdir()
    tmp.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(HOME=str(home), TMPDIR=str(tmp), PYTHONPATH=str(install), PYTHONDONTWRITEBYTECODE="1")
    read_only = [install, home] + ([] if writable_tmp else [tmp, Path("/tmp"), Path("/var/tmp")])
    python = [sys.executable, "-c", SCRIPT]
    if os.geteuid() == 0:
        # root ignores permission bits: make the folders read-only mounts in a private namespace
        if shutil.which("unshare") is None:
            pytest.skip("running as root without unshare: cannot make a folder read-only")
        mounts = " && ".join(f"mount --bind {p} {p} && mount -o remount,bind,ro {p}" for p in read_only)
        command = ["unshare", "-m", "sh", "-c", f'{mounts} && exec "$@"', "sh", *python]
    elif not writable_tmp:
        pytest.skip("only root can make /tmp read-only (in a private mount namespace)")
    else:
        for folder in read_only:
            for path in [folder, *folder.rglob("*")]:
                path.chmod(path.stat().st_mode & 0o555)
        command = python
    result = subprocess.run(command, env=env, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    if os.geteuid() == 0 and "mount" in result.stderr and result.returncode != 0:
        pytest.skip(f"cannot mount read-only here: {result.stderr.strip()[:200]}")
    return result


def test_import_with_read_only_install_and_home_uses_a_temporary_cache(tmp_path):
    result = _read_only_run(tmp_path, writable_tmp=True)
    assert result.returncode == 0, result.stderr
    cache, euler = result.stdout.split()
    assert cache.startswith(str(tmp_path / "tmp"))
    assert euler == "2"


def test_import_without_any_writable_folder_still_works(tmp_path):
    result = _read_only_run(tmp_path, writable_tmp=False)
    assert result.returncode == 0, result.stderr
    cache, euler = result.stdout.split()
    assert cache == "None" and euler == "2"


# Kernels are made lazily (meshforge._numba.LazyKernel): numba's dispatcher on the first call.
KERNELS_MODULE = """
from meshforge._numba import kernel


@kernel
def doubled(x):
    return 2 * x


@kernel
def doubled_plus_one(x):  # calls another kernel: made against its real dispatcher
    return doubled(x) + 1
"""


def test_a_kernel_first_called_from_many_threads_at_once_works_in_all(tmp_path, monkeypatch):
    import importlib
    import threading

    from meshforge._numba import LazyKernel

    (tmp_path / "threaded_kernels.py").write_text(KERNELS_MODULE)  # numba caches kernels of files only
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("threaded_kernels")
    assert isinstance(module.doubled_plus_one, LazyKernel) and module.doubled_plus_one._dispatcher is None
    start, results = threading.Barrier(8), []

    def call(i):
        start.wait()
        results.append(module.doubled_plus_one(i))

    threads = [threading.Thread(target=call, args=(i,)) for i in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert sorted(results) == [2 * i + 1 for i in range(8)]
    assert len(module.doubled_plus_one.signatures) == 1  # made once, compiled once


def test_importing_a_module_of_kernels_does_not_import_numba_until_a_kernel_runs():
    script = ("import sys\n"
              "import meshforge.geometry.normals as n, meshforge.shapes as s\n"
              "print('numba' in sys.modules)\n"
              "n.vertex_normals(s.icosphere(1))\n"
              "print('numba' in sys.modules)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["False", "True"]


# The cache is found by the package's contents, wherever it is installed (pip keeps no mtimes), and a
# built wheel's kernels (setup.py: meshforge/_kernels with a manifest) are adopted by a fresh cache folder.
UNION_FIND = """
import json, sys
import numpy as np
import meshforge._numba as k
from meshforge._kernels import union_find
k.compile_notice(True)
count, labels = union_find(4, np.array([0, 2], np.int32), np.array([1, 3], np.int32))
assert count == 2 and labels.tolist() == [0, 0, 1, 1], (count, labels)
print(json.dumps({"cache": k.cache_dir, "fingerprint": k.fingerprint, "manifest": k.shipped_manifest()}))
"""


def _installed_copy(where: Path) -> Path:
    """A copy of the package (new modification times, as pip's) in ``where``."""
    shutil.copytree(PACKAGE, where / "meshforge", ignore=shutil.ignore_patterns("__pycache__", "_kernels"))
    return where


def _union_find_run(site: Path, cache: Path) -> tuple[dict, bool]:
    """(what the run printed, whether it compiled a kernel) of the union-find call from ``site``."""
    env = {**{k: v for k, v in os.environ.items() if k != "XDG_CACHE_HOME"},
           "PYTHONPATH": str(site), "NUMBA_CACHE_DIR": str(cache), "PYTHONDONTWRITEBYTECODE": "1"}
    done = subprocess.run([sys.executable, "-c", UNION_FIND], env=env, capture_output=True, text=True,
                          cwd=site, timeout=600)
    assert done.returncode == 0, done.stderr
    import json

    return json.loads(done.stdout), meshforge._numba.NOTICE in done.stderr


def test_the_cache_folder_is_named_after_the_source_contents_not_their_modification_times(tmp_path):
    first, second = _installed_copy(tmp_path / "a"), _installed_copy(tmp_path / "b")
    os.utime(second / "meshforge" / "mesh.py", (1_000_000_000, 1_000_000_000))  # another time, same bytes
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONDONTWRITEBYTECODE": "1"}
    code = "import meshforge._numba as k; print(k.fingerprint)"
    prints = [subprocess.run([sys.executable, "-c", code], env={**env, "PYTHONPATH": str(site)}, cwd=site,
                             capture_output=True, text=True, check=True).stdout.strip() for site in (first, second)]
    assert prints[0] == prints[1] and len(prints[0]) == 12
    with open(second / "meshforge" / "mesh.py", "a", encoding="utf-8") as source:
        source.write("\n# one more line\n")
    changed = subprocess.run([sys.executable, "-c", code], env={**env, "PYTHONPATH": str(second)}, cwd=second,
                             capture_output=True, text=True, check=True).stdout.strip()
    assert changed != prints[0]


def test_kernels_compiled_in_one_copy_of_the_package_load_in_a_copy_elsewhere(tmp_path):
    cache = tmp_path / "cache"
    report, compiled = _union_find_run(_installed_copy(tmp_path / "build"), cache)
    assert compiled
    again, compiled_again = _union_find_run(_installed_copy(tmp_path / "site-packages"), cache)
    assert again["cache"] == report["cache"] and not compiled_again, "the copy elsewhere compiled again"


def test_a_fresh_cache_adopts_shipped_kernels_built_for_this_setup_and_compiles_otherwise(tmp_path):
    import json

    report, compiled = _union_find_run(_installed_copy(tmp_path / "build"), tmp_path / "build-cache")
    assert compiled
    site = _installed_copy(tmp_path / "site-packages")
    shutil.copytree(report["cache"], site / "meshforge" / "_kernels")  # what setup.py ships
    (site / "meshforge" / "_kernels" / "MANIFEST.json").write_text(json.dumps(report["manifest"]))

    used, compiled = _union_find_run(site, tmp_path / "user-cache")
    assert not compiled, "shipped kernels for this source, Python, machine, numpy and numba were not used"
    assert (Path(used["cache"]) / ".shipped").read_text().strip() == "used"

    (site / "meshforge" / "_kernels" / "MANIFEST.json").write_text(json.dumps({**report["manifest"], "numpy": "0.1"}))
    other, compiled = _union_find_run(site, tmp_path / "other-user-cache")
    assert compiled, "kernels shipped for another numpy were used"
    assert "another numpy" in (Path(other["cache"]) / ".shipped").read_text()


def test_an_installed_wheel_s_shipped_kernels_were_adopted():
    """Runs where meshforge is installed from a wheel built with its kernels (CI installs it so)."""
    import json

    from meshforge import _numba

    if not os.path.isdir(_numba.SHIPPED):
        pytest.skip("this meshforge was not installed from a wheel with compiled kernels")
    with open(os.path.join(_numba.SHIPPED, _numba.SHIPPED_MANIFEST), encoding="utf-8") as manifest:
        shipped = json.load(manifest)
    assert shipped["fingerprint"] == _numba.fingerprint
    assert shipped["kernels"] > 50  # every entry kernel the precompile tour reaches
    assert _numba.cache_dir is not None
    verdict = (Path(_numba.cache_dir) / ".shipped").read_text().strip()
    if verdict.startswith("not used: built for another") and set(verdict.split("another ", 1)[1].split(", ")) <= {
            "numpy", "numba"}:
        pytest.skip(f"the build environment's numpy or numba was not the installed one: {verdict}")
    assert verdict == "used", verdict
