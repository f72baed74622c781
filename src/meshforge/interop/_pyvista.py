"""Conversions between :class:`~meshforge.Mesh` and ``pyvista.PolyData`` (VTK)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import ParameterError
from ..mesh import Mesh
from ._peers import Array, check_mesh, face_array, per_element, require, share
from .layout import from_peer_layout, to_peer_layout

if TYPE_CHECKING:
    import pyvista  # type: ignore[import-not-found, import-untyped, unused-ignore]

__all__ = ["to_pyvista", "from_pyvista"]

#: field data entry naming the point data arrays that were corner attributes
CORNER_FIELD = "meshforge_corner_attributes"


def to_pyvista(mesh: Mesh, *, copy: bool = True) -> pyvista.PolyData:
    """A ``pyvista.PolyData`` holding ``mesh``: polygons as they are, attributes as point and cell data.

    VTK's polygon cells take meshforge's CSR faces directly (int32 offsets and connectivity).
    Vertex attributes become point data and face attributes cell data, under their names and
    dtypes; vertex ``"normal"`` and ``"uv"`` are made the active normals and texture
    coordinates.  VTK has no per-corner data, so corner attributes are split onto copies of
    their vertices (point data ``source_vertex`` maps the copies back, field data
    ``meshforge_corner_attributes`` names them) and :func:`from_pyvista` welds them again.

    Parameters
    ----------
    mesh : Mesh
    copy : bool, default True
        ``copy=False`` shares the points, faces and attribute arrays with VTK (zero-copy);
        VTK ignores numpy's read-only flag, so editing the PolyData in place would then change
        the Mesh — share only when the PolyData is treated as read-only.

    Raises
    ------
    ImportError
        PyVista is not installed (``pip install 'meshforge[interop]'``).
    """
    check_mesh(mesh, "to_pyvista")
    pv = require("pyvista", "meshforge.interop.to_pyvista")
    layout, corner_names = to_peer_layout(mesh, triangles=False, per_vertex=True, where="to_pyvista")
    offsets = share(np.ascontiguousarray(layout.face_offsets, dtype=np.int32), copy)
    connectivity = share(np.ascontiguousarray(layout.face_indices, dtype=np.int32), copy)
    points = share(layout.vertices, copy)
    if layout.n_vertices == 0:
        points = np.zeros((0, 3))
    out: pyvista.PolyData = pv.PolyData()  # PolyData(points) would add a vertex cell per point
    out.SetPoints(pv.vtk_points(points, deep=copy))
    if layout.n_faces:
        out.SetPolys(pv.CellArray.from_arrays(offsets, connectivity, deep=copy))
    for name, values in layout.vertex_attributes.items():
        out.point_data.set_array(share(values, copy), name, deep_copy=copy)
    for name, values in layout.face_attributes.items():
        out.cell_data.set_array(share(values, copy), name, deep_copy=copy)
    normal = layout.vertex_attributes.get("normal")
    if normal is not None and normal.shape == (layout.n_vertices, 3) and normal.dtype.kind == "f":
        out.point_data.active_normals_name = "normal"
    uv = layout.vertex_attributes.get("uv")
    if uv is not None and uv.shape == (layout.n_vertices, 2) and uv.dtype.kind == "f":
        out.point_data.active_texture_coordinates_name = "uv"
    if corner_names:
        out.field_data[CORNER_FIELD] = np.array(corner_names)
    return out


def from_pyvista(polydata: pyvista.PolyData) -> Mesh:
    """The :class:`~meshforge.Mesh` of a ``pyvista.PolyData``: its polygons and triangle strips.

    Polygon cells keep their corners and order; triangle strips (after the polygons, as VTK
    numbers its cells) are decoded into triangles.  Vertex and line cells are not surface and
    are left out (their rows of cell data too).  Point data arrays become vertex attributes and
    cell data arrays face attributes, under their names and dtypes; corner attributes split by
    :func:`to_pyvista` are welded back.  Other datasets (``UnstructuredGrid`` …) are refused:
    ``dataset.extract_surface()`` gives their ``PolyData``.

    Raises
    ------
    ParameterError
        Not a ``pyvista.PolyData``.
    """
    pv = require("pyvista", "meshforge.interop.from_pyvista")
    if not isinstance(polydata, pv.PolyData):
        hint = " (call .extract_surface() first)" if isinstance(polydata, pv.DataSet) else ""
        raise ParameterError(f"from_pyvista: expected a pyvista.PolyData, got {type(polydata).__name__}{hint}")
    vtk_to_numpy = require("vtkmodules.util.numpy_support", "meshforge.interop.from_pyvista", "vtk").vtk_to_numpy

    points = np.asarray(polydata.points) if polydata.n_points else np.zeros((0, 3))
    polys = polydata.GetPolys()
    offsets = vtk_to_numpy(polys.GetOffsetsArray())
    connectivity = vtk_to_numpy(polys.GetConnectivityArray())
    n_polys = len(offsets) - 1 if len(offsets) else 0
    strips = polydata.GetStrips()
    strip_faces = np.zeros((0, 3), np.int64)
    n_strip_cells = strips.GetNumberOfCells()
    if n_strip_cells:
        strip_faces, strip_cell = _strip_triangles(vtk_to_numpy(strips.GetOffsetsArray()),
                                                   vtk_to_numpy(strips.GetConnectivityArray()))
    if len(strip_faces):
        indices = np.concatenate([connectivity.astype(np.int64), strip_faces.ravel()])
        offsets = np.concatenate([offsets[:-1] if n_polys else np.zeros(0, np.int64),
                                  (offsets[-1] if n_polys else 0) + 3 * np.arange(len(strip_faces) + 1)])
    else:
        indices = connectivity
        offsets = offsets if n_polys else np.zeros(1, np.int64)
    n_vertices = len(points)
    vertex: dict[str, Array] = {}
    for name in polydata.point_data.keys():
        array = per_element(polydata.point_data[name], n_vertices)
        if array is not None:
            vertex[name] = array
    # VTK numbers cells verts, lines, polys, strips; cell data has a row for each
    first_poly = polydata.GetVerts().GetNumberOfCells() + polydata.GetLines().GetNumberOfCells()
    rows = np.arange(first_poly, first_poly + n_polys)
    if len(strip_faces):
        rows = np.concatenate([rows, first_poly + n_polys + strip_cell])
    face: dict[str, Array] = {}
    for name in polydata.cell_data.keys():
        array = per_element(polydata.cell_data[name], polydata.n_cells)
        if array is not None:
            face[name] = array[rows]
    names: list[str] = []
    if CORNER_FIELD in polydata.field_data.keys():
        names = [str(n) for n in np.asarray(polydata.field_data[CORNER_FIELD]).ravel()]
    mesh = Mesh(points, face_array(indices), face_offsets=offsets, vertex_attributes=vertex, face_attributes=face,
                allow_degenerate_faces=True)
    return from_peer_layout(mesh, names)


def _strip_triangles(offsets: Array, connectivity: Array) -> tuple[Array, Array]:
    """Triangles of VTK triangle strips and the strip each comes from.

    Strip ``s`` with points ``p_0 … p_{n-1}`` gives ``n - 2`` triangles; triangle ``i`` is
    ``(p_i, p_{i+1}, p_{i+2})`` for even ``i`` and ``(p_{i+1}, p_i, p_{i+2})`` for odd ``i``
    (every other one reversed, so all share the strip's orientation), as VTK's
    ``vtkTriangleStrip::DecomposeStrip``.
    """
    lengths = np.diff(offsets).astype(np.int64)
    count = np.maximum(lengths - 2, 0)
    strip = np.repeat(np.arange(len(lengths)), count)
    local = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count)
    start = offsets[:-1].astype(np.int64)[strip] + local
    a, b, c = connectivity[start], connectivity[start + 1], connectivity[start + 2]
    odd = (local % 2).astype(bool)
    triangles: Array = np.stack([np.where(odd, b, a), np.where(odd, a, b), c], axis=1).astype(np.int64)
    return triangles, strip

