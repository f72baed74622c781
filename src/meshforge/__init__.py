"""meshforge: polygon mesh processing in one permissively licensed ``pip install``.

>>> import meshforge as mf
>>> m = mf.load("bunny.ply")
>>> print(mf.analyze(m))
"""

from . import _numba  # noqa: F401  (chooses the kernel cache folder before any kernel exists)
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
from .mesh import Mesh
from .io import load, save
from .halfedge import HalfEdges
from .analysis import analyze, TopologyReport
from . import data, decimation, editing, geometry, orientation, shapes, smoothing, subdivision
from .orientation import orient
from .progressive import ProgressiveMesh

__version__ = "0.1.0"

__all__ = [
    "Mesh",
    "HalfEdges",
    "load",
    "save",
    "analyze",
    "TopologyReport",
    "data",
    "decimation",
    "editing",
    "orientation",
    "orient",
    "ProgressiveMesh",
    "smoothing",
    "subdivision",
    "geometry",
    "shapes",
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
