"""Decimate a triangle mesh by greedy edge collapse: quadric error (default), edge length, Melax, 1-ring.

Give one stopping rule or two: --target-faces N or --ratio R (fraction of the faces to keep),
and/or --max-error E (length units).  The output is manifold when the input is; no face turns
by more than --max-normal-angle degrees (default 90: no flips).  Formulas and defaults are in
docs/decimation.md.  Non-manifold input is decimated around its defects, which stay exactly
where they were (--nonmanifold refuse: stop with an error instead; `meshforge repair` cuts
them for good).  Large meshes are decimated in parts in parallel, then globally (--parts).

Examples:
  meshforge decimate scan.ply -o scan_10.ply --ratio 0.1
  meshforge decimate part.obj -o part_2k.obj --target-faces 2000 --keep-boundary --json
  meshforge decimate bunny.obj -o bunny_melax.obj --ratio 0.2 --cost melax
  meshforge decimate scan.ply -o scan_1k.ply --target-faces 1000 --progressive scan.pm
  meshforge decimate scan.ply -o scan_10.ply --ratio 0.1 --operator vertex-removal
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from ..decimation import LEAF_SHARE, PART_FACES, PARTS_MIN_FACES
from ._common import Advance, Operation, Report, add_json_flag, run_step
from ..errors import ParameterError

if TYPE_CHECKING:
    from ..decimation import DecimationSettings
    from ..mesh import Mesh

NAME = "decimate"
HELP = "simplify a triangle mesh by edge collapse (qem, length, melax, ring)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..decimation import COST_NAMES, DEFAULT_MAX_NORMAL_ANGLE

    parser.add_argument("input", metavar="IN", help="mesh file to read (.obj .off .ply .stl)")
    parser.add_argument("-o", "--output", metavar="OUT", required=True,
                        help="mesh file to write; its extension picks the format (.obj .off .ply .stl)")
    target = parser.add_mutually_exclusive_group()
    target.add_argument("--target-faces", type=int, metavar="N", help="stop at N faces or fewer")
    target.add_argument("--ratio", type=float, metavar="R", help="keep this fraction of the faces (0 < R <= 1)")
    parser.add_argument("--target-vertices", type=int, metavar="N", help="stop at N vertices or fewer")
    parser.add_argument("--max-error", type=float, metavar="E", help="stop before a collapse with a larger error")
    parser.add_argument("--cost", choices=COST_NAMES, default="qem",
                        help="collapse cost: qem (Garland & Heckbert 1997, default), length (edge length, midpoint), "
                             "melax (Melax 1998), ring (1-ring distance, centroid)")
    parser.add_argument("--operator", choices=("edge-collapse", "vertex-removal"), default="edge-collapse",
                        help="edge-collapse (default; every option applies) or vertex-removal (Schroeder et al. "
                             "1992: distance-to-plane error; --target-faces/--ratio/--max-error, --keep-boundary, "
                             "--feature-angle, --max-normal-angle only)")
    parser.add_argument("--keep-boundary", action="store_true", help="never move or remove boundary vertices")
    parser.add_argument("--max-normal-angle", type=float, default=DEFAULT_MAX_NORMAL_ANGLE, metavar="DEG",
                        help=f"largest turn of a face normal in one collapse (default {DEFAULT_MAX_NORMAL_ANGLE:g})")
    parser.add_argument("--min-angle", type=float, metavar="DEG",
                        help="refuse collapses leaving a triangle angle below DEG degrees (0..60)")
    parser.add_argument("--max-aspect", type=float, metavar="A",
                        help="refuse collapses leaving a triangle aspect ratio above A (>= 1; 1 is equilateral)")
    parser.add_argument("--max-valence", type=int, metavar="K",
                        help="refuse collapses giving the kept vertex more than K neighbours (>= 3)")
    parser.add_argument("--feature-angle", type=float, metavar="DEG",
                        help="lock edges whose dihedral angle exceeds DEG degrees")
    parser.add_argument("--features", choices=("lock", "slide"), default="lock",
                        help="with --feature-angle: lock sharp edges (default) or collapse them only along themselves")
    parser.add_argument("--area-weighted", action="store_true", help="QEM: weight planes by triangle area")
    parser.add_argument("--quadric-attributes", nargs="+", metavar="NAME",
                        help="QEM: float vertex attributes (e.g. color) that join the position in the quadric "
                             "(Garland & Heckbert 1998); at most 9 columns in all")
    parser.add_argument("--attribute-weight", type=float, default=1.0, metavar="W",
                        help="weight of those attributes against the position (default 1)")
    parser.add_argument("--corner-attributes", nargs="*", metavar="NAME",
                        help="carry these corner attributes (none given: all numeric ones, e.g. OBJ texture "
                             "coordinates) and collapse their seams only along themselves; by default they are dropped")
    parser.add_argument("--progressive", metavar="OUT.pm",
                        help="also write a progressive mesh (every collapse recorded; see meshforge.progressive)")
    parser.add_argument("--parts", type=int, metavar="N",
                        help="QEM: decimate in N cache-sized leaf parts (in parallel), glued level by level up "
                             "to the whole mesh; default: "
                             f"about one part per {PART_FACES} faces (at most one per {LEAF_SHARE} target faces) for "
                             f"meshes of {PARTS_MIN_FACES} faces or more, "
                             "1 (one piece) below")
    parser.add_argument("--threads", type=int, metavar="N", help="threads for the parts (default: one per CPU)")
    parser.add_argument("--nonmanifold", choices=("keep", "refuse"), default="keep",
                        help="non-manifold or inconsistently oriented input: keep = decimate around the defects "
                             "and leave them as they are (default); refuse = stop with an error")
    parser.add_argument("--ascii", action="store_true",
                        help="write text PLY or STL instead of binary (OBJ and OFF are always text)")
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    operation = prepare(args)  # every option checked before the mesh is read
    label = args.cost if args.operator == "edge-collapse" else "vertex removal"

    def summary(mesh: Mesh, out: Mesh, record: Report) -> str:
        why = "" if record["reached"] else f" (target not reached: {record['stop_reason']})"
        return (f"{record['faces_before']} -> {record['faces_after']} faces, {record['collapses']} "
                f"{'collapses' if args.operator == 'edge-collapse' else 'vertices removed'} ({label}) in "
                f"{record['seconds']:.3f} s{why}")

    # decimate() reports about every 1/200 of the collapses (~ 1/100 of the faces to remove).
    return run_step(args, operation, description=f"decimating ({label})", total=100, summary=summary)


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (decimated mesh, record)``, checked here
    (before any mesh is read); the command and pipeline steps (:mod:`meshforge.pipeline`) both run it."""
    from ..decimation import decimate, vertex_decimation

    if args.target_faces is None and args.ratio is None and args.max_error is None and args.target_vertices is None:
        raise ParameterError("give --target-faces, --ratio, --target-vertices or --max-error")
    if args.operator == "vertex-removal" and (args.target_vertices is not None or args.progressive is not None):
        raise ParameterError("--operator vertex-removal takes no --target-vertices or --progressive")
    settings = _settings(args) if args.operator == "edge-collapse" else None

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        report = None if advance is None else (lambda faces_now: advance(f"{faces_now} faces"))
        start = time.perf_counter()
        if args.operator == "vertex-removal":
            result_mesh, result = vertex_decimation(
                mesh, target_faces=args.target_faces, ratio=args.ratio, max_error=args.max_error,
                keep_boundary=args.keep_boundary, feature_angle=args.feature_angle,
                max_normal_angle=args.max_normal_angle, progress=report)
        else:
            result_mesh, result = decimate(
                mesh, target_faces=args.target_faces, ratio=args.ratio, target_vertices=args.target_vertices,
                max_error=args.max_error, cost=args.cost, keep_boundary=args.keep_boundary,
                feature_angle=args.feature_angle, settings=settings, progress=report)
        record = {**result.to_dict(), "seconds": round(time.perf_counter() - start, 6)}
        if args.progressive is not None:
            from ..progressive import ProgressiveMesh

            assert result.records is not None  # settings.record is set when --progressive is given
            ProgressiveMesh(mesh.vertices, mesh.triangles, result.records).save(args.progressive)
            record["progressive"] = args.progressive
        return result_mesh, record

    return operation


def faces(args: argparse.Namespace, before: str) -> str:
    """Pipeline order check: the kind of faces after this step (``before`` is "triangles",
    "polygons" or "unknown"); decimation takes triangles only."""
    if before == "polygons":
        raise ParameterError("decimate takes a triangle mesh; triangulate first (convert with triangulate = true)")
    return "triangles"


def _settings(args: argparse.Namespace) -> DecimationSettings:
    """The command's options as a :class:`~meshforge.decimation.DecimationSettings` (checked there)."""
    from ..decimation import DecimationSettings

    return DecimationSettings(
        max_normal_angle=args.max_normal_angle, min_angle=args.min_angle, max_aspect=args.max_aspect,
        max_valence=args.max_valence, features=args.features, quadric_attributes=args.quadric_attributes,
        attribute_weight=args.attribute_weight, corner_attributes=_corner_choice(args.corner_attributes),
        area_weighted=args.area_weighted, record=args.progressive is not None, parts=args.parts,
        threads=args.threads, nonmanifold=args.nonmanifold)


def _corner_choice(names: list[str] | None) -> bool | tuple[str, ...] | None:
    """--corner-attributes: absent → None (dropped), given bare → True (all), else the names."""
    if names is None:
        return None
    return True if len(names) == 0 else tuple(names)
