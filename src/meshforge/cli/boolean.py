"""Boolean of two solids: union, difference (A minus B) or intersection, through manifold3d.

Both inputs must be closed, manifold and consistently oriented; otherwise the command says what
is wrong and suggests `meshforge repair IN -o OUT --volumetric` (or give --repair to repair
them on the fly).  The result is a closed manifold; its face attribute "operand" (PLY) tells
which input each face came from.  Needs the [booleans] extra (pip install manifold3d).

Examples:
  meshforge boolean a.ply b.ply -o union.ply --op union
  meshforge boolean part.stl drill.stl -o drilled.stl --op difference --json
"""

from __future__ import annotations

import argparse
import time

from ._common import FORMATS, add_ascii_flag, add_json_flag, add_output, print_json, progress

NAME = "boolean"
HELP = "union, difference or intersection of two closed meshes (manifold3d)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", metavar="A", help=f"first solid ({FORMATS})")
    parser.add_argument("other", metavar="B", help=f"second solid ({FORMATS})")
    add_output(parser)
    parser.add_argument("--op", choices=["union", "difference", "intersection"], required=True,
                        help="A ∪ B, A − B or A ∩ B")
    parser.add_argument("--repair", action="store_true",
                        help="repair inputs that are not closed manifolds by volumetric repair first")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..booleans import boolean
    from ..io import load, save

    with progress(f"boolean {args.op}", total=4, enabled=not args.json) as advance:
        a = load(args.input)
        advance(f"read {a.n_faces} faces")
        b = load(args.other)
        advance(f"read {b.n_faces} faces")
        start = time.perf_counter()
        result = boolean(a, b, operation=args.op, repair=args.repair)
        seconds = time.perf_counter() - start
        advance("done")
        save(result, args.output, binary=not args.ascii)
        advance(f"wrote {args.output}")
    summary = {"inputs": [args.input, args.other], "output": args.output, "operation": args.op,
               "vertices": result.n_vertices, "faces": result.n_faces, "volume": result.volume,
               "volume_a": a.volume if a.is_triangle_mesh else None,
               "volume_b": b.volume if b.is_triangle_mesh else None, "seconds": round(seconds, 6)}
    if args.json:
        print_json(summary)
    else:
        print(f"wrote {args.output}: {args.op}, {result.n_vertices} vertices, {result.n_faces} faces, "
              f"volume {result.volume:.6g} in {seconds:.3f} s")
    return 0
