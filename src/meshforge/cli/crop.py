"""Crop a solid by an axis-aligned box or a half-space, capping the cut (manifold3d).

--box keeps the part inside the box; --plane keeps the side the normal points to.  The input
must be a closed manifold (or give --repair); the result is one too.  Needs the [booleans] extra.

Examples:
  meshforge crop part.stl -o half.stl --box -10 -10 -10 10 10 0
  meshforge crop scan.ply -o top.ply --plane 0 0 0.5 0 0 1 --json
"""

from __future__ import annotations

import argparse
import time

from ._common import add_ascii_flag, add_input, add_json_flag, add_output, print_json

NAME = "crop"
HELP = "cut a closed mesh by a box or a plane and cap the cut (manifold3d)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--box", type=float, nargs=6, metavar=("XMIN", "YMIN", "ZMIN", "XMAX", "YMAX", "ZMAX"),
                       help="keep the part inside this box")
    where.add_argument("--plane", type=float, nargs=6, metavar=("PX", "PY", "PZ", "NX", "NY", "NZ"),
                       help="keep the side of the plane through P that the normal N points to")
    parser.add_argument("--repair", action="store_true",
                        help="repair an input that is not a closed manifold by volumetric repair first")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..booleans import crop
    from ..io import load, save

    mesh = load(args.input)
    start = time.perf_counter()
    if args.box is not None:
        result = crop(mesh, box=[args.box[:3], args.box[3:]], repair=args.repair)
    else:
        result = crop(mesh, plane=(args.plane[:3], args.plane[3:]), repair=args.repair)
    seconds = time.perf_counter() - start
    save(result, args.output, binary=not args.ascii)
    summary = {"input": args.input, "output": args.output, "box": args.box, "plane": args.plane,
               "vertices": result.n_vertices, "faces": result.n_faces, "volume": result.volume,
               "seconds": round(seconds, 6)}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.output}: {result.n_vertices} vertices, {result.n_faces} faces, "
              f"volume {result.volume:.6g} in {seconds:.3f} s")
    return 0
