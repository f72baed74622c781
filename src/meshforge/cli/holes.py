"""List the holes of a mesh: every boundary loop with its size and whether it is a border.

A hole is a loop of boundary edges (edges with one face).  For each: the number of edges, the
perimeter, the diagonal of its bounding box, an estimate of the area a patch would have
(‖½ Σ p_j × p_{j+1}‖, exact for a flat hole) and whether it is the outer border of an open
surface (the largest loop of its part, spanning at least 30 % of the part's area), which
`meshforge repair --fill-holes` leaves open.  See docs/holes.md.

Examples:
  meshforge holes scan.ply
  meshforge holes plane.obj --json
"""

from __future__ import annotations

import argparse

from ._common import FORMATS, add_json_flag, fmt, print_json

NAME = "holes"
HELP = "list the holes (boundary loops) of a mesh with their size"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", metavar="IN", help=f"mesh file to inspect ({FORMATS})")
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..io import load
    from ..repair import holes

    found = holes(load(args.input))
    if args.json:
        print_json({"input": args.input, "holes": len(found), "borders": sum(h.border for h in found),
                    "loops": [h.to_dict() for h in found]})
        return 0
    inner = [h for h in found if not h.border]
    print(f"{args.input}: {len(inner)} holes, {len(found) - len(inner)} borders of open surfaces")
    if found:
        header = ("#", "edges", "perimeter", "diameter", "area", "part", "kind")
        rows = [(str(h.index), str(h.edges), fmt(h.perimeter), fmt(h.diameter), fmt(h.area), str(h.component),
                 "border" if h.border else "hole") for h in found]
        widths = [max(len(r[k]) for r in (header, *rows)) for k in range(len(header))]
        for row in (header, *rows):
            print("  " + "  ".join(cell.rjust(w) for cell, w in zip(row, widths)))
    return 0
