"""The repair pipeline: clean, cut into a manifold, orient."""

from __future__ import annotations

from dataclasses import dataclass

from ..mesh import Mesh
from ..orientation import OrientationReport
from ..orientation import orient as _orient
from ._clean import CleanReport, clean
from ._split import SplitReport, split_nonmanifold

__all__ = ["RepairReport", "repair"]


@dataclass(frozen=True)
class RepairReport:
    """What :func:`repair` did: the report of each step (``None`` for a step not run)."""

    vertices: int
    faces: int
    clean: CleanReport
    split: SplitReport | None
    orientation: OrientationReport | None

    def to_dict(self) -> dict[str, object]:
        return {"vertices": self.vertices, "faces": self.faces, "clean": self.clean.to_dict(),
                "split": None if self.split is None else self.split.to_dict(),
                "orientation": None if self.orientation is None
                else {k: int(v) for k, v in self.orientation.to_dict().items()}}  # numpy ints → JSON


def repair(mesh: Mesh, *, merge_distance: float = 0.0, split: bool = True, orient: bool = True,
           outward: bool = True) -> tuple[Mesh, RepairReport]:
    """Clean, cut into an oriented manifold and orient: the mesh a half-edge structure accepts.

    1. :func:`~meshforge.repair.clean` with its defaults and ``merge_distance``: merge duplicate
       vertices, drop degenerate and duplicate faces and unreferenced vertices;
    2. :func:`~meshforge.repair.split_nonmanifold` (``split``): cut non-manifold edges and split
       non-manifold vertices.  When ``orient`` follows, inconsistent edges are left for it
       (cutting them would tear apart a mis-wound but otherwise fine surface);
    3. :func:`meshforge.orientation.orient` (``orient``): consistent and, with ``outward``,
       outward faces.  Only a non-orientable patch (Möbius-like) keeps inconsistent edges; with
       ``split`` those are then cut too (counted in the split report).

    With ``split`` the result always builds :class:`~meshforge.halfedge.HalfEdges`.  See
    docs/repair.md.

    Returns
    -------
    (Mesh, RepairReport)
    """
    current, clean_report = clean(mesh, merge_distance=merge_distance)
    split_report = orientation_report = None
    if split:
        current, split_report = split_nonmanifold(current, cut_inconsistent=not orient)
    if orient:
        current, orientation_report = _orient(current, outward=outward)
        if split_report is not None and orientation_report.non_orientable_patches:  # split_report: set if split
            current, rest = split_nonmanifold(current, cut_inconsistent=True)
            split_report = split_report.then(rest)
    return current, RepairReport(vertices=current.n_vertices, faces=current.n_faces, clean=clean_report,
                                 split=split_report, orientation=orientation_report)
