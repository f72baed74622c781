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
    NonManifoldEdgeError,
    NonManifoldError,
    NonManifoldVertexError,
    NotTriangleMeshError,
    ParameterError,
    SolverError,
)

__version__ = "0.1.0"

SUBPACKAGES = (
    "analysis", "cli", "data", "decimation", "editing", "errors", "geometry", "halfedge", "io", "mesh",
    "linalg", "orientation", "progressive", "render", "repair", "shapes", "smoothing", "subdivision", "viewer",
    "pipeline", "batch",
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
]

__all__ = [*_NAMES, *(name for name in SUBPACKAGES if name != "cli"), *_ERRORS]


__getattr__, __dir__ = attach(__name__, SUBPACKAGES, _NAMES)
