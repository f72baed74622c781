"""Editable half-edge connectivity: collapse, split, flip and their guards, in numba kernels.

The one editing core of meshforge (decimation, remeshing, hole filling and progressive meshes
all use it).  Two levels:

- Python: :class:`EditableMesh` — ``EditableMesh.from_mesh(mesh, extra_vertices=…,
  extra_faces=…)``, methods ``collapse``, ``split_edge``, ``split_face``, ``flip``,
  ``insert_vertex``, ``insert_edge``, ``remove_edge``, ``remove_vertex``, ``insert_diagonal``, the guards, ``reserve``,
  ``collect_garbage``, ``compact`` (→ a clean :class:`~meshforge.Mesh` and index maps) and
  ``check_invariants``; :class:`MeshCut` (a mesh cut into editable parts along a face
  labelling) and :func:`glue` (editable parts glued back into one).
- Kernels: ``em.state`` (an :class:`EditState` of flat arrays) goes into your own ``@kernel``
  functions, which call the operators, guards and queries below directly — no Python per
  operation.  Operators return an element id (≥ 0) or a negative status code (``DELETED``,
  ``NO_CAPACITY``, ``NOT_TRIANGLE``, ``BOUNDARY``, ``REFUSED``).

The layout and every precondition are in ``docs/editing.md``.
"""

from ._compact import INVARIANT_MESSAGES, check_state, collect_garbage, export_faces
from ._cut import Glued, MeshCut, glue, glued_halfedges, part_halfedges, vertex_fans
from ._editable import EditableMesh, EditError, InvariantError, precompile_tour
from ._guards import (
    DEGENERATE_AREA,
    collapse_flips_normals,
    collapse_flips_triangle_normals,
    collapse_quality,
    face_quality,
    hole_start,
    is_collapse_ok,
    is_flip_ok,
    is_remove_vertex_ok,
    triangle_aspect_ratio,
    triangle_min_angle,
    vertex_quality,
)
from ._operators import (
    collapse,
    edge_parameter,
    flip,
    insert_diagonal,
    insert_edge,
    insert_vertex,
    is_remove_edge_ok,
    remove_edge,
    remove_vertex,
    split_edge,
    split_face,
)
from ._state import (
    BOUNDARY,
    DELETED,
    EDGE_SLOTS,
    FACE_SLOTS,
    LIVE_EDGES,
    LIVE_FACES,
    LIVE_VERTICES,
    NO_CAPACITY,
    NOT_TRIANGLE,
    OK,
    REFUSED,
    STAMP,
    STATUS_NAMES,
    VERTEX_SLOTS,
    EditState,
    adjust_outgoing_halfedge,
    face_degree,
    find_halfedge,
    has_room,
    he_edge,
    he_from,
    he_twin,
    interpolate_vertex_data,
    is_boundary_edge,
    is_boundary_halfedge,
    is_boundary_vertex,
    is_live_halfedge,
    is_triangle,
    rotate_ccw,
    rotate_cw,
    valence,
)

__all__ = [
    "EditableMesh", "EditState", "EditError", "InvariantError", "precompile_tour",
    # operators
    "collapse", "split_edge", "split_face", "flip", "insert_vertex", "insert_edge", "remove_edge",
    "remove_vertex", "insert_diagonal",
    # carried vertex data
    "edge_parameter", "interpolate_vertex_data",
    # guards
    "is_collapse_ok", "is_flip_ok", "is_remove_edge_ok", "is_remove_vertex_ok", "collapse_flips_normals",
    "collapse_flips_triangle_normals",
    "collapse_quality",
    "vertex_quality", "face_quality", "triangle_min_angle", "triangle_aspect_ratio", "DEGENERATE_AREA",
    # queries
    "he_twin", "he_edge", "he_from", "rotate_ccw", "rotate_cw", "valence", "face_degree", "is_triangle",
    "find_halfedge", "is_boundary_vertex", "is_boundary_edge", "is_boundary_halfedge", "is_live_halfedge",
    "adjust_outgoing_halfedge", "has_room", "hole_start",
    # cutting into parts and gluing back
    "MeshCut", "Glued", "glue", "vertex_fans", "part_halfedges", "glued_halfedges",
    # garbage collection, export, checks
    "collect_garbage", "export_faces", "check_state", "INVARIANT_MESSAGES",
    # counts slots and status codes
    "VERTEX_SLOTS", "EDGE_SLOTS", "FACE_SLOTS", "LIVE_VERTICES", "LIVE_EDGES", "LIVE_FACES", "STAMP",
    "OK", "DELETED", "NO_CAPACITY", "NOT_TRIANGLE", "BOUNDARY", "REFUSED", "STATUS_NAMES",
]
