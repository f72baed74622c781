"""Build hook: a wheel built from this source tree ships its numba kernels compiled for this machine.

The project's metadata is in pyproject.toml; this file only replaces setuptools' ``build_py``.  After the
package is copied into the build folder, ``meshforge.cli.precompile.ship`` runs there (in the build
environment, which has numpy, scipy, numba and rich: ``build_support/backend.py`` asks for them) and
writes numba's cache of every kernel into ``meshforge/_kernels/`` with a manifest of what it was
compiled for.  At run time a fresh kernel cache folder adopts them when the source fingerprint,
Python, machine, numpy and numba match (``meshforge._numba``); otherwise kernels compile on first use,
as without them.  ``MESHFORGE_BUILD_KERNELS=0`` skips the step; editable installs never run it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time

from setuptools import setup
from setuptools.command.build_py import build_py


def build_kernels_requested() -> bool:
    return os.environ.get("MESHFORGE_BUILD_KERNELS", "1").strip().lower() not in ("0", "no", "false", "off")


class build_py_with_kernels(build_py):
    """setuptools' build_py, then the kernels compiled into the built package."""

    def run(self) -> None:
        super().run()
        package = os.path.join(self.build_lib, "meshforge")
        shipped = os.path.join(package, "_kernels")
        shutil.rmtree(shipped, ignore_errors=True)  # a previous build's, left in build/lib
        if getattr(self, "editable_mode", False) or not build_kernels_requested():
            return
        jobs = int(os.environ.get("MESHFORGE_BUILD_JOBS", "2" if (os.cpu_count() or 1) > 1 else "1"))
        with tempfile.TemporaryDirectory(prefix="meshforge-build-kernels-") as cache:
            # numba's settings from the environment (NUMBA_BOUNDSCHECK, NUMBA_OPT …) change the machine code:
            # the shipped kernels are compiled with none, and used only where none is set
            env = {key: value for key, value in os.environ.items()
                   if key not in ("PYTHONHOME", "PYTHONSTARTUP") and not key.startswith("NUMBA_")}
            # pip's isolated build environment reaches the interpreter through PYTHONPATH (its sitecustomize): keep it
            path = [os.path.abspath(self.build_lib), *filter(None, os.environ.get("PYTHONPATH", "").split(os.pathsep))]
            env.update(PYTHONPATH=os.pathsep.join(path), NUMBA_CACHE_DIR=cache, PYTHONDONTWRITEBYTECODE="1")
            code = ("import sys; from meshforge.cli.precompile import ship; "
                    "sys.exit(ship(sys.argv[1], jobs=int(sys.argv[2])))")
            start = time.perf_counter()
            done = subprocess.run([sys.executable, "-c", code, os.path.abspath(shipped), str(jobs)], env=env,
                                  cwd=cache)
            if done.returncode != 0:
                # The package works without them (kernels compile on first use): say so, build on.
                shutil.rmtree(shipped, ignore_errors=True)
                print(f"meshforge: compiling the kernels into the wheel failed (exit {done.returncode}); "
                      "the wheel ships none", file=sys.stderr)
            else:
                print(f"meshforge: kernels compiled into the wheel in {time.perf_counter() - start:.0f} s",
                      file=sys.stderr)


setup(cmdclass={"build_py": build_py_with_kernels})
