"""Attributes through decimation: the attribute quadric's coordinates, corner records and seams.

- **Attribute quadric** (Garland & Heckbert 1998): the chosen float vertex attributes become
  coordinates x_k = s_k · value_k next to the position, with one scale per attribute
  s = ``attribute_weight`` × (bounding-box diagonal / the attribute's range), the range being the
  largest (max − min) over its columns (1 when the attribute is constant).  So a weight of 1
  makes the attribute's full range as long as the mesh's diagonal, whatever its units, and its
  columns keep their relative scale (a colour stays a colour).  The engine keeps these
  coordinates per vertex and moves them with the collapses; :meth:`CarriedAttributes.finish`
  divides them back.
- **Corner records.** Each face keeps its three (vertex, corner values…) records as the first
  columns of the editing core's ``face_data`` (a face attribute of the work mesh): the core
  carries the face data of surviving faces, the engine rewrites the records of the faces around
  each collapse, and the output's corner attributes are read back from them, matched by vertex.
- **Seams.** An edge is a seam when its two faces' corner values differ at either end (by more
  than ``SEAM_TOLERANCE`` × the column's range), and every boundary edge is one (the boundary of
  a chart).  Vertices with one or three or more seam edges are corners (locked).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._numba import kernel
from ..editing._editable import nearest_columns, unpack_columns
from ..mesh import Mesh
from ._costs import MAX_QUADRIC_ATTRIBUTES
from ..errors import ParameterError

SEAM_TOLERANCE = 1e-6
"""Two corner values differ when they are farther apart than this × the range of their column
(so values that went through float32 still match; PMP's texture-seam test uses 1e−2 absolute)."""

CORNER_RECORDS = "__decimation_corner_records__"
"""The work mesh's face attribute holding the corner records (removed from the output)."""

QuadricColumn = tuple[str, np.dtype[Any], tuple[int, ...], int, int, float]
"""How a quadric attribute sits in the coordinates: (name, dtype, tail shape, first column, columns, scale)."""
CornerColumn = tuple[str, np.dtype[Any], tuple[int, ...], bool]
"""How a corner attribute is packed: (name, dtype, tail shape, copied from the nearer end)."""


@dataclass
class CarriedAttributes:
    """What ``decimate`` carries besides the editing core's vertex and face attributes.

    ``mesh``: the work mesh for the engine (quadric attributes taken out of the vertex
    attributes, corner attributes replaced by the corner records); ``order``: the input's vertex
    attribute names; ``coords`` (V, m): the attribute quadric's coordinates, ``values`` (V, m)
    the attributes unscaled (None without the attribute quadric); ``corner_values`` (C, k),
    ``corner_nearest`` (k,): the packed corner attributes (None without them).
    """

    mesh: Mesh
    order: tuple[str, ...]
    coords: NDArray[np.float64] | None = None
    values: NDArray[np.float64] | None = None
    quadric_layout: tuple[QuadricColumn, ...] = ()
    corner_values: NDArray[np.float64] | None = None
    corner_nearest: NDArray[np.bool_] | None = None
    corner_layout: tuple[CornerColumn, ...] = ()

    @classmethod
    def prepare(cls, mesh: Mesh, *, quadric_attributes: Sequence[str] | None, attribute_weight: float,
                corner_names: Sequence[str] = ()) -> CarriedAttributes:
        """Split ``mesh``'s attributes into what the engine carries and how (see the module docstring)."""
        vertex_attributes = dict(mesh.vertex_attributes)
        plan = cls(mesh=mesh, order=tuple(vertex_attributes))
        if quadric_attributes is not None:
            blocks: list[NDArray[np.float64]] = []
            unscaled: list[NDArray[np.float64]] = []
            layout: list[QuadricColumn] = []
            start = 0
            for name in quadric_attributes:
                values = vertex_attributes.pop(name)
                block = np.asarray(values, np.float64).reshape(mesh.n_vertices, math.prod(values.shape[1:]))
                spread = (block.max(axis=0) - block.min(axis=0)).max() if block.size else 0.0
                spread = float(spread) if spread > 0.0 else 1.0
                scale = float(attribute_weight) * (mesh.bbox_diagonal if mesh.bbox_diagonal > 0.0 else 1.0) / spread
                blocks.append(block * scale)
                unscaled.append(block)
                layout.append((name, values.dtype, values.shape[1:], start, block.shape[1], scale))
                start += block.shape[1]
            plan.coords = np.ascontiguousarray(np.concatenate(blocks, axis=1) if blocks
                                               else np.zeros((mesh.n_vertices, 0)))
            plan.values = np.concatenate(unscaled, axis=1) if unscaled else plan.coords
            plan.quadric_layout = tuple(layout)
        face_attributes = dict(mesh.face_attributes)
        if corner_names and mesh.n_faces:  # (zero-row face attributes trip the editing core's packing)
            columns: list[NDArray[np.float64]] = []
            corner_layout: list[CornerColumn] = []
            for name in corner_names:
                values = np.asarray(mesh.corner_attributes[name])
                columns.append(values.reshape(mesh.n_corners, math.prod(values.shape[1:])).astype(np.float64))
                corner_layout.append((name, values.dtype, values.shape[1:], values.dtype.kind != "f"))
            plan.corner_values = np.ascontiguousarray(np.concatenate(columns, axis=1))
            plan.corner_nearest = nearest_columns(corner_layout)
            plan.corner_layout = tuple(corner_layout)
            records = np.empty((mesh.n_faces, 3, 1 + plan.corner_values.shape[1]))
            records[:, :, 0] = mesh.triangles
            records[:, :, 1:] = plan.corner_values.reshape(mesh.n_faces, 3, plan.corner_values.shape[1])
            face_attributes = {CORNER_RECORDS: records, **face_attributes}  # first: columns 0 … of face_data
        plan.mesh = mesh.copy_with(vertex_attributes=vertex_attributes, face_attributes=face_attributes,
                                   corner_attributes={})
        return plan

    @property
    def corner_mode(self) -> bool:
        return self.corner_values is not None

    def seam_edges(self) -> NDArray[np.bool_]:
        """(E,) bool per edge of ``mesh.halfedges``: corner values differ at either end, or a boundary edge."""
        he = self.mesh.halfedges
        values = self.corner_values
        assert values is not None  # called in corner mode only
        spread = values.max(axis=0) - values.min(axis=0) if len(values) else np.zeros(values.shape[1])
        seam: NDArray[np.bool_] = _seam_edges(he.he_to_vertex, he.he_face, self.mesh.triangles, values,
                                              SEAM_TOLERANCE * spread)
        return seam

    def finish(self, out: Mesh, source: NDArray[np.integer[Any]], coords: NDArray[np.float64] | None) -> Mesh:
        """The output mesh: quadric attributes from the engine's ``coords`` (per vertex slot; ``source``
        maps output vertices to slots), corner attributes from the records, the input's attribute order."""
        vertex_attributes = dict(out.vertex_attributes)
        if self.coords is not None:
            assert coords is not None and self.values is not None  # given with the attribute quadric
            moved = coords[source]
            original = self.coords[source]
            unmoved = moved == original
            for name, dtype, tail, start, width, scale in self.quadric_layout:
                block = moved[:, start:start + width] / scale
                # Vertices never moved keep their input values exactly (not value·s/s).
                block = np.where(unmoved[:, start:start + width], self.values[source, start:start + width], block)
                vertex_attributes[name] = block.astype(dtype).reshape((len(source),) + tuple(tail))
        vertex_attributes = {k: vertex_attributes[k] for k in self.order if k in vertex_attributes}
        face_attributes = dict(out.face_attributes)
        corner_attributes = {}
        if self.corner_mode:
            records = face_attributes.pop(CORNER_RECORDS)
            corner_attributes = _corner_attributes(records, out.triangles, source, self.corner_layout)
        return out.copy_with(vertex_attributes=vertex_attributes, face_attributes=face_attributes,
                             corner_attributes=corner_attributes)


def _corner_attributes(records: NDArray[np.float64], triangles: NDArray[np.int32], source: NDArray[np.integer[Any]],
                       layout: Sequence[CornerColumn]) -> dict[str, NDArray[Any]]:
    """Per output corner (face j, corner i at output vertex u) the values of face j's record of
    vertex ``source[u]``."""
    slots = source[triangles]  # (F, 3): the state's vertex of each output corner
    match = records[:, None, :, 0] == slots[:, :, None]  # (F, corner, record)
    if not match.any(axis=2).all():
        raise AssertionError("decimation lost a corner record")  # the engine keeps one per corner
    which = match.argmax(axis=2)
    values = np.take_along_axis(records[:, :, 1:], which[:, :, None], axis=1)
    return unpack_columns(values.reshape(len(triangles) * 3, records.shape[2] - 1), layout)


def seam_valence(he_to: NDArray[np.int32], seam_edge: NDArray[np.bool_], n_vertices: int) -> NDArray[np.intp]:
    """(V,) the number of seam edges at each vertex."""
    ends = he_to[: 2 * len(seam_edge)].reshape(-1, 2)[seam_edge]
    return np.bincount(ends.ravel(), minlength=n_vertices)


def check_quadric_attributes(mesh: Mesh, names: Sequence[str]) -> None:
    """``names`` (checked by ``DecimationSettings``) are float vertex attributes of ``mesh``,
    finite, of at most MAX_QUADRIC_ATTRIBUTES columns in all (ParameterError otherwise)."""
    columns = 0
    for name in names:
        if name not in mesh.vertex_attributes:
            where = " (it is a corner attribute: the quadric takes vertex attributes)" \
                if name in mesh.corner_attributes else ""
            raise ParameterError(f"quadric attribute {name!r} is not a vertex attribute of the mesh{where}; "
                                 f"it has {sorted(mesh.vertex_attributes)}")
        values = np.asarray(mesh.vertex_attributes[name])
        if values.dtype.kind != "f":
            raise ParameterError(f"quadric attribute {name!r} must be floating point, got {values.dtype}")
        if not np.isfinite(values).all():
            raise ParameterError(f"quadric attribute {name!r} has NaN or infinite values")
        columns += math.prod(values.shape[1:])
    if columns > MAX_QUADRIC_ATTRIBUTES:
        raise ParameterError(f"quadric attributes have {columns} columns; at most {MAX_QUADRIC_ATTRIBUTES} are "
                             "supported")


# ---------------------------------------------------------------------- kernels
@kernel
def _seam_edges(he_to: NDArray[np.int32], he_face: NDArray[np.int32], triangles: NDArray[np.int32],
                values: NDArray[np.float64], tolerance: NDArray[np.float64]) -> NDArray[np.bool_]:
    n_e = len(he_to) // 2
    seam = np.zeros(n_e, np.bool_)
    for e in range(n_e):
        f0 = he_face[2 * e]
        f1 = he_face[2 * e + 1]
        if f0 < 0 or f1 < 0:
            seam[e] = True
            continue
        for v in (he_to[2 * e], he_to[2 * e + 1]):
            c0 = 3 * f0 + _corner_of(triangles, f0, v)
            c1 = 3 * f1 + _corner_of(triangles, f1, v)
            for k in range(values.shape[1]):
                if abs(values[c0, k] - values[c1, k]) > tolerance[k]:
                    seam[e] = True
    return seam


@kernel(inner=True)
def _corner_of(triangles: NDArray[np.int32], f: int, v: int) -> int:
    if triangles[f, 0] == v:
        return 0
    return 1 if triangles[f, 1] == v else 2
