"""The level loop every scheme shares: attributes in, k steps, a new Mesh (and S) out.

A scheme supplies ``make_level(topo) -> Level``: the linear :class:`Step` of the vertex data,
the child topology, the parent face of each child face and the corner stencil.  This module
carries the attributes through those steps:

* floating-point **vertex attributes** (colours, per-vertex UVs …) ride along with the
  positions and get exactly the same masks (one ``S @ [positions | attributes]`` per level);
  ``"normal"`` is dropped (the surface moved: recompute normals on the result), and so are
  integer / boolean vertex attributes (no meaningful average);
* floating-point **corner attributes** (face-varying UVs) go through the scheme's corner
  stencil, which only mixes corners of one parent face, so UV seams stay where they were;
  other corner attributes are dropped;
* **face attributes** of any dtype are copied from the parent face.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import NotTriangleMeshError, ParameterError
from ..mesh import Mesh
from ._stencil import Stencil, Step, chain_matrices
from ._topology import Topology

if TYPE_CHECKING:
    import scipy.sparse as sp

    from ._creases import Sharpness

Subdivided = Union[Mesh, "tuple[Mesh, sp.csr_array]"]
"""What a scheme returns: the mesh, or the mesh and its subdivision matrix S when ``return_matrix=True``."""

__all__ = ["Level", "run_levels", "check_levels", "require_triangles", "VertexData", "Subdivided"]


@dataclass
class Level:
    """One step: the vertex map, the child topology, and — called only when attributes need
    them — the parent face of each child face and the corner-attribute stencil."""

    step: Step
    topology: Topology
    face_parent: Callable[[], np.ndarray]
    corners: Callable[[], Stencil] | None


MAX_LEVELS = 12
"""The most levels one call applies: each multiplies the faces by 3 or 4 (4¹² ≈ 17 million faces from one)."""


def check_levels(levels: int, *, minimum: int = 0) -> int:
    if isinstance(levels, bool) or not isinstance(levels, (int, np.integer)) or not minimum <= levels <= MAX_LEVELS:
        raise ParameterError(f"levels must be an integer in {minimum}..{MAX_LEVELS} (each level multiplies the "
                             f"faces by 3 or 4), got {levels!r}")
    return int(levels)


def require_triangles(mesh: Mesh, scheme: str, alternative: str = "catmull_clark") -> None:
    if mesh.n_faces and not mesh.is_triangle_mesh:
        degrees = ", ".join(map(str, np.unique(mesh.face_degrees)))
        raise NotTriangleMeshError(
            f"{scheme} needs a triangle mesh, but faces have degrees {degrees}; "
            f"call mesh.triangulate() first (or use {alternative}, which takes any polygons)"
        )


class VertexData:
    """Positions and float vertex attributes packed column-wise into one (V, d) array."""

    def __init__(self, mesh: Mesh):
        columns = [mesh.vertices]
        self.layout: list[tuple[str, tuple[int, ...], np.dtype[Any], slice]] = []
        start = 3
        for name, values in mesh.vertex_attributes.items():
            if name == "normal" or values.dtype.kind not in "f":
                continue
            flat = values.reshape(len(values), -1).astype(np.float64)
            self.layout.append((name, values.shape[1:], values.dtype, slice(start, start + flat.shape[1])))
            columns.append(flat)
            start += flat.shape[1]
        self.array = np.concatenate(columns, axis=1) if len(columns) > 1 else mesh.vertices

    def unpack(self, array: NDArray[np.float64]) -> tuple[NDArray[np.float64], dict[str, NDArray[Any]]]:
        attributes = {name: array[:, s].reshape((len(array),) + shape).astype(dtype)
                      for name, shape, dtype, s in self.layout}
        return np.ascontiguousarray(array[:, :3]), attributes


def float_attributes(attributes: Mapping[str, NDArray[Any]]) -> dict[str, NDArray[Any]]:
    return {name: values for name, values in attributes.items() if values.dtype.kind == "f"}


def run_levels(mesh: Mesh, levels: int, make_level: Callable[[Topology], Level], *,
               return_matrix: bool = False, topology: Topology | None = None,
               finish: Callable[[Topology], Stencil] | None = None) -> Subdivided:
    """Apply ``levels`` steps of a scheme; returns the new mesh, or ``(mesh, S)``.

    ``finish(topo)``, when given, returns a square :class:`Stencil` on the last level's vertices
    (the limit projection), applied after the last step and included in ``S``.
    """
    topo = topology if topology is not None else Topology.from_mesh(mesh)
    data = VertexData(mesh)
    X = data.array
    corner_attrs = float_attributes(mesh.corner_attributes)
    corner_names = list(corner_attrs)
    C = (np.concatenate([v.reshape(len(v), -1).astype(np.float64) for v in corner_attrs.values()], axis=1)
         if corner_attrs else None)
    corner_shapes = [(v.shape[1:], v.dtype, int(np.prod(v.shape[1:], dtype=int))) for v in corner_attrs.values()]
    face_source = np.arange(mesh.n_faces)
    matrices: list[sp.csr_array] = []
    for _ in range(levels):
        level = make_level(topo)
        X = level.step.apply(X)
        if return_matrix:
            matrices.append(level.step.matrix())
        if C is not None:
            C = level.corners().apply(C) if level.corners is not None else None
        if mesh.face_attributes:
            face_source = face_source[level.face_parent()]
        topo = level.topology
    if finish is not None:
        stencil = finish(topo)
        X = stencil.apply(X)
        if return_matrix:
            matrices.append(stencil.matrix())

    vertices, vertex_attributes = data.unpack(X)
    corner_attributes: dict[str, NDArray[Any]] = {}
    if C is not None:
        col = 0
        for name, (shape, dtype, width) in zip(corner_names, corner_shapes):
            corner_attributes[name] = C[:, col:col + width].reshape((len(C),) + shape).astype(dtype)
            col += width
    face_attributes = {name: values[face_source] for name, values in mesh.face_attributes.items()}
    result = build_mesh(vertices, topo, vertex_attributes, face_attributes, corner_attributes)
    if not return_matrix:
        return result
    if not matrices:
        import scipy.sparse as sp

        return result, sp.identity(mesh.n_vertices, format="csr")
    return result, chain_matrices(matrices)


def build_mesh(vertices: ArrayLike, topo: Topology, vertex_attributes: Mapping[str, ArrayLike] | None = None,
               face_attributes: Mapping[str, ArrayLike] | None = None,
               corner_attributes: Mapping[str, ArrayLike] | None = None) -> Mesh:
    faces, offsets = topo.face_arrays()
    return Mesh(vertices, faces, face_offsets=offsets, vertex_attributes=vertex_attributes,
                face_attributes=face_attributes, corner_attributes=corner_attributes,
                allow_degenerate_faces=True)


class CreasedLevels:
    """One level after another of a crease-aware scheme, carrying the sharpness down to the children.

    ``step(topo, sharp)`` gives the level's stencils, ``split(topo)`` its child topology
    (child, parent map, corner stencil) and ``new_edges(topo)`` how many child edges the split
    creates, which the children's sharpness arrays are sized by.
    """

    def __init__(self, sharp: Sharpness | Callable[[], Sharpness], step: Callable[[Topology, Sharpness], Step],
                 split: Callable[[Topology], tuple[Topology, Callable[[], NDArray[np.integer[Any]]], Callable[[], Stencil] | None]],
                 new_edges: Callable[[Topology], int]) -> None:
        self._sharp = sharp
        self._step, self._split, self._new_edges = step, split, new_edges

    @property
    def sharp(self) -> Sharpness:
        """The sharpness of the level about to be subdivided (the children's, built on demand)."""
        if callable(self._sharp):
            self._sharp = self._sharp()
        return self._sharp

    def make(self, topo: Topology) -> Level:
        sharp = self.sharp
        step = self._step(topo, sharp)
        child, parent, corner_stencil = self._split(topo)
        n_new, n_child = self._new_edges(topo), child.n_vertices
        self._sharp = lambda: sharp.for_children(n_new, n_child)
        return Level(step, child, parent, corner_stencil)
