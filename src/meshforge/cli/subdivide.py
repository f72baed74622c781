"""Subdivide a mesh: Loop, Catmull-Clark, Doo-Sabin, √3, butterfly, midpoint or Phong tessellation.

Loop, √3, butterfly and Phong need triangles (add --triangulate for polygon input); Catmull-Clark,
Doo-Sabin and midpoint take any polygons.  Creases (Loop and Catmull-Clark) come from a text
file with one edge per line, "i j" (0-based vertex ids, infinitely sharp) or "i j sharpness"
(semi-sharp, e.g. 1.5), and/or from --crease-angle: every edge whose faces meet at more than
that dihedral angle (degrees) becomes sharp.  Boundaries are always creases.

Examples:
  meshforge subdivide spot_control.obj -o spot_cc.obj --scheme catmull-clark --levels 2
  meshforge subdivide fandisk.off -o fandisk_loop.ply --scheme loop --levels 2 --crease-angle 40
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..errors import MeshIOError, ParameterError
from ..io import load, save
from ._common import add_json_flag, print_json

NAME = "subdivide"
HELP = "subdivide a mesh (loop, catmull-clark, doo-sabin, sqrt3, butterfly, midpoint, phong)"

_CREASE_SCHEMES = ("loop", "catmull-clark")


def add_arguments(parser) -> None:
    from ..subdivision import SCHEMES

    parser.add_argument("input", help="mesh file to read (.obj .off .ply .stl)")
    parser.add_argument("-o", "--output", required=True, help="file to write; the extension picks the format")
    parser.add_argument("--scheme", required=True, choices=sorted(SCHEMES), help="subdivision scheme")
    parser.add_argument("--levels", type=int, default=1, help="number of subdivision steps (default 1)")
    creases = parser.add_argument_group("creases (loop and catmull-clark)")
    creases.add_argument("--creases", metavar="FILE",
                         help='text file of crease edges: "i j" or "i j sharpness" per line')
    creases.add_argument("--crease-angle", type=float, metavar="DEG",
                         help="mark edges with a dihedral angle above DEG degrees as sharp")
    creases.add_argument("--corners", metavar="FILE", help="text file of corner vertex ids (kept fixed)")
    creases.add_argument("--boundary", choices=("crease", "corners"), default="crease",
                         help="boundary rule: crease (default) or crease with pinned one-face corners")
    parser.add_argument("--beta", choices=("loop", "warren"), default="loop", help="Loop vertex weight (default loop)")
    parser.add_argument("--alpha", type=float, default=0.75, help="Phong shape factor (default 0.75)")
    parser.add_argument("--triangulate", action="store_true", help="split polygons into triangles first")
    parser.add_argument("--ascii", action="store_true", help="write text PLY/STL instead of binary")
    add_json_flag(parser)


def run(args) -> int:
    options = _options(args)
    mesh = load(args.input)
    if args.triangulate:
        mesh = mesh.triangulate()
    start = time.perf_counter()
    result = subdivide(mesh, args.scheme, levels=args.levels, **options)
    seconds = time.perf_counter() - start
    save(result, args.output, binary=not args.ascii)
    report = {
        "input": args.input,
        "output": args.output,
        "scheme": args.scheme,
        "levels": args.levels,
        "input_vertices": mesh.n_vertices,
        "input_faces": mesh.n_faces,
        "vertices": result.n_vertices,
        "faces": result.n_faces,
        "seconds": round(seconds, 6),
    }
    if args.json:
        print_json(report)
    else:
        print(f"wrote {args.output}: {result.n_vertices} vertices, {result.n_faces} faces "
              f"({args.scheme} x{args.levels} of {mesh.n_faces} faces in {seconds:.3f} s)")
    return 0


def subdivide(mesh, scheme: str, *, levels: int = 1, **options):
    """Run the scheme named as on the command line; ``options`` go to the scheme function."""
    from ..subdivision import SCHEMES

    try:
        function = SCHEMES[scheme]
    except KeyError:
        raise ParameterError(f"unknown scheme {scheme!r}; choose one of {', '.join(sorted(SCHEMES))}") from None
    return function(mesh, levels=levels, **options)


def _options(args) -> dict:
    options: dict = {}
    wants_creases = args.creases or args.crease_angle is not None or args.corners or args.boundary != "crease"
    if wants_creases and args.scheme not in _CREASE_SCHEMES:
        schemes = " and ".join(_CREASE_SCHEMES)
        raise ParameterError(f"--creases, --crease-angle, --corners and --boundary apply to {schemes}")
    if args.scheme in _CREASE_SCHEMES:
        if args.creases:
            options["creases"] = read_creases(args.creases)
        if args.crease_angle is not None:
            options["crease_angle"] = args.crease_angle
        if args.corners:
            options["corners"] = read_corners(args.corners)
        options["boundary"] = args.boundary
    if args.scheme == "loop":
        options["beta"] = args.beta
    if args.scheme == "phong":
        options["alpha"] = args.alpha
    return options


def read_creases(path) -> np.ndarray:
    """(k, 3) rows ``i j sharpness`` from a text file ("i j" lines are infinitely sharp)."""
    rows = []
    for number, line in enumerate(_lines(path), start=1):
        if line is None:
            continue
        fields = line.replace(",", " ").split()
        if len(fields) not in (2, 3):
            raise MeshIOError(path, f'expected "i j" or "i j sharpness", got {line!r}', line=number)
        try:
            i, j = int(fields[0]), int(fields[1])
            s = float(fields[2]) if len(fields) == 3 else np.inf
        except ValueError:
            raise MeshIOError(path, f"not a number in {line!r}", line=number) from None
        rows.append((i, j, s))
    return np.array(rows, dtype=float).reshape(-1, 3)


def read_corners(path) -> np.ndarray:
    ids = []
    for number, line in enumerate(_lines(path), start=1):
        if line is None:
            continue
        try:
            ids.extend(int(x) for x in line.replace(",", " ").split())
        except ValueError:
            raise MeshIOError(path, f"not a vertex id in {line!r}", line=number) from None
    return np.array(ids, dtype=np.int64)


def _lines(path):
    try:
        text = Path(path).read_text()
    except OSError as error:
        raise MeshIOError(path, f"cannot read: {error.strerror or error}") from None
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        yield line or None
