"""Remesh a surface toward equilateral triangles: isotropic (Botsch & Kobbelt 2004) or curvature-adaptive
(Dunyach et al. 2013).

The target edge length is the mean input edge length unless --edge-length L (mesh units),
--relative R (R times the mean input edge length) or --diagonal-fraction F (F times the
bounding-box diagonal) says otherwise.  Sharp edges (dihedral angle above --feature-angle,
default 45) and the boundary are kept as feature lines; their corners never move.  Non-manifold
input is cut into a manifold first.  Formulas and defaults are in docs/remeshing.md.

Examples:
  meshforge remesh scan.ply -o scan_iso.ply
  meshforge remesh part.off -o part_iso.off --relative 0.5 --feature-angle 30 --json
  meshforge remesh scan.ply -o scan_fine.ply --diagonal-fraction 0.005 --iterations 5 --keep-boundary
  meshforge remesh bunny.obj -o bunny_adaptive.obj --adaptive --max-error 0.001
"""

from __future__ import annotations

import argparse
import time

from ..errors import ParameterError
from ._common import add_ascii_flag, add_input, add_json_flag, add_output, print_json, progress

NAME = "remesh"
HELP = "remesh toward equilateral triangles (isotropic or curvature-adaptive), keeping sharp features"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    length = parser.add_mutually_exclusive_group()
    length.add_argument("--edge-length", type=float, metavar="L", help="target edge length in mesh units")
    length.add_argument("--relative", type=float, metavar="R",
                        help="target edge length as R times the mean input edge length (default 1)")
    length.add_argument("--diagonal-fraction", type=float, metavar="F",
                        help="target edge length as F times the bounding-box diagonal (e.g. 0.01)")
    parser.add_argument("--adaptive", action="store_true",
                        help="curvature-adaptive sizing (Dunyach et al. 2013) instead of one target length")
    parser.add_argument("--max-error", type=float, metavar="E",
                        help="--adaptive: approximation error ε in mesh units (default 0.001 of the bounding-box "
                             "diagonal)")
    parser.add_argument("--min-length", type=float, metavar="L",
                        help="--adaptive: shortest target edge length (default 0.2 x the mean input edge length)")
    parser.add_argument("--max-length", type=float, metavar="L",
                        help="--adaptive: longest target edge length (default 5 x the mean input edge length)")
    parser.add_argument("--iterations", type=int, default=10, metavar="N",
                        help="iterations of split, collapse, flip, relax, project (default 10)")
    parser.add_argument("--feature-angle", type=float, default=45.0, metavar="DEG",
                        help="edges whose dihedral angle exceeds DEG degrees are kept as features (default 45)")
    parser.add_argument("--no-features", action="store_true",
                        help="detect no sharp edges (the boundary is still kept as a feature line)")
    parser.add_argument("--keep-boundary", action="store_true",
                        help="keep the boundary exactly: its vertices never move, its edges are neither split nor "
                             "collapsed (by default boundary vertices slide along the boundary)")
    parser.add_argument("--no-projection", action="store_true", help="do not project onto the input surface")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..io import load, save
    from ..remeshing import adaptive, isotropic

    if not args.adaptive:
        for flag, value in (("--max-error", args.max_error), ("--min-length", args.min_length),
                            ("--max-length", args.max_length)):
            if value is not None:
                raise ParameterError(f"{flag} applies only with --adaptive")
    elif any(v is not None for v in (args.edge_length, args.relative, args.diagonal_fraction)):
        raise ParameterError("--adaptive takes --min-length, --max-length and --max-error, not --edge-length, "
                             "--relative or --diagonal-fraction")
    if args.max_error is not None and not (0 < args.max_error < float("inf")):
        raise ParameterError(f"--max-error must be a positive length in mesh units, got {args.max_error}")
    if args.iterations < 0:
        raise ParameterError(f"--iterations must be >= 0, got {args.iterations}")
    mesh = load(args.input)
    common = dict(iterations=args.iterations, feature_angle=args.feature_angle, features=not args.no_features,
                  keep_boundary=args.keep_boundary, projection=not args.no_projection)
    start = time.perf_counter()
    label = "adaptive" if args.adaptive else "isotropic"
    with progress(f"remeshing ({label})", total=args.iterations, enabled=not args.json) as advance:
        common["callback"] = lambda i: advance(f"iteration {i}")
        if args.adaptive:
            out, result = adaptive(mesh, min_length=args.min_length, max_length=args.max_length,
                                   approximation_error=args.max_error, **common)
        else:
            out, result = isotropic(mesh, edge_length=args.edge_length, relative_length=args.relative,
                                    diagonal_fraction=args.diagonal_fraction, **common)
    seconds = time.perf_counter() - start
    save(out, args.output, binary=not args.ascii)
    summary = {"input": args.input, "output": args.output, **result.to_dict(), "seconds": round(seconds, 6)}
    if args.json:
        from ..geometry.quality import mesh_quality

        quality = mesh_quality(out, target_edge_length=result.target_edge_length)
        summary["quality"] = {k: getattr(quality, k) for k in (
            "q_mean", "angle_min", "share_min_angle_below_30", "regular_vertex_share", "share_edges_in_band")}
        print_json(summary)
    else:
        print(f"wrote {args.output}: {result.faces_before} -> {result.faces_after} faces ({label}, target edge "
              f"length {result.target_edge_length:.6g}, {result.iterations} iterations: {result.splits} splits, "
              f"{result.collapses} collapses, {result.flips} flips) in {seconds:.3f} s")
    return 0
