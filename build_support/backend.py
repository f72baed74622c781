"""The build backend: setuptools', asking for meshforge's run-time dependencies when a wheel is built.

``setup.py`` compiles the numba kernels into the wheel, which needs numpy, scipy, numba and rich in the
build environment.  They are asked for only where they are used: a wheel build without
``MESHFORGE_BUILD_KERNELS=0``.  Editable installs and source distributions need setuptools alone.
"""

from __future__ import annotations

import os

from setuptools import build_meta as _setuptools
from setuptools.build_meta import *  # noqa: F401,F403  (the PEP 517 and PEP 660 hooks)

KERNEL_BUILD_REQUIRES = ["numpy>=1.24", "scipy>=1.10", "numba>=0.59", "rich>=13", "tomli>=1.1; python_version < '3.11'"]
"""The core dependencies of pyproject.toml: what compiling the kernels imports."""


def _build_kernels() -> bool:
    return os.environ.get("MESHFORGE_BUILD_KERNELS", "1").strip().lower() not in ("0", "no", "false", "off")


def get_requires_for_build_wheel(config_settings=None):  # type: ignore[no-untyped-def]
    requires = list(_setuptools.get_requires_for_build_wheel(config_settings))
    return requires + (KERNEL_BUILD_REQUIRES if _build_kernels() else [])
