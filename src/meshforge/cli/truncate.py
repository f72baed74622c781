"""Truncate a polygon mesh: cut every vertex off at a fraction of its edges (Conway's t).

Every n-gon becomes a 2n-gon and every vertex of valence k a k-gon; --fraction 1/3 (the
default) gives the Archimedean truncated tetrahedron, octahedron and icosahedron,
0.2928932 (1/(2+√2)) the truncated cube, and 0.5 the rectification (cuboctahedron from a
cube).  The outline of an open mesh is kept.  The output is a polygon mesh: write OBJ, OFF or
PLY (STL needs triangles: add `meshforge convert --triangulate`).  See docs/filters.md.

Examples:
  meshforge truncate cube.obj -o truncated_cube.obj --fraction 0.2928932
  meshforge truncate ico.off -o football.off --json
"""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING

from ..errors import check_real
from ._common import Advance, Operation, Report, add_ascii_flag, add_input, add_json_flag, add_output, run_step

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "truncate"
HELP = "cut every vertex off at a fraction of its edges (polygon output)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    add_output(parser)
    parser.add_argument("--fraction", type=float, default=1 / 3, metavar="F",
                        help="where each edge is cut, as a share of its length from each end: 0 < F <= 0.5 "
                             "(default 1/3; 0.5 rectifies)")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    return run_step(args, prepare(args), description="truncating", summary=lambda mesh, out, record: (
        f"{out.n_vertices} vertices, {out.n_faces} faces (truncated at {record['fraction']:.6g} of "
        f"{record['input_faces']} faces in {record['seconds']:.3f} s)"))


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (truncated mesh, record)``."""
    from ..filters import truncate

    fraction = check_real("--fraction", args.fraction, minimum=0.0, exclusive=True, maximum=0.5)

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        start = time.perf_counter()
        out = truncate(mesh, fraction=fraction)
        seconds = time.perf_counter() - start
        if advance is not None:
            advance()
        return out, {"fraction": fraction, "input_vertices": mesh.n_vertices, "input_faces": mesh.n_faces,
                     "vertices": out.n_vertices, "faces": out.n_faces, "seconds": round(seconds, 6)}

    return operation


def faces(args: argparse.Namespace, before: str) -> str:
    """Pipeline order check: truncation makes polygons."""
    return "polygons"
