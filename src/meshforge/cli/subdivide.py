"""Subdivide a mesh: Loop, Catmull-Clark, Doo-Sabin, √3, butterfly, midpoint or Phong tessellation.

Loop, √3, butterfly and Phong need triangles (add --triangulate for polygon input); Catmull-Clark,
Doo-Sabin and midpoint take any polygons.  Creases (Loop and Catmull-Clark) come from a text
file with one edge per line, "i j" (0-based vertex ids, infinitely sharp) or "i j sharpness"
(semi-sharp, e.g. 1.5), and/or from --feature-angle: every edge whose faces meet at more than
that dihedral angle (degrees) becomes sharp.  Boundaries are always creases.  See docs/subdivision.md.

Examples:
  meshforge subdivide spot_control.obj -o spot_cc.obj --scheme catmull-clark --levels 2
  meshforge subdivide fandisk.off -o fandisk_loop.ply --scheme loop --levels 2 --feature-angle 40
  meshforge subdivide part.obj -o part_phong.obj --scheme phong --shape-factor 0.5 --triangulate
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

from ..errors import MeshIOError, ParameterError
from ._common import (Advance, Operation, Report, add_ascii_flag, add_deprecated_alias, add_input, add_json_flag,
                      add_output, run_step)

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

    from ..mesh import Mesh

NAME = "subdivide"
HELP = "subdivide a mesh (loop, catmull-clark, doo-sabin, sqrt3, butterfly, midpoint, phong)"

_CREASE_SCHEMES = ("loop", "catmull-clark")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from ..subdivision import SCHEMES

    add_input(parser)
    add_output(parser)
    parser.add_argument("--scheme", required=True, choices=sorted(SCHEMES), help="subdivision scheme")
    parser.add_argument("--levels", type=int, default=1, metavar="N", help="number of subdivision steps (default 1)")
    creases = parser.add_argument_group("creases (loop and catmull-clark)")
    creases.add_argument("--creases", metavar="FILE",
                         help='text file of crease edges: "i j" or "i j sharpness" per line')
    creases.add_argument("--feature-angle", dest="feature_angle", type=float, metavar="DEG",
                         help="mark edges whose dihedral angle exceeds DEG degrees as sharp")
    add_deprecated_alias(creases, "--crease-angle", "--feature-angle", dest="feature_angle", type=float)
    creases.add_argument("--corners", metavar="FILE", help="text file of corner vertex ids (kept fixed)")
    creases.add_argument("--boundary", choices=("crease", "corners"), default="crease",
                         help="boundary rule: crease (default) or crease with pinned one-face corners")
    parser.add_argument("--vertex-rule", dest="vertex_rule", choices=("loop", "warren"),
                        help="loop: weight of the old vertices, Loop's β (default) or Warren's 3/(8n)")
    add_deprecated_alias(parser, "--beta", "--vertex-rule", dest="vertex_rule", choices=("loop", "warren"))
    parser.add_argument("--shape-factor", dest="shape_factor", type=float, metavar="A",
                        help="phong: shape factor α, the blend towards the tangent-plane projections "
                             "(default 0.75, Boubekeur & Alexa 2008; 0 keeps the flat triangles)")
    add_deprecated_alias(parser, "--alpha", "--shape-factor", dest="shape_factor", type=float)
    parser.add_argument("--triangulate", action="store_true", help="split polygons into triangles first")
    add_ascii_flag(parser)
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    operation = prepare(args)  # every option checked (crease files read) before the mesh is read
    return run_step(args, operation, summary=lambda mesh, out, record: (
        f"{out.n_vertices} vertices, {out.n_faces} faces ({args.scheme} x{args.levels} of {record['input_faces']} "
        f"faces in {record['seconds']:.3f} s)"))


def prepare(args: argparse.Namespace) -> Operation:
    """The options as one operation ``(mesh, advance=None) -> (subdivided mesh, record)``, checked here
    (before any mesh is read); the command and pipeline steps (:mod:`meshforge.pipeline`) both run it."""
    options = _options(args)

    def operation(mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]:
        source = mesh.triangulate() if args.triangulate else mesh
        start = time.perf_counter()
        result = subdivide(source, args.scheme, levels=args.levels, **options)
        seconds = time.perf_counter() - start
        return result, {"scheme": args.scheme, "levels": args.levels, "input_vertices": source.n_vertices,
                        "input_faces": source.n_faces, "vertices": result.n_vertices, "faces": result.n_faces,
                        "seconds": round(seconds, 6)}

    return operation


_POLYGON_SCHEMES = ("catmull-clark", "doo-sabin", "midpoint")
"""Schemes that take any polygons; the others need triangles."""


def faces(args: argparse.Namespace, before: str) -> str:
    """Pipeline order check: the kind of faces after this step (``before`` is "triangles",
    "polygons" or "unknown")."""
    if args.triangulate:
        before = "triangles"
    if args.scheme not in _POLYGON_SCHEMES:
        if before == "polygons":
            raise ParameterError(f"--scheme {args.scheme} takes triangles; add triangulate = true")
        return "triangles"
    if args.scheme == "midpoint":
        return before
    return "polygons"  # Catmull-Clark makes quads, Doo-Sabin n-gons


def subdivide(mesh: Mesh, scheme: str, *, levels: int = 1, **options: Any) -> Mesh:
    """Run the scheme named as on the command line; ``options`` go to the scheme function."""
    from ..subdivision import SCHEMES

    try:
        function = SCHEMES[scheme]
    except KeyError:
        raise ParameterError(f"unknown scheme {scheme!r}; choose one of {', '.join(sorted(SCHEMES))}") from None
    result = function(mesh, levels=levels, **options)
    assert not isinstance(result, tuple)  # without return_matrix=True
    return result


def _options(args: argparse.Namespace) -> dict[str, Any]:
    options: dict[str, Any] = {}
    wants_creases = args.creases or args.feature_angle is not None or args.corners or args.boundary != "crease"
    if wants_creases and args.scheme not in _CREASE_SCHEMES:
        schemes = " and ".join(_CREASE_SCHEMES)
        raise ParameterError(f"--creases, --feature-angle, --corners and --boundary apply to {schemes}")
    if args.vertex_rule is not None and args.scheme != "loop":
        raise ParameterError(f"--vertex-rule applies to --scheme loop, not {args.scheme}")
    if args.shape_factor is not None and args.scheme != "phong":
        raise ParameterError(f"--shape-factor applies to --scheme phong, not {args.scheme}")
    if args.scheme in _CREASE_SCHEMES:
        if args.creases:
            options["creases"] = read_creases(args.creases)
        if args.feature_angle is not None:
            options["feature_angle"] = args.feature_angle
        if args.corners:
            options["corners"] = read_corners(args.corners)
        options["boundary"] = args.boundary
    if args.vertex_rule is not None:
        options["vertex_rule"] = args.vertex_rule
    if args.shape_factor is not None:
        options["shape_factor"] = args.shape_factor
    return options


def read_creases(path: str) -> NDArray[np.float64]:
    """(k, 3) rows ``i j sharpness`` from a text file ("i j" lines are infinitely sharp)."""
    import numpy as np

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


def read_corners(path: str) -> NDArray[np.int64]:
    """Vertex ids from a text file (any number per line, blank- or comma-separated)."""
    import numpy as np

    ids: list[int] = []
    for number, line in enumerate(_lines(path), start=1):
        if line is None:
            continue
        try:
            ids.extend(int(x) for x in line.replace(",", " ").split())
        except ValueError:
            raise MeshIOError(path, f"not a vertex id in {line!r}", line=number) from None
    return np.array(ids, dtype=np.int64)


def _lines(path: str) -> Iterator[str | None]:
    try:
        text = Path(path).read_text()
    except OSError as error:
        raise MeshIOError(path, f"cannot read: {error.strerror or error}") from None
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        yield line or None
