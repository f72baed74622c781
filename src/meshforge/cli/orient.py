"""Make the face orientation of a mesh consistent and outward.

Works on any face list, including non-manifold, multi-part and unwelded meshes: manifold
patches are oriented by breadth-first search, joined across seams and single-face non-manifold
edges, then each group is turned outward (closed: enclosed volume and nesting; open: the
generalized winding number).  See docs/orientation.md.
"""

from __future__ import annotations

from ..io import load, save
from ..orientation import orient
from ._common import add_json_flag, print_json

NAME = "orient"
HELP = "make face orientation consistent and outward"


def add_arguments(parser) -> None:
    parser.add_argument("input", help="mesh file to read")
    parser.add_argument("-o", "--output", required=True, help="file to write")
    parser.add_argument("--consistent-only", action="store_true",
                        help="only make neighbours agree; do not choose the outward side")
    parser.add_argument("--gap", type=float, default=0.25,
                        help="join boundary edges of different patches closer than GAP x edge length (default 0.25)")
    add_json_flag(parser)


def run(args) -> int:
    mesh = load(args.input)
    out, report = orient(mesh, outward=not args.consistent_only, gap=args.gap)
    save(out, args.output)
    result = {"input": args.input, "output": args.output, **report.to_dict()}
    if args.json:
        print_json(result)
    else:
        print(f"wrote {args.output}: flipped {report.flipped_faces} of {report.faces} faces "
              f"({report.patches} patches, {report.groups} groups: {report.closed_groups} closed, "
              f"{report.open_groups} open)")
        if report.undecided_groups:
            print(f"  {report.undecided_groups} open groups had no clear outside and were left as they were")
        if report.non_orientable_patches:
            print(f"  {report.non_orientable_patches} patches are non-orientable (Möbius-like): some edges stay inconsistent")
    return 0
