"""docs/cli.md, generated from the parsers: ``python -m meshforge.cli._reference > docs/cli.md``.

Every command with its usage, description and a table of its options (argument, default, what it
does), and the deprecated spellings it still accepts.  ``tests/test_cli_reference.py`` checks that
the committed page is this output.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Iterable

from . import COMMAND_NAMES, command, command_parser

HEADER = """\
# Command line reference

`meshforge COMMAND IN -o OUT [options]`: one command per capability.  Every command takes `--help`
and `--json` (a machine-readable report on standard output, and no progress bar); a command that
writes a mesh takes `-o/--output` (the extension picks the format: .obj .off .ply .stl) and
`--ascii`.  A bad file or option ends in one line, `meshforge COMMAND: error: …`, and exit status 2;
exit status 1 is reserved for a bug of meshforge ("internal error", please report it).  The first
run of a command compiles its kernels and says so on standard error (cached afterwards; see
[startup.md](startup.md)).

This page is generated from the parsers (`python -m meshforge.cli._reference > docs/cli.md`); a
test checks that it is current.

| command | what it does |
|---|---|
"""


def reference() -> str:
    """The text of docs/cli.md."""
    parts = [HEADER]
    for name in COMMAND_NAMES:
        parts.append(f"| [`{name}`](#{name}) | {_cell(command(name).HELP)} |\n")
    for name in COMMAND_NAMES:
        parts.append("\n" + _command_section(name))
    return "".join(parts)


def _command_section(name: str) -> str:
    parser, module = command_parser(name), command(name)
    actions = [a for a in parser._actions if not isinstance(a, argparse._HelpAction)]
    visible = [a for a in actions if a.help != argparse.SUPPRESS]
    lines = [f"## {name}", "", "```", _usage(name, visible), "```", "", _description(module.__doc__), ""]
    lines += ["| option | argument | default | |", "|---|---|---|---|"]
    for action in visible:
        lines.append(f"| {_names(action)} | {_argument(action)} | {_default(action)} | {_cell(action.help)} |")
    deprecated = [a for a in actions if a.help == argparse.SUPPRESS and hasattr(a, "replacement")]
    if deprecated:
        spelled = ", ".join(f"`{_old_name(a)}` → `{a.replacement}`" for a in deprecated)
        lines += ["", f"Deprecated spellings, still accepted with a one-line notice on standard error: {spelled}."]
    return "\n".join(lines) + "\n"


def _usage(name: str, actions: Iterable[argparse.Action]) -> str:
    words = [f"meshforge {name}"]
    for action in actions:
        if not action.option_strings:
            words.append(str(action.metavar or action.dest.upper()))
            continue
        flag = min(action.option_strings, key=len)
        argument = "" if action.nargs == 0 else f" {_metavar(action)}"
        words.append(f"{flag}{argument}" if action.required else f"[{flag}{argument}]")
    lines, line = [], ""
    for word in words:  # wrapped at 100 columns, continuation lines indented
        if line and len(line) + 1 + len(word) > 100:
            lines.append(line)
            line = "    " + word
        else:
            line = f"{line} {word}" if line else word
    return "\n".join(lines + [line])


def _metavar(action: argparse.Action) -> str:
    if action.metavar:
        return str(action.metavar)
    if action.choices:
        return "{" + ",".join(map(str, action.choices)) + "}"
    return action.dest.upper()


def _names(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest.upper()}`"
    return ", ".join(f"`{s}`" for s in action.option_strings)


def _old_name(action: argparse.Action) -> str:
    return action.option_strings[0] if action.option_strings else f"{action.metavar or action.dest.upper()} (positional)"


def _argument(action: argparse.Action) -> str:
    if action.nargs == 0 or not action.option_strings:
        return ""
    if action.choices:
        return " \\| ".join(f"`{c}`" for c in action.choices)
    text = _metavar(action)
    if action.nargs in ("+", "*"):
        text += " …"
    return text


def _default(action: argparse.Action) -> str:
    if action.nargs == 0 or action.default in (None, argparse.SUPPRESS) or action.required:
        return ""
    return f"`{action.default}`"


def _description(doc: str | None) -> str:
    """The module docstring: its paragraphs as text, an "Examples:" block as a code block."""
    text = (doc or "").strip("\n")
    if "Examples:" in text:
        prose, examples = text.split("Examples:", 1)
        lines = [line.strip() for line in examples.strip("\n").splitlines() if line.strip()]
        return prose.strip() + "\n\nExamples:\n\n```\n" + "\n".join(lines) + "\n```"
    return text.strip()


def _cell(text: str | None) -> str:
    return (text or "").replace("|", "\\|").replace("\n", " ")


if __name__ == "__main__":
    sys.stdout.write(reference())
