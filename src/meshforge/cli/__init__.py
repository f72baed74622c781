"""The ``meshforge`` command line: one sub-command per capability.

Every command takes ``--json`` for a machine-readable report on standard output; errors are
printed as one line naming the file and the element at fault, with exit status 2 (1 for an
unexpected failure), never as a traceback.

Only the module of the command being run is imported (and, through it, only the parts of
meshforge that command uses): ``meshforge info`` never loads the smoothing solvers or the
decimation engine.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import types
from typing import Any

from ..errors import MeshError

COMMAND_NAMES = ("info", "convert", "distance", "normals", "orient", "repair", "holes", "smooth", "subdivide",
                 "sharpen", "spectral", "warp", "truncate", "bevel", "decimate", "remesh", "deform", "lod",
                 "voxelize", "isosurface", "boolean", "crop", "render", "view", "run", "batch", "demo", "precompile")
"""The commands, in the order ``meshforge --help`` lists them; each is the module ``meshforge.cli.<name>``
with ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args)``.  A command that reads ``IN``
and writes a mesh to ``-o OUT`` is a pipeline step (:mod:`meshforge.pipeline`); it may define
``prepare(args) -> operation(mesh, advance=None) -> (mesh, record)`` (its options checked, then the
library call its ``run`` makes) so pipelines run it in memory, and ``STEP = False`` if it is not a step."""


def command(name: str) -> types.ModuleType:
    """The module of the command ``name``."""
    return importlib.import_module(f".{name}", __name__)


def __getattr__(name: str) -> Any:
    if name == "COMMANDS":  # every command module, imported on request
        return tuple(command(n) for n in COMMAND_NAMES)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The argument parser of every command, or with ``only``, complete for that command alone (the
    others are bare names: enough to dispatch, without importing their modules)."""
    parser = argparse.ArgumentParser(
        prog="meshforge",
        description="Polygon mesh processing. Run `meshforge COMMAND --help` for the options of a command.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"meshforge {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMAND_NAMES:
        if only is not None and name != only:
            commands.add_parser(name)
            continue
        module = command(name)
        sub = commands.add_parser(
            module.NAME, help=module.HELP, description=module.__doc__,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )
        module.add_arguments(sub)
        sub.set_defaults(run=module.run)
    parser.set_defaults(subparsers=commands.choices)
    return parser


def command_parser(name: str) -> argparse.ArgumentParser:
    """The complete parser of the command ``name`` (``meshforge NAME ...``)."""
    parser: argparse.ArgumentParser = build_parser(name).get_default("subparsers")[name]
    return parser


def _command_of(argv: list[str]) -> str | None:
    """The command named in ``argv`` (the first word not an option), if it is one of ours."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMAND_NAMES else None


def main(argv: list[str] | None = None) -> int:
    from .. import _numba

    argv = sys.argv[1:] if argv is None else [str(a) for a in argv]
    args = build_parser(_command_of(argv)).parse_args(argv)
    # One line on stderr when kernels compile for the first time (not with --json: stderr stays quiet).
    previous = _numba.compile_notice(not getattr(args, "json", False))
    try:
        return args.run(args) or 0
    except MeshError as error:
        print(f"meshforge {args.command}: error: {error}", file=sys.stderr)
        return 2
    except MemoryError as error:  # not a bug: the request needs more memory than there is
        detail = f" ({error})" if str(error) else ""
        print(f"meshforge {args.command}: error: not enough memory{detail}; ask for less (smaller counts or "
              "levels) or use a smaller mesh", file=sys.stderr)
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
    finally:
        _numba.compile_notice(previous)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
