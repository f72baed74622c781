"""What both decimation operators (edge collapse, vertex removal) share: checks, the face target, sharp edges."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from ..errors import NotTriangleMeshError, ParameterError

if TYPE_CHECKING:
    from ..editing import EditableMesh
    from ..mesh import Mesh


def check_triangles(mesh: Mesh, what: str) -> None:
    """Raise ``NotTriangleMeshError`` (saying to triangulate) unless every face of ``mesh`` is a triangle."""
    if mesh.n_faces and not mesh.is_triangle_mesh:
        raise NotTriangleMeshError(
            f"{what} needs a triangle mesh; this one has faces of degrees "
            f"{sorted(set(mesh.face_degrees.tolist()))}; triangulate it first")


def face_target(n_faces: int, *, target_faces: int | None, ratio: float | None, max_error: float | None,
                max_normal_angle: float) -> int:
    """The face count to stop at (``round(ratio × n_faces)``, ``target_faces`` or 0), after
    checking the stop rules and the normal-angle bound; raises ``ValueError`` for bad values."""
    if max_error is not None and not float(max_error) >= 0.0:
        raise ParameterError(f"max_error must be >= 0, got {max_error}")
    if not 0.0 < float(max_normal_angle) <= 180.0:
        raise ParameterError(f"max_normal_angle must be in (0, 180] degrees, got {max_normal_angle}")
    if ratio is not None:
        ratio = float(ratio)
        if not 0.0 < ratio <= 1.0:
            raise ParameterError(f"ratio must be in (0, 1], got {ratio}")
        return round(ratio * n_faces)
    if target_faces is not None:
        target = int(target_faces)
        if target < 0:
            raise ParameterError(f"target_faces must be >= 0, got {target}")
        return target
    return 0


def sharp_edges(em: EditableMesh, mesh: Mesh, feature_angle: float) -> NDArray[np.bool_]:
    """(edge slots,) bool: the interior edges whose two faces meet at a dihedral angle above
    ``feature_angle`` degrees (``em`` an editable copy of ``mesh`` made by ``EditableMesh.from_mesh``,
    whose edge slots are the rows of ``mesh.edges``)."""
    from ..geometry.features import sharp_edges as mesh_sharp_edges

    sharp = np.zeros(em.edge_slots, bool)
    sharp[:len(mesh.edges)] = mesh_sharp_edges(mesh, feature_angle=feature_angle)
    return sharp
