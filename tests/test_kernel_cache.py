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
    shutil.copytree(PACKAGE, install / "meshforge", ignore=shutil.ignore_patterns("__pycache__"))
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
