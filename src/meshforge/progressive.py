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
"""

from __future__ import annotations

import numpy as np

from ._numba import kernel
from .mesh import Mesh
from .errors import ParameterError

__all__ = ["ProgressiveMesh", "precompile_tour"]

# Entry kernels (``meshforge precompile``'s tour reaches each of them).
_entry = kernel


@_entry
def _coarsen(faces, alive, points, collapses, positions, offsets, face_list, start, stop):
    for k in range(start, stop):
        v0, v1, fa, fb = collapses[k, 0], collapses[k, 1], collapses[k, 2], collapses[k, 3]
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


@_entry
def _refine(faces, alive, points, collapses, positions, offsets, face_list, start, stop):
    for k in range(start - 1, stop - 1, -1):
        v0, v1, fa, fb = collapses[k, 0], collapses[k, 1], collapses[k, 2], collapses[k, 3]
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


class ProgressiveMesh:
    """A mesh and its recorded collapses: go to any level of detail and back, save and load.

    ``level`` is the number of collapses applied (0: the input).  :meth:`mesh` returns the
    current level as a clean :class:`~meshforge.Mesh` (unused vertices dropped).
    """

    def __init__(self, vertices, faces, records: dict):
        self._vertices0 = np.array(vertices, dtype=np.float64)
        self._faces0 = np.array(faces, dtype=np.int32).reshape(-1, 3)
        self.collapses = np.ascontiguousarray(records["collapses"], dtype=np.int32)
        self.positions = np.ascontiguousarray(records["positions"], dtype=np.float64)
        self.offsets = np.ascontiguousarray(records["offsets"], dtype=np.int64)
        self.faces_changed = np.ascontiguousarray(records["faces"], dtype=np.int32)
        removed = (self.collapses[:, 2] >= 0).astype(np.int64) + (self.collapses[:, 3] >= 0)
        self._faces_at = len(self._faces0) - np.concatenate([[0], np.cumsum(removed)])
        self._points = self._vertices0.copy()
        self._faces = self._faces0.copy()
        self._alive = np.ones(len(self._faces0), np.bool_)
        self._level = 0

    # ------------------------------------------------------------------ construction
    @classmethod
    def build(cls, mesh: Mesh, **options) -> ProgressiveMesh:
        """Decimate ``mesh`` while recording (options as :func:`~meshforge.decimation.decimate`;
        default: as far as the valid collapses go), starting at the full level."""
        from .decimation import decimate

        if "target_faces" not in options and "ratio" not in options and "max_error" not in options:
            options["target_faces"] = 0
        _, result = decimate(mesh, record=True, **options)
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
        if level > self._level:
            _coarsen(*args, self._level, level)
        elif level < self._level:
            _refine(*args, self._level, level)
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
        tris = self._faces[self._alive]
        used = np.unique(tris)
        remap = np.full(len(self._points), -1, np.int64)
        remap[used] = np.arange(len(used))
        return Mesh(self._points[used], remap[tris])

    def lods(self, face_counts) -> list[Mesh]:
        """A chain of levels of detail, one mesh per requested face count."""
        return [self.mesh(faces=int(n)) for n in face_counts]

    # ------------------------------------------------------------------ files
    def save(self, path) -> None:
        """Write the input and the records to an ``.npz`` file (any extension; ``.pm`` by convention)."""
        with open(path, "wb") as handle:
            np.savez_compressed(handle, vertices=self._vertices0, faces=self._faces0, collapses=self.collapses,
                                positions=self.positions, offsets=self.offsets, faces_changed=self.faces_changed)

    @classmethod
    def load(cls, path) -> ProgressiveMesh:
        with np.load(path) as data:
            return cls(data["vertices"], data["faces"], {
                "collapses": data["collapses"], "positions": data["positions"], "offsets": data["offsets"],
                "faces": data["faces_changed"]})

    def __repr__(self) -> str:
        return (f"<ProgressiveMesh {self.max_faces} -> {self.min_faces} faces, {self.n_levels} levels, "
                f"at level {self.level} ({self.faces_at(self.level)} faces)>")


def precompile_tour() -> None:
    """Build, coarsen and refine a tiny progressive mesh (for ``meshforge precompile``)."""
    from .shapes import icosphere

    pm = ProgressiveMesh.build(icosphere(1))
    pm.mesh(level=pm.n_levels)
    pm.mesh(level=0)
