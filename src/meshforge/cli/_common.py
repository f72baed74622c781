"""Helpers shared by the CLI commands: the common options, JSON output, progress bars, number formatting,
and the run of a pipeline step (read → operate → write → report)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TYPE_CHECKING, Any, Protocol, TypeVar, cast

if TYPE_CHECKING:
    from rich.console import Console

    from ..mesh import Mesh

FORMATS = ".obj .off .ply .stl"

Report = dict[str, Any]
"""A command's report: printed as JSON with ``--json``."""

Advance = Callable[..., None]
"""``advance(step_name=None)``: one step of a progress bar done."""

Operation = Callable[..., "tuple[Mesh, Report]"]
"""What a command's ``prepare(args)`` returns: ``operation(mesh[, advance]) -> (mesh, record)``."""


class Ticked(Protocol):
    """An operation that advances a progress bar ``iterations`` times."""

    iterations: int

    def __call__(self, mesh: Mesh, advance: Advance | None = None) -> tuple[Mesh, Report]: ...


_Record = TypeVar("_Record")


def with_report(outcome: Mesh | tuple[Mesh, _Record]) -> tuple[Mesh, _Record]:
    """``(mesh, report)`` of a ``return_report=True`` call (typed as the function's ``Mesh | tuple`` union)."""
    assert isinstance(outcome, tuple), "return_report=True returns (mesh, report)"
    return outcome


def with_ticks(operation: Operation, iterations: int) -> Ticked:
    """``operation`` marked with the number of progress ticks it makes."""
    setattr(operation, "iterations", int(iterations))
    return cast(Ticked, operation)


def add_input(parser: argparse.ArgumentParser, help: str = f"mesh file to read ({FORMATS})") -> None:
    parser.add_argument("input", metavar="IN", help=help)


def add_output(parser: argparse.ArgumentParser, help: str = f"mesh file to write; its extension picks the format ({FORMATS})") -> None:
    parser.add_argument("-o", "--output", metavar="OUT", required=True, help=help)


def add_ascii_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--ascii", action="store_true",
                        help="write text PLY or STL instead of binary (OBJ and OFF are always text)")


def add_json_flag(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true",
                        help="print a machine-readable JSON report on stdout (and no progress bar)")


def add_deprecated_alias(parser: argparse._ActionsContainer, old: str, new: str, *, dest: str, **kwargs: Any) -> None:
    """A hidden old spelling ``old`` of the option ``new``: it sets the same ``dest`` and prints a
    one-line deprecation notice on standard error."""
    action = parser.add_argument(old, dest=dest, action=_deprecated(new), help=argparse.SUPPRESS, **kwargs)
    action.replacement = new  # type: ignore[attr-defined]  # an attribute of our own, listed in docs/cli.md


def deprecation_notice(prog: str, old: str, new: str) -> None:
    print(f"{prog}: {old} is deprecated since meshforge 0.2, use {new}", file=sys.stderr)


def _deprecated(new: str) -> type[argparse.Action]:
    class Deprecated(argparse.Action):
        def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                     option_string: str | None = None) -> None:
            deprecation_notice(parser.prog, str(option_string), new)
            setattr(namespace, self.dest, values)

    return Deprecated


def to_json(report: Report) -> str:
    """Strict JSON text: NaN and ±inf (statistics of empty sets) become null."""
    return json.dumps(_finite(report), indent=2, allow_nan=False) + "\n"


def print_json(report: Report) -> None:
    sys.stdout.write(to_json(report))


def _finite(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_finite(v) for v in value]
    return value


@contextmanager
def progress(description: str, total: int, *, enabled: bool = True) -> Iterator[Advance]:
    """A rich progress bar on stderr (only on a terminal); yields ``advance(step_name)``."""
    if not (enabled and sys.stderr.isatty()):
        yield lambda name=None: None
        return
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    with Progress(
        TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
        TextColumn("{task.fields[step]}"), transient=True, console=_stderr_console(),
    ) as bar:
        task = bar.add_task(description, total=total, step="")

        def advance(name: str | None = None) -> None:
            bar.update(task, advance=1, step=name or "")

        yield advance


def run_step(args: argparse.Namespace, operation: Operation, *,
             summary: Callable[[Mesh, Mesh, Report], str], description: str | None = None, total: int = 1) -> int:
    """Run a pipeline step's command: read ``args.input``, apply ``operation(mesh[, advance])``
    (from the command's ``prepare(args)``, so every option was checked before the file is read),
    write ``args.output`` (atomically; binary unless ``--ascii``) and report: the record as JSON
    with ``--json``, else ``wrote OUT: <summary(mesh, result, record)>``.

    A progress bar (silent with ``--json``) ticks after reading, through the operation and after
    writing.  With a ``description`` the operation gets the bar's ``advance`` and makes ``total``
    ticks itself; without one it is called with the mesh alone and counts as one tick.
    """
    from ..io import load, save

    label = description or str(getattr(args, "command", None) or "working")
    with progress(label, total=total + 2, enabled=not args.json) as advance:
        mesh = load(args.input)
        advance(f"read {mesh.n_faces} faces")
        if description is None:
            result, record = operation(mesh)
            advance("done")
        else:
            result, record = operation(mesh, advance)
        save(result, args.output, binary=not args.ascii)
        advance(f"wrote {args.output}")
    if args.json:
        print_json({"input": args.input, "output": args.output, **record})
    else:
        print(f"wrote {args.output}: {summary(mesh, result, record)}")
    return 0


def volume_change(record: Report) -> str:
    """", volume xR" for a report with a ``volume_ratio`` (closed meshes), else ""."""
    volume = record.get("volume_ratio")
    return f", volume x{volume:.5f}" if volume is not None else ""


def _stderr_console() -> Console:
    from rich.console import Console

    return Console(stderr=True)


def fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    return str(value)
