"""Convert a mesh file to another format (chosen by the output's extension).

The output is written atomically: a temporary file in the target folder, renamed at the end,
so an interrupted or failed conversion never leaves a partial file.

Examples:
  meshforge convert scan.ply -o scan.obj
  meshforge convert part.obj -o part.stl --triangulate --ascii
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ..errors import ParameterError
from ._common import (Advance, Operation, Report, add_ascii_flag, add_input, add_json_flag, deprecation_notice,
                      print_json)

if TYPE_CHECKING:
    from ..mesh import Mesh

NAME = "convert"
HELP = "convert a mesh file to another format"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_input(parser)
    # `convert IN OUT` (before 0.2): the positional OUT is still read, with a deprecation notice.
    old = parser.add_argument("old_output", nargs="?", metavar="OUT", help=argparse.SUPPRESS)
    old.replacement = "-o OUT"  # type: ignore[attr-defined]  # an attribute of our own, listed in docs/cli.md
    parser.add_argument("-o", "--output", metavar="OUT",
                        help="mesh file to write; its extension picks the format (.obj .off .ply .stl)")
    add_ascii_flag(parser)
    parser.add_argument("--triangulate", action="store_true", help="split polygons into triangles first")
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    from ..io import load, save

    output = _output(args)
    mesh, record = prepare(args)(load(args.input))
    save(mesh, output, binary=not args.ascii)
    if args.json:
        print_json({"input": args.input, "output": output, **record})
    else:
        print(f"wrote {output}: {record['vertices']} vertices, {record['faces']} faces")
    return 0


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (mesh, record)`` (with --triangulate: the
    triangulated mesh); the command and pipeline steps (:mod:`meshforge.pipeline`) both run it."""
    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        if args.triangulate:
            mesh = mesh.triangulate()
        return mesh, {"vertices": mesh.n_vertices, "faces": mesh.n_faces}

    return operation


def faces(args: argparse.Namespace, before: str) -> str:
    """Pipeline order check: the kind of faces after this step."""
    return "triangles" if args.triangulate else before


def _output(args: argparse.Namespace) -> str:
    if args.old_output is not None:
        if args.output is not None:
            raise ParameterError(f"give the output once: -o {args.output} or the positional {args.old_output}")
        deprecation_notice("meshforge convert", "the positional OUT", "-o OUT")
        return str(args.old_output)
    if args.output is None:
        raise ParameterError("give the file to write with -o OUT")
    return str(args.output)
