"""Pipelines: a chain of meshforge commands run on one mesh in memory.

A pipeline is a list of steps, each a command name and its options spelled as on the command
line, without the dashes: in a TOML file one ``[[step]]`` table a step (``command = "decimate"``,
``ratio = 0.1``, ``keep-boundary = true``; see docs/batch.md), or inline:

>>> import meshforge as mf
>>> steps = mf.pipeline.steps(["repair", "decimate --ratio 0.5", {"command": "smooth", "iterations": 3}])
>>> mesh, report = mf.pipeline.run(mf.shapes.icosphere(3), steps)

Every step is checked against its command's own argument parser
(:func:`meshforge.cli.command_parser`) and the command's own checks before any mesh is read:
an unknown command, an unknown option, a bad value or an impossible order (a step that needs
triangles after one that makes quads) raises :class:`~meshforge.errors.ParameterError` naming
the step.  A step runs the very operation its command runs: a command module's
``prepare(args)`` turns the parsed options into ``operation(mesh) -> (mesh, record)``, which
``meshforge CMD`` and the pipeline both call.  A command without ``prepare`` (any command that
reads ``IN`` and writes a mesh to ``-o OUT``) still joins: its ``run`` is called on a scratch
copy of the mesh in a temporary folder (RAM-backed where the system has one) and its ``--json``
report becomes the step's record.  Commands that write no mesh (``render``, ``view``, ``lod``,
``info`` …) are not steps.
"""

from __future__ import annotations

import argparse
import contextlib
import io as _io
import json
import shlex
import threading
import time
from dataclasses import dataclass, field
from collections.abc import Callable, Iterable
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, NoReturn, Union

from .errors import ParameterError

if TYPE_CHECKING:
    import os
    from typing import TypeGuard

    from .mesh import Mesh

Operation = Callable[["Mesh"], "tuple[Mesh, dict[str, object]]"]
"""A step's work: a mesh in, the new mesh and the command's own record out."""
StepSpec = Union[str, "dict[str, object]", "Step"]
"""A step as :func:`steps` accepts it: a command line, a table with ``command``, or a :class:`Step`."""

__all__ = ["Step", "StepReport", "PipelineReport", "steps", "read", "run", "step_commands"]

_RESERVED = {
    "input": "the input is given to `meshforge run` / `meshforge batch`",
    "output": "the output is given to `meshforge run -o` / `meshforge batch --out`",
    "json": "give --json to `meshforge run` / `meshforge batch`",
    "ascii": "give --ascii to `meshforge run` / `meshforge batch`",
    "help": "not an option of a step",
}
_FACE_KINDS = ("triangles", "polygons", "unknown")


@dataclass(frozen=True)
class Step:
    """One validated step: the command, its options as written, and the parsed options."""

    index: int
    """1-based position in the pipeline (error messages say "step 2 (decimate)")."""
    command: str
    options: dict[str, object]
    argv: tuple[str, ...]
    """The options as command-line words (``("--ratio", "0.1")``)."""
    args: argparse.Namespace = field(repr=False, compare=False)
    operation: Operation = field(repr=False, compare=False)
    in_memory: bool = True
    """False for a command without ``prepare``: it runs through a scratch file."""

    @property
    def name(self) -> str:
        return f"step {self.index} ({self.command})"

    def __str__(self) -> str:
        """The step as a command line without ``meshforge`` (what :func:`steps` reads back)."""
        return shlex.join([self.command, *self.argv])

    def to_dict(self) -> dict[str, object]:
        return {"command": self.command, **self.options}

    def own_files(self) -> list[str]:
        """The options given to this step that name a file of the step's own to write (their
        metavar starts with OUT, e.g. ``decimate --progressive OUT.pm``)."""
        return [action.option_strings[-1] for action in _parser(self.command)._actions
                if action.option_strings and action.dest != "output"
                and str(action.metavar or "").upper().startswith("OUT")
                and getattr(self.args, action.dest, None) is not None]


@dataclass(frozen=True)
class StepReport:
    """What one step did: its time, the counts after it and its command's own record."""

    index: int
    command: str
    options: dict[str, object]
    seconds: float
    vertices: int
    faces: int
    record: dict[str, object]

    def to_dict(self) -> dict[str, object]:
        return {"step": self.index, "command": self.command, "options": self.options,
                "seconds": round(self.seconds, 6), "vertices": self.vertices, "faces": self.faces,
                "record": self.record}


@dataclass(frozen=True)
class PipelineReport:
    """Per-step reports of one :func:`run`, and the counts before the first step."""

    vertices_before: int
    faces_before: int
    steps: tuple[StepReport, ...]

    @property
    def seconds(self) -> float:
        return sum(s.seconds for s in self.steps)

    def to_dict(self) -> dict[str, object]:
        return {"vertices_before": self.vertices_before, "faces_before": self.faces_before,
                "seconds": round(self.seconds, 6), "steps": [s.to_dict() for s in self.steps]}


def read(path: str | os.PathLike[str]) -> tuple[Step, ...]:
    """The validated steps of a pipeline file (TOML, one ``[[step]]`` table a step)."""
    import sys

    if sys.version_info >= (3, 11):
        import tomllib
    else:  # Python 3.10: the same parser, as the tomli package
        import tomli as tomllib

    from .errors import MeshIOError

    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as error:
        raise MeshIOError(path, f"cannot read the pipeline: {error.strerror or error}") from None
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise MeshIOError(path, f"not a valid TOML pipeline: {error}") from None
    extra = sorted(set(document) - {"step"})
    if extra:
        raise ParameterError(f"pipeline {path}: unknown table or key {', '.join(map(repr, extra))}; "
                             "write one [[step]] table per step")
    spec = document.get("step")
    if not isinstance(spec, list) or not spec:
        raise ParameterError(f"pipeline {path}: no [[step]] tables; write one [[step]] table per step, "
                             'with command = "NAME" and the options as keys')
    return steps(spec)


def steps(spec: StepSpec | Iterable[StepSpec]) -> tuple[Step, ...]:
    """Validate a pipeline given inline: a list of steps, each a dict (``{"command": "decimate",
    "ratio": 0.1}``), a command line without ``meshforge`` (``"decimate --ratio 0.1"``) or a
    :class:`Step`.  Raises :class:`~meshforge.errors.ParameterError` naming the first bad step."""
    if isinstance(spec, (str, dict)) or not hasattr(spec, "__iter__"):
        spec = [spec]
    items = list(spec)
    if not items:
        raise ParameterError("a pipeline needs at least one step")
    out: list[Step] = []
    kind = "unknown"
    made_by: Step | None = None
    for index, item in enumerate(items, start=1):
        step = _step(index, item)
        kind, made_by = _check_order(step, kind, made_by)
        out.append(step)
    return tuple(out)


def run(mesh: Mesh, pipeline: StepSpec | Iterable[StepSpec], *,
        progress: Callable[[StepReport], object] | None = None) -> tuple[Mesh, PipelineReport]:
    """Run the steps on ``mesh`` in memory; returns ``(mesh, PipelineReport)``.

    ``pipeline`` is what :func:`steps` accepts (or its result); ``progress``, if given, is called
    as ``progress(step_report)`` after each step.  The input mesh is not changed.
    """
    chain = pipeline if _validated(pipeline) else steps(pipeline)
    before = (mesh.n_vertices, mesh.n_faces)
    reports: list[StepReport] = []
    for step in chain:
        start = time.perf_counter()
        mesh, record = step.operation(mesh)
        seconds = time.perf_counter() - start
        reports.append(StepReport(step.index, step.command, dict(step.options), seconds,
                                  mesh.n_vertices, mesh.n_faces, dict(record)))
        if progress is not None:
            progress(reports[-1])
    return mesh, PipelineReport(before[0], before[1], tuple(reports))


def step_commands() -> tuple[str, ...]:
    """The commands that can be pipeline steps (those that read a mesh and write one)."""
    from .cli import COMMAND_NAMES

    return tuple(name for name in COMMAND_NAMES if _is_step(name))


# --- validation ---------------------------------------------------------------------------------

def _validated(pipeline: object) -> TypeGuard[tuple[Step, ...]]:
    return isinstance(pipeline, tuple) and all(isinstance(s, Step) for s in pipeline) and bool(pipeline)


def _step(index: int, item: object) -> Step:
    if isinstance(item, Step):
        item = str(item)
    if isinstance(item, str):
        words = shlex.split(item)
        if not words:
            raise ParameterError(f"step {index}: empty")
        _check_command(index, words[0])
        return _from_argv(index, words[0], words[1:])
    if not isinstance(item, dict):
        raise ParameterError(f"step {index}: expected a table with command = \"NAME\" (or a command line), "
                             f"got {type(item).__name__}")
    options = dict(item)
    command = options.pop("command", None)
    if not isinstance(command, str):
        raise ParameterError(f"step {index}: give the command, e.g. command = \"decimate\"")
    name = f"step {index} ({command})"
    _check_command(index, command)
    return _from_argv(index, command, _argv(options, _parser(command), name), options)


def _check_command(index: int, command: str) -> None:
    from .cli import COMMAND_NAMES

    if command not in COMMAND_NAMES:
        raise ParameterError(f"step {index}: unknown command {command!r}; a step is one of "
                             f"{', '.join(step_commands())}")
    if not _is_step(command):
        raise ParameterError(f"step {index} ({command}): {command} writes no mesh, so it cannot be a pipeline "
                             f"step; a step is one of {', '.join(step_commands())}")


def _from_argv(index: int, command: str, argv: list[str], options: dict[str, object] | None = None) -> Step:
    from . import cli

    name = f"step {index} ({command})"
    parser = _parser(command)
    if options is None:  # a command line: check its words name no reserved option
        options = _options_of_argv(argv, parser, name)
    positional = ["IN"] + (["-o", "OUT.ply"] if _writes(parser) else [])
    try:
        args = parser.parse_args(positional + argv)
    except _ParseError as error:
        raise ParameterError(f"{name}: {error}") from None
    args.json, args.ascii, args.command = True, False, command
    module = cli.command(command)
    prepare = getattr(module, "prepare", None)
    try:
        operation = prepare(args) if prepare is not None else _through_files(module, args)
    except ParameterError as error:
        raise ParameterError(f"{name}: {error}") from None
    return Step(index, command, options, tuple(argv), args, operation, prepare is not None)


def _check_order(step: Step, kind: str, made_by: Step | None) -> tuple[str, Step | None]:
    """The kind of faces after ``step`` (a command module's optional ``faces(args, before)``)."""
    from . import cli

    faces = getattr(cli.command(step.command), "faces", None)
    if faces is None:
        return kind, made_by
    try:
        after = faces(step.args, kind)
    except ParameterError as error:
        raise ParameterError(f"{step.name} cannot follow step {made_by.index} ({made_by}), which makes {kind}: "
                             f"{error}" if made_by is not None else f"{step.name}: {error}") from None
    if after not in _FACE_KINDS:
        raise ParameterError(f"{step.name}: faces() of {step.command} said {after!r}; expected one of {_FACE_KINDS}")
    return after, (step if after != kind else made_by)


class _ParseError(Exception):
    pass


_PARSERS: dict[str, argparse.ArgumentParser] = {}
_PARSER_LOCK = threading.Lock()


def _parser(command: str) -> argparse.ArgumentParser:
    """The command's own parser, raising instead of exiting (one per command and process)."""
    with _PARSER_LOCK:
        parser = _PARSERS.get(command)
        if parser is None:
            from .cli import command_parser

            parser = command_parser(command)

            def error(message: str) -> NoReturn:
                raise _ParseError(message)

            parser.error = error  # type: ignore[method-assign]  # raise instead of exiting
            _PARSERS[command] = parser
        return parser


def _writes(parser: argparse.ArgumentParser) -> bool:
    return any("--output" in a.option_strings for a in parser._actions)


def _is_step(command: str) -> bool:
    from . import cli

    module = cli.command(command)
    if not getattr(module, "STEP", True):
        return False
    if hasattr(module, "prepare"):
        return True
    parser = _parser(command)
    return _writes(parser) and any(a.dest == "input" and not a.option_strings for a in parser._actions)


def _long_options(parser: argparse.ArgumentParser) -> dict[str, tuple[argparse.Action, str | None]]:
    """TOML key -> argparse action: long options without dashes, extra positionals by name."""
    keys: dict[str, tuple[argparse.Action, str | None]] = {}
    for action in parser._actions:
        if action.option_strings:
            for flag in action.option_strings:
                if flag.startswith("--"):
                    keys[flag[2:]] = (action, flag)
        elif action.dest != "input" and action.help is not argparse.SUPPRESS:
            keys[action.dest.replace("_", "-")] = (action, None)
    return keys


def _argv(options: dict[str, object], parser: argparse.ArgumentParser, name: str) -> list[str]:
    """The command-line words of a step's options (TOML keys are long options without dashes)."""
    keys = _long_options(parser)
    words: list[str] = []
    positionals: list[str] = []
    for key, value in options.items():
        key = str(key)
        spelled = key.replace("_", "-")
        if spelled in _RESERVED:
            raise ParameterError(f"{name}: {key!r} is not a step option ({_RESERVED[spelled]})")
        if spelled not in keys:
            accepted = sorted(k for k, (a, _) in keys.items() if k not in _RESERVED and a.help is not argparse.SUPPRESS)
            raise ParameterError(f"{name}: unknown option {key!r}; {parser.prog} accepts "
                                 f"{', '.join(accepted) or 'no options'}")
        action, flag = keys[spelled]
        if flag is None:
            positionals.extend(_values(value, action, name, key))
            continue
        if action.nargs == 0:  # a switch
            if not isinstance(value, bool):
                raise ParameterError(f"{name}: {key} = {value!r}; expected true or false")
            default = bool(action.default) if action.default is not None else False
            if value != default:
                words.append(flag)
            continue
        words.append(flag)
        words.extend(_values(value, action, name, key))
    return positionals + words


def _values(value: object, action: argparse.Action, name: str, key: str) -> list[str]:
    many = action.nargs in ("+", "*") or (isinstance(action.nargs, int) and action.nargs > 1)
    if isinstance(value, list):
        if not many:
            raise ParameterError(f"{name}: {key} = {value!r}; expected one value, not a list")
        return [_word(v, name, key) for v in value]
    if isinstance(value, dict):
        raise ParameterError(f"{name}: {key} is a table; expected a value")
    return [_word(value, name, key)]


def _word(value: object, name: str, key: str) -> str:
    if isinstance(value, bool):
        raise ParameterError(f"{name}: {key} = {str(value).lower()}; this option takes a value, not true/false")
    if isinstance(value, (dict, list)):
        raise ParameterError(f"{name}: {key} = {value!r}; expected a value")
    return str(value)


def _options_of_argv(argv: list[str], parser: argparse.ArgumentParser, name: str) -> dict[str, object]:
    """The options of a command-line step as TOML keys (for reports), refusing reserved ones."""
    options: dict[str, Any] = {}  # str, True, or a list of str
    key: str | None = None
    for word in argv:
        if word.startswith("--"):
            flag, _, inline = word[2:].partition("=")
            if flag in _RESERVED:
                raise ParameterError(f"{name}: --{flag} is not a step option ({_RESERVED[flag]})")
            key = flag
            options[key] = inline if inline else True
        elif word.startswith("-") and len(word) > 1 and not _number(word):
            raise ParameterError(f"{name}: write long options (--name); {word} is not accepted in a step")
        elif key is not None:
            current = options[key]
            options[key] = word if current is True else (current + [word] if isinstance(current, list)
                                                         else [current, word])
        else:
            options.setdefault("arguments", []).append(word)
    return options


def _number(word: str) -> bool:
    try:
        float(word)
        return True
    except ValueError:
        return False


# --- commands without prepare: their own run() on a scratch file ----------------------------------

_STDOUT_LOCK = threading.Lock()


def _through_files(module: ModuleType, args: argparse.Namespace) -> Operation:
    """An operation that runs ``module.run`` on a scratch copy of the mesh (binary PLY: positions as
    doubles, attributes kept) and reads its output and ``--json`` report back."""
    import copy
    import tempfile

    def operation(mesh: Mesh, advance: object = None) -> tuple[Mesh, dict[str, object]]:
        from .io import load, save

        with tempfile.TemporaryDirectory(prefix="meshforge-step-", dir=_scratch_root()) as folder:
            source, target = Path(folder, "in.ply"), Path(folder, "out.ply")
            save(mesh, source)
            call = copy.copy(args)
            call.input, call.output, call.json = str(source), str(target), True
            text = _io.StringIO()
            with _STDOUT_LOCK, contextlib.redirect_stdout(text):  # sys.stdout is one per process
                module.run(call)
            if not target.exists():
                raise ParameterError(f"{args.command} wrote no mesh to its output")
            out = load(target)
        try:
            record = json.loads(text.getvalue() or "{}")
        except json.JSONDecodeError:
            record = {"output_text": text.getvalue()}
        if isinstance(record, dict):
            record = {k: v for k, v in record.items() if k not in ("input", "output")}
        return out, record if isinstance(record, dict) else {"report": record}

    return operation


def _scratch_root() -> str | None:
    shm = Path("/dev/shm")
    return str(shm) if shm.is_dir() and _writable(shm) else None


def _writable(path: Path) -> bool:
    import os

    return os.access(path, os.W_OK | os.X_OK)
