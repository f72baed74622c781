"""The ``meshforge`` command line: one sub-command per capability.

Every command takes ``--json`` for a machine-readable report on standard output; errors are
printed as one line naming the file and the element at fault, with exit status 2 (1 for an
unexpected failure), never as a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys

from ..errors import MeshError
from . import convert, decimate, demo, distance, info, lod, normals, orient, precompile, repair, smooth, subdivide
from . import render, view

COMMANDS = (info, convert, distance, normals, orient, repair, smooth, subdivide, decimate, lod, demo, precompile,
            render, view)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="meshforge",
        description="Polygon mesh processing. Run `meshforge COMMAND --help` for the options of a command.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"meshforge {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        sub = commands.add_parser(
            module.NAME, help=module.HELP, description=module.__doc__,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(sub)
        sub.set_defaults(run=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args) or 0
    except MeshError as error:
        print(f"meshforge {args.command}: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"meshforge {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into `head` and the like: not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception as error:  # a bug of ours: one line, the traceback only on request
        if os.environ.get("MESHFORGE_DEBUG"):
            raise
        print(f"meshforge {args.command}: internal error: {type(error).__name__}: {error} "
              "(please report it; set MESHFORGE_DEBUG=1 for the traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
