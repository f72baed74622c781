"""Repair a mesh file: merge duplicate vertices, drop degenerate and duplicate faces and unused
vertices, cut non-manifold edges and split non-manifold vertices, and orient the faces.

The result is an oriented 2-manifold (with boundary) that every meshforge command accepts;
nothing is moved, and only degenerate and duplicate faces are dropped.  Cut edges become
boundary edges lying on each other, split vertices become copies at the same position.
With --fill-holes, holes are then closed by Liepa's triangulate-refine-fair (the outer borders
of open surfaces stay open); with --self-intersections, crossing faces are counted or cut out
and their holes filled.  See docs/repair.md and docs/holes.md.

Examples:
  meshforge repair scan.stl -o scan_fixed.ply
  meshforge repair cad.obj -o cad_fixed.obj --merge-distance 1e-6 --json
  meshforge repair bunny.obj -o bunny_closed.ply --fill-holes
  meshforge repair scan.ply -o scan_fixed.ply --fill-holes 100 --self-intersections remove
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from ._common import add_ascii_flag, add_input, add_json_flag, add_output, print_json

NAME = "repair"
HELP = "clean, cut non-manifold edges/vertices and orient: a manifold mesh"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    parser.add_argument("--merge-distance", type=float, default=0.0, metavar="D",
                        help="merge vertices within distance D, in mesh units (default 0: only exactly equal "
                             "positions; `meshforge info` shows the edge lengths to choose from)")
    parser.add_argument("--no-split", action="store_true",
                        help="do not cut non-manifold edges or split non-manifold vertices (the result may "
                             "then stay non-manifold)")
    parser.add_argument("--no-orient", action="store_true",
                        help="do not re-orient faces; inconsistently oriented edges are cut instead")
    parser.add_argument("--consistent-only", action="store_true",
                        help="only make neighbouring faces agree; do not choose the outward side (each part "
                             "keeps the side of its first face: for assemblies of touching or nested solids, "
                             "which the outward vote can misjudge)")
    parser.add_argument("--fill-holes", nargs="?", type=int, const=0, default=None, metavar="MAX_EDGES",
                        help="then fill holes (Liepa 2003: minimum-weight triangulation, refinement, C1 fairing); "
                             "with MAX_EDGES only holes of at most that many boundary edges.  Borders of open "
                             "surfaces stay open (`meshforge holes` lists which loops are borders)")
    parser.add_argument("--self-intersections", choices=("report", "remove"), default=None,
                        help="then count the pairs of faces that cross each other (report), or cut them out with "
                             "a ring of faces around and fill the holes left (remove; up to 3 rounds)")
    # ---- volumetric repair (meshforge.volume; owned with the volume package) ----
    volumetric = parser.add_argument_group(
        "volumetric repair", "rebuild the mesh as the surface of its voxelized solid (Nooruddin & Turk 2003): "
        "watertight and manifold whatever the defects; see docs/volume.md")
    volumetric.add_argument("--volumetric", action="store_true",
                            help="voxelize (winding numbers), close, marching cubes, Taubin smoothing and "
                                 "decimation back to the input's face count")
    size = volumetric.add_mutually_exclusive_group()
    size.add_argument("--voxel-size", type=float, metavar="S", help="voxel edge in mesh units (with --volumetric)")
    size.add_argument("--resolution", type=int, metavar="N",
                      help="voxels along the longest side (with --volumetric; default 128)")
    volumetric.add_argument("--close", type=float, default=1.0, metavar="R",
                            help="closing radius in voxels: fills gaps narrower than ~2R (default 1)")
    volumetric.add_argument("--open", type=float, default=0.0, metavar="R",
                            help="opening radius in voxels: removes parts thinner than ~2R (default 0)")
    volumetric.add_argument("--target-faces", type=int, metavar="N",
                            help="faces of the result (default: the input's face count)")
    # ---- end of volumetric repair ----
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..analysis import analyze
    from ..errors import ParameterError
    from ..io import load, save
    from ..repair import fill_holes, remove_self_intersections, repair, self_intersections

    if args.fill_holes is not None and args.fill_holes != 0 and args.fill_holes < 3:
        raise ParameterError(f"--fill-holes MAX_EDGES must be an integer >= 3 (a hole has at least 3 edges), or "
                             f"omitted for every hole; got {args.fill_holes}")
    mesh = load(args.input)
    # ---- volumetric repair (meshforge.volume; owned with the volume package) ----
    if args.volumetric:
        if args.fill_holes is not None or args.self_intersections is not None:
            raise ParameterError("--fill-holes and --self-intersections do not apply with --volumetric (its result "
                                 "is closed and free of self-intersections by construction)")
        from ..volume import repair_volumetric
        from ._common import progress

        with progress("volumetric repair", total=5, enabled=not args.json) as advance:
            seen: set[str] = set()

            def on_step(step: str, done: int, total: int) -> None:
                if done >= total and step not in seen:
                    seen.add(step)
                    advance(step)

            out, volumetric = repair_volumetric(mesh, voxel_size=args.voxel_size, resolution=args.resolution,
                                               close=args.close, open=args.open, target_faces=args.target_faces,
                                               progress=on_step)
        save(out, args.output, binary=not args.ascii)
        if args.json:
            print_json({"input": args.input, "output": args.output, "volumetric": volumetric.to_dict()})
        else:
            print(f"wrote {args.output}: volumetric repair at voxel size {volumetric.voxel_size:.6g} "
                  f"({'x'.join(map(str, volumetric.grid_shape))} voxels), {volumetric.faces} faces, "
                  f"{'closed' if volumetric.closed else 'NOT closed'}, {'manifold' if volumetric.manifold else 'NOT manifold'}; "
                  f"Hausdorff input->result {volumetric.hausdorff_input_to_result:.4g} "
                  f"({volumetric.hausdorff_input_to_result / volumetric.voxel_size:.2f} voxels), "
                  f"result->input {volumetric.hausdorff_result_to_input:.4g} in {volumetric.seconds:.2f} s")
        return 0
    for flag, value, default in (("--voxel-size", args.voxel_size, None), ("--resolution", args.resolution, None),
                                 ("--close", args.close, 1.0), ("--open", args.open, 0.0),
                                 ("--target-faces", args.target_faces, None)):
        if value != default:
            raise ParameterError(f"{flag} applies only with --volumetric")
    # ---- end of volumetric repair ----
    out, report = repair(mesh, merge_distance=args.merge_distance, split=not args.no_split,
                         orient=not args.no_orient, outward=not args.consistent_only)
    extra: dict[str, Any] = {}
    steps_after: list[str] = []
    if args.fill_holes is not None:
        out, filled = fill_holes(out, max_edges=args.fill_holes or None)
        extra["fill_holes"] = filled.to_dict()
        steps_after.append(f"filled {len(filled.filled)} holes (+{filled.faces_added} faces)"
                           + (f", {filled.holes_left} left open" if filled.holes_left else ""))
    if args.self_intersections == "report":
        pairs = self_intersections(out)
        extra["self_intersections"] = {"pairs": int(len(pairs)), "faces": int(len(set(pairs.ravel().tolist())))}
        steps_after.append(f"{len(pairs)} pairs of faces cross each other")
    elif args.self_intersections == "remove":
        out, removal = remove_self_intersections(out)
        extra["self_intersections"] = removal.to_dict()
        steps_after.append(f"removed {removal.pairs_before - removal.pairs_after} of {removal.pairs_before} "
                           f"self-intersecting pairs ({removal.faces_removed} faces cut, {removal.holes_filled} "
                           f"holes filled)")
    save(out, args.output, binary=not args.ascii)
    topology = analyze(out)
    warnings = []
    if Path(args.output).suffix.lower() == ".stl" and report.split is not None and report.split.added_vertices:
        warnings.append(f"STL stores no connectivity: a reader welds the {report.split.added_vertices} vertex "
                        "copies back (non-manifold again); write .ply, .obj or .off to keep the split")
    result = {"input": args.input, "output": args.output, **report.to_dict(),
              "result": {key: topology.to_dict()[key] for key in
                         ("manifold", "oriented", "closed", "components", "boundary_loops")},
              **extra, "warnings": warnings}
    if args.json:
        print_json(result)
        return 0
    c, s, o = report.clean, report.split, report.orientation
    steps = [f"merged {c.merged_vertices} vertices",
             f"removed {c.degenerate_faces} degenerate and {c.duplicate_faces} duplicate faces",
             f"removed {c.unreferenced_vertices} unreferenced vertices"]
    if s is not None:
        steps.append(f"cut {s.nonmanifold_edges} non-manifold and {s.inconsistent_edges} inconsistent edges, "
                     f"split {s.split_vertices} vertices (+{s.added_vertices} copies)")
    if o is not None:
        steps.append(f"flipped {o.flipped_faces} faces")
    print(f"wrote {args.output}: " + "; ".join(steps + steps_after))
    print(f"  {out.n_vertices} vertices, {out.n_faces} faces: "
          f"{'manifold' if topology.manifold else 'NOT manifold'}, "
          f"{'oriented' if topology.oriented else f'{topology.inconsistent_edges} inconsistent edges'}, "
          f"{'closed' if topology.closed else f'{topology.boundary_loops} boundary loops'}, "
          f"{topology.components} components")
    for warning in warnings:
        print(f"  note: {warning}")
    return 0
