"""Conversions between :class:`~meshforge.Mesh` and ``meshio.Mesh``, and files read or written through meshio."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import MeshIOError, ParameterError
from ..io import atomic_path
from ..mesh import Mesh
from ._peers import Array, check_mesh, per_element, require, share

if TYPE_CHECKING:
    import meshio  # type: ignore[import-not-found, import-untyped, unused-ignore]

__all__ = ["to_meshio", "from_meshio", "load_meshio", "save_meshio"]

_SURFACE_CELLS = ("triangle", "quad", "polygon")
#: cell data holding each cell's position in the mesh's face order, when the blocks reorder faces
ORDER_FIELD = "face_order"
_CORNER_PREFIX = "corner_"


def to_meshio(mesh: Mesh, *, copy: bool = False) -> meshio.Mesh:
    """A ``meshio.Mesh`` holding ``mesh``: one cell block per face degree, attributes as point and cell data.

    Faces of degree 3, 4 and k go to blocks ``"triangle"``, ``"quad"`` and ``"polygon"`` (one
    block per degree, in order of first appearance).  When that order differs from the mesh's
    (mixed degrees interleaved), cell data ``face_order`` records each cell's face index and
    :func:`from_meshio` puts them back.  Vertex attributes become point data, face attributes
    cell data (split by block), corner attributes cell data ``corner_<name>`` of shape
    (cells, k, …) per block.

    Parameters
    ----------
    mesh : Mesh
    copy : bool, default False
        False shares the points and point data (read-only views; meshio holds plain numpy
        arrays, which keep the flag); True gives writable copies.

    Raises
    ------
    ImportError
        meshio is not installed (``pip install 'meshforge[interop]'``).
    """
    check_mesh(mesh, "to_meshio")
    mio = require("meshio", "meshforge.interop.to_meshio")
    degrees = mesh.face_degrees
    kinds, first = np.unique(degrees, return_index=True)
    kinds = kinds[np.argsort(first)]
    order = np.argsort(_rank(degrees, kinds), kind="stable")
    reordered = bool(np.any(order != np.arange(mesh.n_faces)))
    if reordered and ORDER_FIELD in mesh.face_attributes:
        raise ParameterError(f"to_meshio: face attribute {ORDER_FIELD!r} would hold the face order; rename it")
    cells = []
    cell_data: dict[str, list[Array]] = {name: [] for name in mesh.face_attributes}
    cell_data.update({_CORNER_PREFIX + name: [] for name in mesh.corner_attributes})
    if reordered:
        cell_data[ORDER_FIELD] = []
    start = 0
    for k in kinds.tolist():
        count = int(np.count_nonzero(degrees == k))
        faces = order[start:start + count]
        start += count
        corners = (mesh.face_offsets[faces][:, None] + np.arange(k)).ravel()
        cells.append(mio.CellBlock(_cell_type(k), mesh.face_indices[corners].reshape(count, k)))
        for name, values in mesh.face_attributes.items():
            cell_data[name].append(values[faces])
        for name, values in mesh.corner_attributes.items():
            cell_data[_CORNER_PREFIX + name].append(values[corners].reshape((count, k) + values.shape[1:]))
        if reordered:
            cell_data[ORDER_FIELD].append(faces.astype(np.int32))
    return mio.Mesh(share(mesh.vertices, copy), cells,
                    point_data={k: share(v, copy) for k, v in mesh.vertex_attributes.items()},
                    cell_data=cell_data)


def from_meshio(mesh: meshio.Mesh) -> Mesh:
    """The :class:`~meshforge.Mesh` of a ``meshio.Mesh``: its surface cells (triangle, quad, polygon).

    Blocks are concatenated in order (faces sorted back by ``face_order`` when present); other
    cells (vertices, lines, volume cells) are left out — see :func:`load_meshio` for what was
    dropped.  Points of 2-D meshes get z = 0.  Point data becomes vertex attributes, cell data
    of the surface blocks face attributes (``corner_<name>`` of shape (cells, k, …) corner
    attributes), under their names and dtypes.

    Raises
    ------
    ParameterError
        Not a ``meshio.Mesh``, or it has cells but none of a surface type.
    """
    return _from_meshio(mesh)[0]


def load_meshio(path: str | os.PathLike[str], *, file_format: str | None = None) -> tuple[Mesh, dict[str, Any]]:
    """Read a file through meshio (VTK/VTU, Gmsh, Abaqus, Exodus, XDMF, …) as a mesh and a report.

    The report has ``"format"`` (``"meshio"``), ``"vertices"``, ``"faces"``, ``"cell_blocks"``
    (type → cell count, all blocks) and ``"dropped"`` (the cell types that are not surface cells,
    and their counts).  ``load(path, engine="meshio")`` calls this.

    Raises
    ------
    MeshIOError
        meshio cannot read the file, or it holds no surface cells.
    """
    mio = require("meshio", "meshforge.io.load(..., engine='meshio')")
    try:
        source = mio.read(os.fspath(path), file_format=file_format)
    except FileNotFoundError:
        raise MeshIOError(path, "no such file") from None
    except Exception as error:  # meshio raises many kinds (ReadError, KeyError, ValueError …)
        raise MeshIOError(path, f"meshio cannot read it: {type(error).__name__}: {error}") from None
    try:
        mesh, dropped = _from_meshio(source)
    except ParameterError as error:
        raise MeshIOError(path, str(error)) from None
    blocks: dict[str, int] = {}
    for block in source.cells:
        blocks[block.type] = blocks.get(block.type, 0) + len(block.data)
    report = {"format": "meshio", "binary": None, "vertices": mesh.n_vertices, "faces": mesh.n_faces,
              "cell_blocks": blocks, "dropped": dropped}
    return mesh, report


def save_meshio(mesh: Mesh, path: str | os.PathLike[str], *, file_format: str | None = None) -> None:
    """Write ``mesh`` through meshio, atomically (the format from ``file_format`` or the extension).

    Corner attributes are left out (file formats have no place for them) and so are attributes
    a format cannot store (meshio decides).  ``save(mesh, path, engine="meshio")`` calls this.

    Raises
    ------
    MeshIOError
        meshio cannot write the file or this format.
    """
    mio = require("meshio", "meshforge.io.save(..., engine='meshio')")
    check_mesh(mesh, "save_meshio")
    target = Path(path)
    plain = mesh.copy_with(corner_attributes={})
    converted = to_meshio(plain)
    with atomic_path(target, suffix="".join(target.suffixes[-1:])) as temp:  # meshio reads the extension
        try:
            mio.write(temp, converted, file_format=file_format)
        except Exception as error:
            raise MeshIOError(path, f"meshio cannot write it: {type(error).__name__}: {error}") from None


# ----------------------------------------------------------------------------------- helpers


def _from_meshio(source: Any) -> tuple[Mesh, dict[str, int]]:
    if not hasattr(source, "points") or not hasattr(source, "cells"):
        raise ParameterError(f"from_meshio: expected a meshio.Mesh, got {type(source).__name__}")
    points = np.asarray(source.points)
    if points.ndim == 2 and points.shape[1] == 2:
        points = np.concatenate([points, np.zeros((len(points), 1), points.dtype)], axis=1)
    kept = [i for i, block in enumerate(source.cells) if block.type in _SURFACE_CELLS and len(block.data)]
    dropped: dict[str, int] = {}
    for block in source.cells:
        if block.type not in _SURFACE_CELLS:
            dropped[block.type] = dropped.get(block.type, 0) + len(block.data)
    if not kept and any(len(block.data) for block in source.cells):
        raise ParameterError(f"from_meshio: no surface cells ({', '.join(_SURFACE_CELLS)}); the mesh holds "
                             f"{', '.join(sorted(dropped))} cells")
    blocks = [np.asarray(source.cells[i].data) for i in kept]
    degrees = np.concatenate([np.full(len(b), b.shape[1], np.int64) for b in blocks]) if blocks \
        else np.zeros(0, np.int64)
    indices = np.concatenate([b.ravel() for b in blocks]) if blocks else np.zeros(0, np.int64)
    n_faces = len(degrees)
    face: dict[str, Array] = {}
    corner: dict[str, Array] = {}
    for name, per_block in source.cell_data.items():
        if len(per_block) != len(source.cells):
            continue
        parts = [np.asarray(per_block[i]) for i in kept]
        if any(p.ndim == 0 or len(p) != len(b) for p, b in zip(parts, blocks)):
            continue
        if name.startswith(_CORNER_PREFIX) and all(p.ndim >= 2 and p.shape[1] == b.shape[1]
                                                   for p, b in zip(parts, blocks)):
            corner[name[len(_CORNER_PREFIX):]] = np.concatenate([p.reshape((-1,) + p.shape[2:]) for p in parts])
        elif len({p.shape[1:] for p in parts}) == 1:
            face[name] = np.concatenate(parts)
    offsets = np.zeros(n_faces + 1, np.int64)
    np.cumsum(degrees, out=offsets[1:])
    order = face.pop(ORDER_FIELD, None)
    if order is not None and _is_permutation(order, n_faces):
        cell = np.argsort(order)  # the cell that becomes face i
        degrees = degrees[cell]
        new_starts = np.cumsum(degrees) - degrees
        corner_rows = np.repeat(offsets[:-1][cell] - new_starts, degrees) + np.arange(int(offsets[-1]))
        indices = indices[corner_rows]
        face = {k: v[cell] for k, v in face.items()}
        corner = {k: v[corner_rows] for k, v in corner.items()}
        np.cumsum(degrees, out=offsets[1:])
    elif order is not None:
        face[ORDER_FIELD] = order
    vertex: dict[str, Array] = {}
    for name, values in source.point_data.items():
        array = per_element(values, len(points))
        if array is not None:
            vertex[name] = array
    mesh = Mesh(points, indices, face_offsets=offsets, vertex_attributes=vertex, face_attributes=face,
                corner_attributes=corner, allow_degenerate_faces=True)
    return mesh, dropped


def _rank(degrees: Array, kinds: Array) -> Array:
    rank = np.empty(int(kinds.max(initial=0)) + 1, np.int64)
    rank[kinds] = np.arange(len(kinds))
    return rank[degrees]


def _cell_type(degree: int) -> str:
    return {3: "triangle", 4: "quad"}.get(degree, "polygon")


def _is_permutation(values: Array, n: int) -> bool:
    values = np.asarray(values)
    if values.shape != (n,) or values.dtype.kind not in "iu":
        return False
    seen = np.zeros(n, bool)
    inside = (values >= 0) & (values < n)
    if not inside.all():
        return False
    seen[values] = True
    return bool(seen.all())
