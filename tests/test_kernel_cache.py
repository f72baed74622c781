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
