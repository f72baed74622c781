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
from .errors import (  # ``X as X``: re-exported to type checkers too (``__all__`` below is built, not listed)
    DegenerateFaceError as DegenerateFaceError,
    InconsistentOrientationError as InconsistentOrientationError,
    InvalidMeshError as InvalidMeshError,
    MeshError as MeshError,
    MeshIOError as MeshIOError,
    MissingDependencyError as MissingDependencyError,
    NonManifoldEdgeError as NonManifoldEdgeError,
    NonManifoldError as NonManifoldError,
    NonManifoldVertexError as NonManifoldVertexError,
    NotSolidError as NotSolidError,
    NotTriangleMeshError as NotTriangleMeshError,
    ParameterError as ParameterError,
    SolverError as SolverError,
)

TYPE_CHECKING = False  # typing's flag without importing typing: the import stays as cheap as it is
if TYPE_CHECKING:  # what __getattr__ imports on first use, spelled out for type checkers (never run)
    from . import (
        analysis as analysis,
        batch as batch,
        booleans as booleans,
        cli as cli,
        data as data,
        decimation as decimation,
        deformation as deformation,
        editing as editing,
        errors as errors,
        filters as filters,
        geometry as geometry,
        halfedge as halfedge,
        interop as interop,
        io as io,
        linalg as linalg,
        mesh as mesh,
        orientation as orientation,
        pipeline as pipeline,
        progressive as progressive,
        remeshing as remeshing,
        render as render,
        repair as repair,
        shapes as shapes,
        smoothing as smoothing,
        spectral as spectral,
        subdivision as subdivision,
        viewer as viewer,
        volume as volume,
        warps as warps,
    )
    from ._numba import compile_notice as compile_notice
    from .analysis import TopologyReport as TopologyReport
    from .analysis import analyze as analyze
    from .halfedge import HalfEdges as HalfEdges
    from .io import load as load
    from .io import save as save
    from .mesh import Mesh as Mesh
    from .orientation import orient as orient
    from .progressive import ProgressiveMesh as ProgressiveMesh

    __version__: str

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


def _lazy_getattr(name: str) -> object:
    if name == "__version__":  # read on first use: importlib.metadata costs more than the rest of the import
        globals()["__version__"] = value = _version()
        return value
    return _getattr(name)


if not TYPE_CHECKING:  # at run time only: to a type checker a name not imported above does not exist
    __getattr__ = _lazy_getattr
