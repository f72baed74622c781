"""Repair a mesh file: merge duplicate vertices, drop degenerate and duplicate faces and unused
vertices, cut non-manifold edges and split non-manifold vertices, and orient the faces.

The result is an oriented 2-manifold (with boundary) that every meshforge command accepts;
nothing is moved, and only degenerate and duplicate faces are dropped.  Cut edges become
boundary edges lying on each other, split vertices become copies at the same position.
Hole filling and self-intersections are not repaired (yet).  See docs/repair.md.

Examples:
  meshforge repair scan.stl -o scan_fixed.ply
  meshforge repair cad.obj -o cad_fixed.obj --merge-distance 1e-6 --json
"""

from __future__ import annotations

from pathlib import Path

from ._common import add_ascii_flag, add_input, add_json_flag, add_output, print_json

NAME = "repair"
HELP = "clean, cut non-manifold edges/vertices and orient: a manifold mesh"


def add_arguments(parser) -> None:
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


def run(args) -> int:
    from ..analysis import analyze
    from ..io import load, save
    from ..repair import repair

    mesh = load(args.input)
    # ---- volumetric repair (meshforge.volume; owned with the volume package) ----
    if args.volumetric:
        from ..volume import repair_volumetric
        from ._common import progress

        with progress("volumetric repair", total=5, enabled=not args.json) as advance:
            seen = set()

            def report(step, done, total):
                if done >= total and step not in seen:
                    seen.add(step)
                    advance(step)

            out, result = repair_volumetric(mesh, voxel_size=args.voxel_size, resolution=args.resolution,
                                            close=args.close, open=args.open, target_faces=args.target_faces,
                                            progress=report)
        save(out, args.output, binary=not args.ascii)
        if args.json:
            print_json({"input": args.input, "output": args.output, "volumetric": result.to_dict()})
        else:
            print(f"wrote {args.output}: volumetric repair at voxel size {result.voxel_size:.6g} "
                  f"({'x'.join(map(str, result.grid_shape))} voxels), {result.faces} faces, "
                  f"{'closed' if result.closed else 'NOT closed'}, {'manifold' if result.manifold else 'NOT manifold'}; "
                  f"Hausdorff input->result {result.hausdorff_input_to_result:.4g} "
                  f"({result.hausdorff_input_to_result / result.voxel_size:.2f} voxels), "
                  f"result->input {result.hausdorff_result_to_input:.4g} in {result.seconds:.2f} s")
        return 0
    for flag, value, default in (("--voxel-size", args.voxel_size, None), ("--resolution", args.resolution, None),
                                 ("--close", args.close, 1.0), ("--open", args.open, 0.0),
                                 ("--target-faces", args.target_faces, None)):
        if value != default:
            from ..errors import ParameterError

            raise ParameterError(f"{flag} applies only with --volumetric")
    # ---- end of volumetric repair ----
    out, report = repair(mesh, merge_distance=args.merge_distance, split=not args.no_split,
                         orient=not args.no_orient, outward=not args.consistent_only)
    save(out, args.output, binary=not args.ascii)
    topology = analyze(out)
    warnings = []
    if Path(args.output).suffix.lower() == ".stl" and report.split is not None and report.split.added_vertices:
        warnings.append(f"STL stores no connectivity: a reader welds the {report.split.added_vertices} vertex "
                        "copies back (non-manifold again); write .ply, .obj or .off to keep the split")
    result = {"input": args.input, "output": args.output, **report.to_dict(),
              "result": {key: topology.to_dict()[key] for key in
                         ("manifold", "oriented", "closed", "components", "boundary_loops")},
              "warnings": warnings}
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
    print(f"wrote {args.output}: " + "; ".join(steps))
    print(f"  {out.n_vertices} vertices, {out.n_faces} faces: "
          f"{'manifold' if topology.manifold else 'NOT manifold'}, "
          f"{'oriented' if topology.oriented else f'{topology.inconsistent_edges} inconsistent edges'}, "
          f"{'closed' if topology.closed else f'{topology.boundary_loops} boundary loops'}, "
          f"{topology.components} components")
    for warning in warnings:
        print(f"  note: {warning}")
    return 0
