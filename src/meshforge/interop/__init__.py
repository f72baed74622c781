"""Conversions to and from the mesh types of other libraries: trimesh, Open3D, PyVista, meshio.

>>> import meshforge as mf
>>> tm = mf.interop.to_trimesh(mesh)           # a trimesh.Trimesh
>>> back = mf.interop.from_trimesh(tm)          # the same Mesh, bit for bit

Each peer is imported when a converter first needs it; a missing one raises an ``ImportError``
naming the package and the extra that installs them all (``pip install 'meshforge[interop]'``).
What both sides can hold is kept — polygons (PyVista, meshio) or a triangulation with the map
back to them (trimesh, Open3D), vertex normals and colours, texture coordinates, face and corner
attributes — and a round trip mesh → peer → mesh gives back the same arrays bit for bit.  The
layout helpers the converters share (triangulation maps, split corners) are in
:mod:`meshforge.interop.layout`.
"""

from __future__ import annotations

from ._meshio import from_meshio, load_meshio, save_meshio, to_meshio
from ._open3d import from_open3d, to_open3d
from ._pyvista import from_pyvista, to_pyvista
from ._trimesh import from_trimesh, to_trimesh
from .layout import TriangulationMap, triangulation_map

__all__ = [
    "to_trimesh",
    "from_trimesh",
    "to_open3d",
    "from_open3d",
    "to_pyvista",
    "from_pyvista",
    "to_meshio",
    "from_meshio",
    "load_meshio",
    "save_meshio",
    "TriangulationMap",
    "triangulation_map",
]
