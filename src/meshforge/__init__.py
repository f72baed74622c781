"""meshforge: polygon mesh processing in one permissively licensed ``pip install``.

>>> import meshforge as mf
>>> m = mf.data.load("spot")
>>> print(mf.analyze(m))

``import meshforge`` imports only the error classes; every subpackage (``mf.geometry``,
``mf.repair``, ``mf.decimation`` …) and the common names (``mf.load``, ``mf.save``, ``mf.Mesh``,
``mf.analyze``, ``mf.orient`` …) are imported on first use, so the import stays cheap and a
command loads only what it runs.
"""

from __future__ import annotations

from ._lazy import attach
from .errors import (
    DegenerateFaceError,
    InconsistentOrientationError,
    InvalidMeshError,
    MeshError,
    MeshIOError,
    MissingDependencyError,
    NonManifoldEdgeError,
    NonManifoldError,
    NonManifoldVertexError,
    NotSolidError,
    NotTriangleMeshError,
    ParameterError,
    SolverError,
)

SUBPACKAGES = (
    "analysis", "cli", "data", "decimation", "deformation", "editing", "errors", "geometry", "halfedge", "io", "mesh",
    "batch", "booleans", "interop", "linalg", "orientation", "pipeline", "progressive", "remeshing", "render",
    "repair", "shapes", "smoothing", "subdivision", "viewer", "volume",
    "spectral", "filters", "warps",
)
"""Public modules and subpackages, each imported on first access as ``meshforge.<name>``."""

_NAMES = {  # name -> the module that defines it
    "Mesh": "mesh",
    "HalfEdges": "halfedge",
    "load": "io",
    "save": "io",
    "analyze": "analysis",
    "TopologyReport": "analysis",
    "orient": "orientation",
    "ProgressiveMesh": "progressive",
    "compile_notice": "_numba",
}

_ERRORS = [
    "MeshError",
    "ParameterError",
    "InvalidMeshError",
    "MeshIOError",
    "NotTriangleMeshError",
    "NonManifoldError",
    "NonManifoldEdgeError",
    "NonManifoldVertexError",
    "InconsistentOrientationError",
    "DegenerateFaceError",
    "SolverError",
    "NotSolidError",
    "MissingDependencyError",
]

__all__ = [*_NAMES, *(name for name in SUBPACKAGES if name != "cli"), *_ERRORS]


_getattr, __dir__ = attach(__name__, SUBPACKAGES, _NAMES)


def _version() -> str:
    """The version in pyproject.toml: the source tree's when run from one, else the installed metadata's."""
    import re
    from pathlib import Path

    pyproject = Path(__file__).resolve().parents[2] / "pyproject.toml"  # src/meshforge/__init__.py in a clone
    if pyproject.is_file():
        project = re.search(r"^\[project\]$(.*?)(?=^\[|\Z)", pyproject.read_text(encoding="utf-8"), re.M | re.S)
        if project and re.search(r'^name\s*=\s*"meshforge"', project.group(1), re.M):
            found = re.search(r'^version\s*=\s*"([^"]+)"', project.group(1), re.M)
            if found:
                return found.group(1)
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("meshforge")
    except PackageNotFoundError:  # neither installed nor a source tree (a copied folder)
        return "0+unknown"


def __getattr__(name: str):  # no return annotation: importing typing would double the import time
    if name == "__version__":  # read on first use: importlib.metadata costs more than the rest of the import
        globals()["__version__"] = value = _version()
        return value
    return _getattr(name)
