"""Render a mesh to a PNG picture, without a GPU or a display; --compare B shows B beside it.

A software rasterizer: z-buffer, Blinn-Phong headlight, 2x2 supersampling, optional wireframe
(polygon sides, hidden ones hidden) and colour maps of scalar fields with a colour bar.  With
--compare both meshes are drawn side by side under one camera fitted to both, and a colour
field uses one range for both.

Examples:
  meshforge render bunny.obj -o bunny.png --edges
  meshforge render scan.ply -o before_after.png --compare scan_smooth.ply --view front
  meshforge render remeshed.obj -o quality.png --color quality --size 1600x1200
  meshforge render part.stl -o part.png --up z --view iso --color "#c08040" --back-color red
"""

from __future__ import annotations

import argparse
import re
import time

from ..errors import ParameterError
from ..io import load
from ..render import COLORMAPS, FIELDS, PROJECTIONS, SHADINGS, VIEWS, render, save_png
from ._common import add_json_flag, print_json, progress

NAME = "render"
STEP = False  # writes no mesh: not a pipeline step (meshforge.pipeline)
HELP = "render a mesh (or a before/after pair) to a PNG image"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", help="mesh file to read (.obj .off .ply .stl)")
    parser.add_argument("-o", "--output", required=True, help="PNG file to write")
    parser.add_argument("--compare", metavar="B", help="a second mesh file, drawn to the right under the same camera")
    parser.add_argument("--color", metavar="FIELD",
                        help=f"colour: a field ({', '.join(FIELDS)}; distance needs --compare), a vertex or face "
                             "attribute of the file, or a colour ('#rrggbb' or a name); default a neutral grey-blue")
    parser.add_argument("--edges", action="store_true", help="draw the polygon edges (hidden edges stay hidden)")
    parser.add_argument("--view", default="iso", choices=list(VIEWS), help="camera direction (default iso)")
    parser.add_argument("--size", default="1024x768", metavar="WxH", help="image size in pixels (default 1024x768)")
    parser.add_argument("--shading", default="smooth", choices=SHADINGS, help="smooth (vertex normals) or flat")
    parser.add_argument("--projection", default="perspective", choices=PROJECTIONS, help="default perspective")
    parser.add_argument("--up", default="y", choices=("y", "z"), help="the up axis of the mesh (default y)")
    parser.add_argument("--colormap", choices=COLORMAPS, help="colour map of a scalar field (default by field)")
    parser.add_argument("--range", nargs=2, type=float, metavar=("LOW", "HIGH"), dest="value_range",
                        help="fix the colour range of a scalar field")
    parser.add_argument("--background", default="white",
                        help="background colour, or 'none' for a transparent PNG (default white)")
    parser.add_argument("--back-color", metavar="COLOR", help="colour of faces seen from behind (shows flipped faces)")
    parser.add_argument("--labels", nargs="+", metavar="TEXT", help="captions of the panels (default before after)")
    parser.add_argument("--supersample", type=int, default=2, metavar="N",
                        help="samples per pixel along each axis, 1-4 (default 2: anti-aliased)")
    add_json_flag(parser)


def parse_size(text: str) -> tuple[int, int]:
    """``"1024x768"`` -> (1024, 768); a ParameterError naming --size otherwise."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", str(text))
    if not match or not all(0 < int(v) <= 16384 for v in match.groups()):
        raise ParameterError(f"--size must be WIDTHxHEIGHT in pixels (1 to 16384 each), e.g. 1024x768; got {text!r}")
    return int(match.group(1)), int(match.group(2))


def run(args: argparse.Namespace) -> int:
    size = parse_size(args.size)
    if not str(args.output).lower().endswith(".png"):
        raise ParameterError(f"-o/--output must name a .png file, got {args.output!r}")
    background = None if str(args.background).lower() in ("none", "transparent") else args.background
    start = time.perf_counter()
    steps = 3 + (args.compare is not None)
    with progress("render", total=steps, enabled=not args.json) as advance:
        mesh = load(args.input)
        advance("loaded")
        other = load(args.compare) if args.compare else None
        if other is not None:
            advance("loaded the comparison")
        image = render(mesh, size=size, view=args.view, shading=args.shading, edges=args.edges, color=args.color,
                       compare=other, labels=args.labels, projection=args.projection, up=args.up,
                       colormap=args.colormap, value_range=args.value_range, background=background,
                       back_color=args.back_color, supersample=args.supersample)
        advance("rendered")
        save_png(image, args.output)
        advance("written")
    seconds = time.perf_counter() - start
    report = {
        "input": args.input,
        "compare": args.compare,
        "output": args.output,
        "width": int(image.shape[1]),
        "height": int(image.shape[0]),
        "channels": int(image.shape[2]),
        "faces": mesh.n_faces + (other.n_faces if other is not None else 0),
        "view": args.view,
        "color": args.color,
        "seconds": round(seconds, 4),
    }
    if args.json:
        print_json(report)
    else:
        pair = f" beside {args.compare}" if args.compare else ""
        print(f"wrote {args.output}: {image.shape[1]}x{image.shape[0]} render of {args.input}{pair} "
              f"({report['faces']} faces) in {seconds:.2f} s")
    return 0
