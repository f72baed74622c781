"""Look at a mesh, or a before/after pair, in the browser: a WebGL2 page served on 127.0.0.1.

The page orbits (drag), pans (right or shift drag) and zooms (wheel); toggles before and after
(t) or shows both side by side under one camera (s); draws the wireframe (w), flat or smooth
shading (f), colour maps of curvature, quality, valence, distance or the file's attributes, and
the info summary of each mesh.  It needs no network: the page and its script are served by
meshforge itself.  With -o/--output (or --static) it writes one self-contained HTML file with
the meshes embedded instead, to open from disk or to share.

The server listens on the loopback interface only and runs until Ctrl-C.

Examples:
  meshforge view scan.ply
  meshforge view scan.ply scan_smooth.ply --open
  meshforge view part.stl --up z -o part.html
"""

from __future__ import annotations

import argparse
import webbrowser
from pathlib import Path

from ..errors import ParameterError
from ..io import load
from ..render import PROJECTIONS, VIEWS
from ..viewer import ViewerServer, Scene, page_html, write_html
from ._common import add_json_flag, print_json

NAME = "view"
STEP = False  # writes no mesh: not a pipeline step (meshforge.pipeline)
HELP = "look at a mesh (or a before/after pair) in the browser, or write a self-contained HTML page"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("input", help="mesh file to read (.obj .off .ply .stl)")
    parser.add_argument("after", nargs="?", help="a second mesh file, shown as 'after'")
    parser.add_argument("-o", "--output", "--static", dest="output", metavar="OUT.html",
                        help="write one self-contained HTML page instead of serving (works from file://)")
    parser.add_argument("--port", type=int, default=0, help="port on 127.0.0.1 (default 0: any free port)")
    parser.add_argument("--open", action="store_true", help="open the page in the default browser")
    parser.add_argument("--view", default="iso", choices=list(VIEWS), help="starting view (default iso)")
    parser.add_argument("--up", default="y", choices=("y", "z"), help="the up axis of the mesh (default y)")
    parser.add_argument("--projection", default="perspective", choices=PROJECTIONS, help="default perspective")
    parser.add_argument("--no-fields", action="store_true", help="with -o: leave the colour fields out (smaller file)")
    add_json_flag(parser)


def run(args: argparse.Namespace) -> int:
    if not 0 <= args.port <= 65535:
        raise ParameterError(f"--port must be from 0 to 65535 (0: any free port), got {args.port}")
    mesh = load(args.input)
    after = load(args.after) if args.after else None
    labels = [Path(args.input).name] + ([Path(args.after).name] if args.after else [])
    if args.after and labels[0] == labels[1]:
        labels = ["before", "after"]
    options = dict(labels=labels, view=args.view, up=args.up, projection=args.projection)
    if args.output:
        if not str(args.output).lower().endswith((".html", ".htm")):
            raise ParameterError(f"-o/--output must name an .html file, got {args.output!r}")
        write_html(args.output, mesh, after, fields=not args.no_fields, **options)
        report = {"input": args.input, "after": args.after, "output": args.output,
                  "bytes": Path(args.output).stat().st_size}
        if args.json:
            print_json(report)
        else:
            print(f"wrote {args.output} ({report['bytes'] / 1e6:.1f} MB): open it in a browser, no server needed")
        return 0
    scene = Scene([mesh] if after is None else [mesh, after], **options)
    server = ViewerServer(scene, page_html(), port=args.port)
    if args.json:
        print_json({"input": args.input, "after": args.after, "url": server.url})
    else:
        print(f"meshforge viewer on {server.url}  (Ctrl-C stops it)", flush=True)
    if args.open:
        webbrowser.open(server.url)
    server.serve_forever()
    return 0
