"""Convert a mesh file to another format (chosen by the output's extension).

The output is written atomically: a temporary file in the target folder, renamed at the end,
so an interrupted or failed conversion never leaves a partial file.
"""

from __future__ import annotations

from ..io import load, save
from ._common import add_json_flag, print_json

NAME = "convert"
HELP = "convert a mesh file to another format"


def add_arguments(parser) -> None:
    parser.add_argument("input", help="mesh file to read")
    parser.add_argument("output", help="file to write; the extension picks the format (.obj .off .ply .stl)")
    parser.add_argument("--ascii", action="store_true", help="write text PLY/STL instead of binary")
    parser.add_argument("--triangulate", action="store_true", help="split polygons into triangles first")
    add_json_flag(parser)


def run(args) -> int:
    mesh = load(args.input)
    if args.triangulate:
        mesh = mesh.triangulate()
    save(mesh, args.output, binary=not args.ascii)
    result = {"input": args.input, "output": args.output, "vertices": mesh.n_vertices, "faces": mesh.n_faces}
    if args.json:
        print_json(result)
    else:
        print(f"wrote {args.output}: {mesh.n_vertices} vertices, {mesh.n_faces} faces")
    return 0
