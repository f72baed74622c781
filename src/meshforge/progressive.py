"""Progressive meshes (Hoppe 1996): a decimation recorded as collapses, replayed in either direction.

>>> import meshforge as mf
>>> from meshforge.progressive import ProgressiveMesh
>>> pm = ProgressiveMesh.build(mf.shapes.icosphere(4))        # decimates as far as it can, recording
>>> coarse = pm.mesh(faces=500)                               # any level of detail, quickly
>>> pm.mesh(faces=pm.max_faces).n_faces == 5120               # refining all the way gives the input back
True

The records are those of :func:`meshforge.decimation.decimate` with ``record=True``.
Collapse k removes vertex v0 into v1, deletes the one or two triangles beside the edge,
renames corner v0 → v1 in the other faces around v0, and moves v1.  Its inverse, the vertex
split, restores all of that exactly, so the full level reproduces the input's positions and
faces.  Going between levels replays records in numba kernels over a face array of the
input's size (no half-edges), in O(changed faces).

Any input: ``decimate`` works on a manifold copy of a non-manifold input, cut at its defects
(:func:`meshforge.repair.split_nonmanifold`: the copies of a vertex come after the input's
vertices, and are locked), and the records use that copy's numbering.  They then carry the cut
(``"vertex_origin"``: the input vertex of each vertex of the copy; ``"cut_faces"``: the faces on
the copy's vertices), the levels are replayed on the copy, and every level is welded back
through ``vertex_origin``: the input's non-manifold spots come back as they were, and level 0
is the input.  Every id in the records is checked against the arrays it indexes before a
kernel runs (:class:`~meshforge.errors.ParameterError` otherwise), and the replay kernels
check again and return the first bad record rather than write past an array's end.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._numba import kernel
from .errors import ParameterError
from .mesh import Mesh

__all__ = ["ProgressiveMesh", "precompile_tour"]

# Entry kernels (``meshforge precompile``'s tour reaches each of them).
_entry = kernel


@_entry
def _coarsen(faces: NDArray[np.int32], alive: NDArray[np.bool_], points: NDArray[np.float64],
             collapses: NDArray[np.int32], positions: NDArray[np.float64], offsets: NDArray[np.int64],
             face_list: NDArray[np.int32], start: int, stop: int) -> int:
    """Apply records start .. stop − 1; returns −1, or the first record naming an id out of range (nothing of it applied)."""
    n_v, n_f = len(points), len(faces)
    for k in range(start, stop):
        v0, v1, fa, fb = collapses[k, 0], collapses[k, 1], collapses[k, 2], collapses[k, 3]
        if not _record_in_range(v0, v1, fa, fb, offsets[k], offsets[k + 1], face_list, n_v, n_f):
            return k
        if fa >= 0:
            alive[fa] = False
        if fb >= 0:
            alive[fb] = False
        for i in range(offsets[k], offsets[k + 1]):
            f = face_list[i]
            for c in range(3):
                if faces[f, c] == v0:
                    faces[f, c] = v1
        for j in range(3):
            points[v1, j] = positions[k, 6 + j]
    return -1


@_entry
def _refine(faces: NDArray[np.int32], alive: NDArray[np.bool_], points: NDArray[np.float64],
            collapses: NDArray[np.int32], positions: NDArray[np.float64], offsets: NDArray[np.int64],
            face_list: NDArray[np.int32], start: int, stop: int) -> int:
    """Undo records start − 1 down to stop; returns −1, or the first record naming an id out of range."""
    n_v, n_f = len(points), len(faces)
    for k in range(start - 1, stop - 1, -1):
        v0, v1, fa, fb = collapses[k, 0], collapses[k, 1], collapses[k, 2], collapses[k, 3]
        if not _record_in_range(v0, v1, fa, fb, offsets[k], offsets[k + 1], face_list, n_v, n_f):
            return k
        if fa >= 0:
            alive[fa] = True
        if fb >= 0:
            alive[fb] = True
        for i in range(offsets[k], offsets[k + 1]):
            f = face_list[i]
            for c in range(3):
                if faces[f, c] == v1:
                    faces[f, c] = v0
        for j in range(3):
            points[v0, j] = positions[k, j]
            points[v1, j] = positions[k, 3 + j]
    return -1


@kernel(inner=True, refcount=False)
def _record_in_range(v0: int, v1: int, fa: int, fb: int, first: int, last: int, face_list: NDArray[np.int32],
                     n_vertices: int, n_faces: int) -> bool:
    if not (0 <= v0 < n_vertices and 0 <= v1 < n_vertices and -1 <= fa < n_faces and -1 <= fb < n_faces):
        return False
    if not 0 <= first <= last <= len(face_list):
        return False
    for i in range(first, last):
        if not 0 <= face_list[i] < n_faces:
            return False
    return True


class ProgressiveMesh:
    """A mesh and its recorded collapses: go to any level of detail and back, save and load.

    ``vertices`` and ``faces`` are the input's (the mesh ``decimate`` was given) and ``records``
    its ``result.records``.  ``level`` is the number of collapses applied (0: the input).
    :meth:`mesh` returns the current level as a :class:`~meshforge.Mesh`: the vertices no
    collapse removed yet, in the input's order (cut copies welded back), and the faces left —
    level 0 is the input, and every level has the vertices and faces ``decimate`` gives at that
    face count.

    Raises
    ------
    ParameterError
        When the records do not fit the mesh: an id past the end of the array it indexes, or a
        cut whose faces are not the input's.
    """

    def __init__(self, vertices: ArrayLike, faces: ArrayLike, records: Mapping[str, ArrayLike]) -> None:
        vertices = np.array(vertices, dtype=np.float64).reshape(-1, 3)
        faces = np.array(faces, dtype=np.int32).reshape(-1, 3)
        self._input_vertices, self._input_faces = vertices, faces
        origin = records.get("vertex_origin")
        self._origin: NDArray[np.int32] | None
        if origin is None:
            self._origin = None
            work_faces = faces
        else:
            self._origin = np.ascontiguousarray(origin, dtype=np.int32)
            work_faces = np.ascontiguousarray(records["cut_faces"], dtype=np.int32).reshape(-1, 3)
            _check_cut(self._origin, work_faces, vertices, faces)
        self._vertices0 = vertices if self._origin is None else vertices[self._origin]
        self._faces0 = work_faces
        self.collapses: NDArray[np.int32] = np.ascontiguousarray(records["collapses"], dtype=np.int32).reshape(-1, 4)
        self.positions: NDArray[np.float64] = np.ascontiguousarray(records["positions"],
                                                                   dtype=np.float64).reshape(-1, 9)
        self.offsets: NDArray[np.int64] = np.ascontiguousarray(records["offsets"], dtype=np.int64).reshape(-1)
        self.faces_changed: NDArray[np.int32] = np.ascontiguousarray(records["faces"], dtype=np.int32).reshape(-1)
        _check_records(self.collapses, self.positions, self.offsets, self.faces_changed, len(self._vertices0),
                       len(self._faces0))
        self._removed_at = np.full(len(self._vertices0), self.n_levels + 1, np.int64)  # level a vertex goes at
        self._removed_at[self.collapses[:, 0]] = np.arange(1, self.n_levels + 1)
        removed = (self.collapses[:, 2] >= 0).astype(np.int64) + (self.collapses[:, 3] >= 0)
        self._faces_at = len(self._faces0) - np.concatenate([[0], np.cumsum(removed)])
        self._points = self._vertices0.copy()
        self._faces = self._faces0.copy()
        self._alive = np.ones(len(self._faces0), np.bool_)
        self._level = 0

    # ------------------------------------------------------------------ construction
    @classmethod
    def build(cls, mesh: Mesh, **options: Any) -> ProgressiveMesh:
        """Decimate ``mesh`` while recording (options as :func:`~meshforge.decimation.decimate`;
        default: as far as the valid collapses go), starting at the full level."""
        from .decimation import decimate

        if "target_faces" not in options and "ratio" not in options and "max_error" not in options:
            options["target_faces"] = 0
        _, result = decimate(mesh, record=True, **options)
        assert result.records is not None  # record=True
        return cls(mesh.vertices, mesh.triangles, result.records)

    # ------------------------------------------------------------------ levels
    @property
    def n_levels(self) -> int:
        """Collapses recorded: levels 0 (input) .. n_levels (coarsest)."""
        return len(self.collapses)

    @property
    def level(self) -> int:
        return self._level

    @property
    def max_faces(self) -> int:
        return int(self._faces_at[0])

    @property
    def min_faces(self) -> int:
        return int(self._faces_at[-1])

    def faces_at(self, level: int) -> int:
        return int(self._faces_at[int(level)])

    def set_level(self, level: int) -> None:
        """Replay collapses (coarser) or vertex splits (finer) up to ``level``."""
        level = int(level)
        if not 0 <= level <= self.n_levels:
            raise ParameterError(f"level must be in 0..{self.n_levels}, got {level}")
        args = (self._faces, self._alive, self._points, self.collapses, self.positions, self.offsets,
                self.faces_changed)
        bad = -1
        if level > self._level:
            bad = _coarsen(*args, self._level, level)
        elif level < self._level:
            bad = _refine(*args, self._level, level)
        if bad >= 0:  # cannot happen after the checks of __init__: the arrays were changed since
            raise ParameterError(f"collapse record {bad} names a vertex or face out of range")
        self._level = level

    def level_for_faces(self, faces: int) -> int:
        """The finest level with at most ``faces`` faces (the coarsest level if none has so few)."""
        # _faces_at decreases with the level: first index where count <= faces.
        index = int(np.searchsorted(-self._faces_at, -int(faces), side="left"))
        return min(index, self.n_levels)

    def mesh(self, *, faces: int | None = None, level: int | None = None) -> Mesh:
        """The mesh at ``level`` or with at most ``faces`` faces (default: the current level)."""
        if faces is not None and level is not None:
            raise ParameterError("give faces or level, not both")
        if faces is not None:
            self.set_level(self.level_for_faces(faces))
        elif level is not None:
            self.set_level(level)
        # The vertices no collapse up to this level removed (all of them at level 0, unused ones
        # too, as decimate keeps them), welded back through the cut's origins.
        kept = np.flatnonzero(self._removed_at > self._level)
        ids: NDArray[np.integer[Any]] = kept if self._origin is None else self._origin[kept]
        vertices, first = np.unique(ids, return_index=True)
        remap = np.full(len(self._input_vertices), -1, np.int64)
        remap[vertices] = np.arange(len(vertices))
        tris = self._faces[self._alive]
        return Mesh(self._points[kept[first]], remap[tris if self._origin is None else self._origin[tris]])

    def lods(self, face_counts: Iterable[int]) -> list[Mesh]:
        """A chain of levels of detail, one mesh per requested face count."""
        return [self.mesh(faces=int(n)) for n in face_counts]

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the input and the records to an ``.npz`` file (any extension; ``.pm`` by convention)."""
        # (Any: numpy's stub of savez_compressed would match a typed ** mapping against its allow_pickle keyword)
        cut: dict[str, Any] = {} if self._origin is None else {"vertex_origin": self._origin,
                                                                "cut_faces": self._faces0}
        with open(path, "wb") as handle:
            np.savez_compressed(handle, vertices=self._input_vertices, faces=self._input_faces,
                                collapses=self.collapses, positions=self.positions, offsets=self.offsets,
                                faces_changed=self.faces_changed, **cut)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> ProgressiveMesh:
        """Read a file written by :meth:`save` (``ParameterError`` when its records do not fit its mesh)."""
        with np.load(path) as data:
            records = {"collapses": data["collapses"], "positions": data["positions"], "offsets": data["offsets"],
                       "faces": data["faces_changed"]}
            if "vertex_origin" in data:
                records.update(vertex_origin=data["vertex_origin"], cut_faces=data["cut_faces"])
            return cls(data["vertices"], data["faces"], records)

    def __repr__(self) -> str:
        return (f"<ProgressiveMesh {self.max_faces} -> {self.min_faces} faces, {self.n_levels} levels, "
                f"at level {self.level} ({self.faces_at(self.level)} faces)>")


def _check_cut(origin: NDArray[np.int32], work_faces: NDArray[np.int32], vertices: NDArray[np.float64],
               faces: NDArray[np.int32]) -> None:
    """The cut of ``decimate``'s records fits the input: origins in range, the cut faces on the
    copy's vertices and, welded back, the input's faces."""
    if len(origin) and not (origin.min() >= 0 and origin.max() < len(vertices)):
        raise ParameterError(f"records: vertex_origin must lie in 0..{len(vertices) - 1}")
    if work_faces.shape != faces.shape:
        raise ParameterError(f"records: the cut has {len(work_faces)} faces, the mesh {len(faces)}")
    if work_faces.size and not (work_faces.min() >= 0 and work_faces.max() < len(origin)):
        raise ParameterError(f"records: cut_faces must name vertices 0..{len(origin) - 1}")
    if not np.array_equal(origin[work_faces], faces):
        raise ParameterError("records: the cut's faces, welded back, are not the mesh's faces (records of another mesh?)")


def _check_records(collapses: NDArray[np.int32], positions: NDArray[np.float64], offsets: NDArray[np.int64],
                   faces_changed: NDArray[np.int32], n_vertices: int, n_faces: int) -> None:
    """Every id of the collapse records lies in the arrays it indexes (ParameterError otherwise)."""
    k = len(collapses)
    if positions.shape != (k, 9) or offsets.shape != (k + 1,):
        raise ParameterError(f"records: {k} collapses need (k, 9) positions and k + 1 offsets, got "
                             f"{positions.shape} and {offsets.shape}")
    if k and not (collapses[:, :2].min() >= 0 and collapses[:, :2].max() < n_vertices):
        raise ParameterError(f"records: the collapses name vertices outside 0..{n_vertices - 1} "
                             "(records of another mesh, or of a cut copy without its vertex_origin?)")
    if k and not (collapses[:, 2:].min() >= -1 and collapses[:, 2:].max() < n_faces):
        raise ParameterError(f"records: the collapses name faces outside -1..{n_faces - 1}")
    if offsets[0] != 0 or np.any(np.diff(offsets) < 0) or offsets[-1] != len(faces_changed):
        raise ParameterError("records: offsets must rise from 0 to the number of changed-face entries")
    if len(faces_changed) and not (faces_changed.min() >= 0 and faces_changed.max() < n_faces):
        raise ParameterError(f"records: changed faces outside 0..{n_faces - 1}")
    if not np.isfinite(positions).all():
        raise ParameterError("records: positions must be finite")


def precompile_tour() -> None:
    """Build, coarsen and refine a tiny progressive mesh (for ``meshforge precompile``)."""
    from .shapes import icosphere

    pm = ProgressiveMesh.build(icosphere(1))
    pm.mesh(level=pm.n_levels)
    pm.mesh(level=0)
