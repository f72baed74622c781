"""Bevel a polygon mesh: chamfer every edge, or those whose dihedral angle exceeds --feature-angle.

Each beveled edge becomes a strip of faces at --width from the old edge in its two faces' planes,
and each vertex where three or more bevels meet becomes a polygon: bevelling every edge of a
cube gives the 26 faces of a rhombicuboctahedron.  --width is a length; the default is 0.1 of
the mean edge length (or half the widest the mesh accepts, if that is smaller), and a width at
which corners would pass each other along an edge is refused with the limit, unless --clamp.  Faces away from
beveled edges are unchanged.  The output is a polygon mesh: write OBJ, OFF or PLY.  See docs/filters.md.

Examples:
  meshforge bevel cube.obj -o cube_beveled.obj --width 0.1
  meshforge bevel fandisk.off -o fandisk_beveled.obj --feature-angle 40 --json
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from ..errors import check_real
from ._common import (Advance, Operation, Report, add_ascii_flag, add_input, add_json_flag, add_output, run_step,
                      with_report)

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "bevel"
HELP = "chamfer every edge, or the edges above a dihedral angle (polygon output)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    parser.add_argument("--width", type=float, metavar="W",
                        help="distance of the new edges from the old ones (length units; default 0.1 x the mean "
                             "edge length)")
    parser.add_argument("--feature-angle", dest="feature_angle", type=float, metavar="DEG",
                        help="bevel only edges whose dihedral angle exceeds DEG degrees (default: every edge)")
    parser.add_argument("--clamp", action="store_true",
                        help="accept any width: corners that would pass a neighbour stop just short of it "
                             "(the bevel narrows near short edges) instead of the width being refused")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    return run_step(args, prepare(args), description="bevelling", summary=lambda mesh, out, record: (
        f"{out.n_vertices} vertices, {out.n_faces} faces ({record['beveled_edges']} edges beveled at width "
        f"{record['width']:.6g} in {record['seconds']:.3f} s)"))


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (beveled mesh, record)``."""
    from ..filters import bevel

    width = None if args.width is None else check_real("--width", args.width, minimum=0.0, exclusive=True)
    angle = None if args.feature_angle is None else check_real("--feature-angle", args.feature_angle, minimum=0.0)

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        start = time.perf_counter()
        out, report = with_report(bevel(mesh, width=width, feature_angle=angle, clamp=args.clamp, return_report=True))
        seconds = time.perf_counter() - start
        if advance is not None:
            advance()
        return out, {"feature_angle": angle, "input_vertices": mesh.n_vertices, "input_faces": mesh.n_faces,
                     "vertices": out.n_vertices, "faces": out.n_faces, **report.to_dict(),
                     "seconds": round(seconds, 6)}

    return operation


def faces(args: argparse.Namespace, before: str) -> str:
    """Pipeline order check: bevelling makes polygons."""
    return "polygons"
