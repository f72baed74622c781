"""Booleans of solids — union, difference, intersection — and crops by a box or a half-space.

The arrangement is computed by manifold3d (E. Lengyel's Manifold library, Apache-2.0: exact
topology from symbolic perturbation, guaranteed manifold output), installed with the
``meshforge[booleans]`` extra.  Meshes cross the boundary in float64 (``Mesh64``): positions
and the float vertex attributes (``normal``, ``uv``, ``color`` …, as extra properties that
manifold3d interpolates on new vertices); the result's face attribute ``operand`` says which
input each face came from (0 for ``a``, 1 for ``b``, 2 for the cutting box, −1 for the cap of a
plane cut).

Inputs must be closed, manifold and consistently oriented (a closed surface facing inwards is
turned outwards); otherwise :class:`~meshforge.errors.NotSolidError` says what is wrong and
suggests ``meshforge repair --volumetric`` (or pass ``repair=True`` to repair them here with
:func:`meshforge.volume.repair_volumetric`).
"""

from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import MissingDependencyError, NotSolidError, ParameterError
from .mesh import Mesh

if TYPE_CHECKING:
    from manifold3d import Manifold, Mesh64  # no type information: Any to mypy

__all__ = ["boolean", "union", "difference", "intersection", "crop", "OPERATIONS", "to_manifold", "from_manifold"]

OPERATIONS = ("union", "difference", "intersection")


def boolean(a: Mesh, b: Mesh, *, operation: str = "union", repair: bool = False) -> Mesh:
    """The union A ∪ B, difference A − B or intersection A ∩ B of two solids.

    Parameters
    ----------
    a, b : Mesh
        Closed, manifold, consistently oriented meshes (polygons are triangulated).
    operation : {"union", "difference", "intersection"}, default "union"
    repair : bool, default False
        Repair an operand that is not a solid with :func:`meshforge.volume.repair_volumetric`
        (default settings) instead of raising :class:`NotSolidError`.

    Returns
    -------
    Mesh
        Closed and manifold, outward oriented; empty when the result is empty.
    """
    if operation not in OPERATIONS:
        raise ParameterError(f"operation must be one of {', '.join(OPERATIONS)}, got {operation!r}")
    left = to_manifold(a, repair=repair, name="a")
    right = to_manifold(b, repair=repair, name="b")
    if operation == "union":
        result = left + right
    elif operation == "difference":
        result = left - right
    else:
        result = left ^ right
    return from_manifold(result, like=a, operands={left.original_id(): 0, right.original_id(): 1})


def union(a: Mesh, b: Mesh, *, repair: bool = False) -> Mesh:
    """A ∪ B (see :func:`boolean`)."""
    return boolean(a, b, operation="union", repair=repair)


def difference(a: Mesh, b: Mesh, *, repair: bool = False) -> Mesh:
    """A − B (see :func:`boolean`)."""
    return boolean(a, b, operation="difference", repair=repair)


def intersection(a: Mesh, b: Mesh, *, repair: bool = False) -> Mesh:
    """A ∩ B (see :func:`boolean`)."""
    return boolean(a, b, operation="intersection", repair=repair)


def crop(mesh: Mesh, *, box: ArrayLike | None = None, plane: tuple[ArrayLike, ArrayLike] | None = None,
         repair: bool = False) -> Mesh:
    """The part of a solid inside an axis-aligned box, or on one side of a plane.

    Parameters
    ----------
    mesh : Mesh
        A closed, manifold, consistently oriented mesh.
    box : (2, 3) array_like, optional
        ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]``: keep the intersection with the box.
    plane : (point, normal), optional
        Keep the half-space {x : normal · (x − point) ≥ 0}, the side the normal points to.
    repair : bool, default False
        As for :func:`boolean`.

    Returns
    -------
    Mesh
        Closed and manifold: the cut is capped.
    """
    if (box is None) == (plane is None):
        raise ParameterError("give one of box=[[xmin, ymin, zmin], [xmax, ymax, zmax]] and plane=(point, normal)")
    solid = to_manifold(mesh, repair=repair, name="mesh")
    manifold3d = _manifold3d()
    if box is not None:
        box = np.asarray(box, np.float64)
        if box.shape != (2, 3) or not np.isfinite(box).all() or (box[1] <= box[0]).any():
            raise ParameterError(f"box must be [[xmin, ymin, zmin], [xmax, ymax, zmax]] with min < max, "
                                 f"got {np.asarray(box).tolist()}")
        cube = manifold3d.Manifold.cube(tuple(box[1] - box[0])).translate(tuple(box[0]))
        cube = cube.as_original()
        result = solid ^ cube
    else:
        assert plane is not None  # exactly one of box and plane was given
        try:
            point, normal = (np.asarray(part, np.float64).reshape(3) for part in plane)
        except (TypeError, ValueError):
            raise ParameterError(f"plane must be (point, normal), two 3-vectors, got {plane!r}") from None
        length = float(np.linalg.norm(normal))
        if not (np.isfinite(point).all() and np.isfinite(length) and length > 0):
            raise ParameterError(f"plane needs a finite point and a non-zero normal, got {plane!r}")
        normal = normal / length
        result = solid.trim_by_plane(tuple(normal), float(normal @ point))
        cube = None
    operands = {solid.original_id(): 0}
    if cube is not None:
        operands[cube.original_id()] = 2
    return from_manifold(result, like=mesh, operands=operands)


# ---------------------------------------------------------------------- conversions
def to_manifold(mesh: Mesh, *, repair: bool = False, name: str = "mesh") -> Manifold:
    """A ``manifold3d.Manifold`` of a solid mesh (float64 positions, float vertex attributes as
    properties), with an original id of its own; raises :class:`NotSolidError` for a surface
    that bounds no solid."""
    manifold3d = _manifold3d()
    if not mesh.is_triangle_mesh:
        mesh = mesh.triangulate()
    names = _carried(mesh)
    columns = [mesh.vertices] + [np.asarray(mesh.vertex_attributes[n], np.float64).reshape(mesh.n_vertices, -1)
                                    for n in names]
    properties = np.ascontiguousarray(np.concatenate(columns, axis=1)) if names else mesh.vertices
    triangles = np.ascontiguousarray(mesh.triangles, dtype=np.uint64)
    try:  # manifold3d checks that the triangles form a closed oriented 2-manifold, fast
        solid = manifold3d.Manifold(manifold3d.Mesh64(vert_properties=properties, tri_verts=triangles))
        if solid.status() != manifold3d.Error.NoError:
            raise ValueError(str(solid.status()))
    except Exception:  # say what is wrong (or repair) from our own analysis
        mesh = _solid(mesh, repair=repair, name=name)
        return to_manifold(mesh, repair=False, name=name)
    if solid.volume() < 0:  # a closed surface facing inwards
        solid = manifold3d.Manifold(manifold3d.Mesh64(vert_properties=properties,
                                                      tri_verts=np.ascontiguousarray(triangles[:, ::-1])))
    return solid.as_original()


def from_manifold(solid: Manifold, *, like: Mesh | None = None, operands: dict[int, int] | None = None) -> Mesh:
    """A welded :class:`Mesh` of a ``manifold3d.Manifold``: positions merged by manifold3d's merge
    vectors (it splits vertices whose properties differ), the carried vertex attributes of
    ``like`` restored, and the face attribute ``operand``: ``operands[original id]`` of the
    input each face came from (−1 for others)."""
    data = solid.to_mesh64()
    properties = np.asarray(data.vert_properties, np.float64)
    triangles = np.asarray(data.tri_verts, np.int64)
    if len(triangles) == 0:
        return Mesh(np.zeros((0, 3)), np.zeros((0, 3), np.int32))
    source, destination = np.asarray(data.merge_from_vert, np.int64), np.asarray(data.merge_to_vert, np.int64)
    if len(source):
        target = np.arange(len(properties))
        target[source] = destination
        keep = np.ones(len(properties), bool)
        keep[source] = False
        renumber = np.cumsum(keep) - 1
        triangles = renumber[target[triangles]]
        properties = properties[keep]
    triangles = triangles.astype(np.int32)
    vertex_attributes: dict[str, NDArray[np.float64]] = {}
    column = 3
    for n in _carried(like) if like is not None else ():
        assert like is not None  # the loop runs over like's attributes only
        width = int(np.prod(like.vertex_attributes[n].shape[1:], dtype=np.int64))
        values = properties[:, column:column + width]
        vertex_attributes[n] = values.reshape((len(values),) + like.vertex_attributes[n].shape[1:])
        column += width
    operand = _face_operands(data, len(triangles), operands or {})
    return Mesh(np.ascontiguousarray(properties[:, :3]), triangles, vertex_attributes=vertex_attributes or None,
                face_attributes={"operand": operand})


def _face_operands(data: Mesh64, n_faces: int, operands: dict[int, int]) -> NDArray[np.int32]:
    operand = np.full(n_faces, -1, np.int32)
    starts = np.asarray(data.run_index, np.int64) // 3
    originals = np.asarray(data.run_original_id, np.int64)
    for start, stop, original in zip(starts[:-1], starts[1:], originals):
        operand[start:stop] = operands.get(int(original), -1)
    return operand


def _carried(mesh: Mesh) -> list[str]:
    return [n for n, values in mesh.vertex_attributes.items()
            if np.issubdtype(np.asarray(values).dtype, np.floating)]


def _solid(mesh: Mesh, *, repair: bool, name: str) -> Mesh:
    from .analysis import analyze

    topology = analyze(mesh)
    if not (topology.closed and topology.manifold and topology.oriented) or topology.degenerate_faces:
        if repair:
            from .volume import repair_volumetric

            mesh, _ = repair_volumetric(mesh, measure=False)
            return mesh
        problems = []
        if topology.boundary_edges:
            problems.append(f"{topology.boundary_edges} boundary edges in {topology.boundary_loops} holes")
        if topology.nonmanifold_edges:
            problems.append(f"{topology.nonmanifold_edges} non-manifold edges")
        if topology.nonmanifold_vertices:
            problems.append(f"{topology.nonmanifold_vertices} non-manifold vertices")
        if topology.inconsistent_edges:
            problems.append(f"{topology.inconsistent_edges} inconsistently oriented edges")
        if topology.degenerate_faces:
            problems.append(f"{topology.degenerate_faces} degenerate faces")
        raise NotSolidError(f"{name} is not a closed manifold solid ({', '.join(problems)}); run "
                            f"`meshforge repair IN -o OUT --volumetric --voxel-size S` on it first, or pass "
                            f"repair=True (the CLI's --repair)")
    raise NotSolidError(f"{name}: manifold3d refuses the mesh although it is a closed oriented manifold "
                        f"(degenerate or coincident geometry?); run `meshforge repair IN -o OUT --volumetric` on it")


def _manifold3d() -> ModuleType:
    try:
        import manifold3d
    except ImportError:
        raise MissingDependencyError("booleans need manifold3d: pip install 'meshforge[booleans]' "
                                     "(or pip install manifold3d)") from None
    return cast(ModuleType, manifold3d)  # a package without type information
