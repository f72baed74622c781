"""docs/cli.md is the reference generated from the parsers, and the parsers speak one vocabulary."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from meshforge.cli import COMMAND_NAMES, command_parser
from meshforge.cli._reference import reference

PAGE = Path(__file__).resolve().parents[1] / "docs" / "cli.md"


def test_the_committed_cli_page_is_the_generated_reference():
    assert PAGE.read_text(encoding="utf-8") == reference(), \
        "docs/cli.md is stale: run `python -m meshforge.cli._reference > docs/cli.md`"


def _visible(name):
    return [a for a in command_parser(name)._actions
            if a.help != argparse.SUPPRESS and not isinstance(a, argparse._HelpAction)]


def _flags(name):
    return {flag for action in _visible(name) for flag in action.option_strings}


# (command, rule) pairs that another helper's file does not follow yet: owner file and what.
NOT_YET: dict[tuple[str, str], str] = {}


def _cases(rule):
    return [pytest.param(name, id=name, marks=[pytest.mark.xfail(strict=True, reason=NOT_YET[(name, rule)])]
                         if (name, rule) in NOT_YET else []) for name in COMMAND_NAMES]


@pytest.mark.parametrize("name", _cases("help"))
def test_every_option_is_explained_in_help(name):
    assert all(action.help and action.help.strip() for action in _visible(name))
    assert command_parser(name).description


@pytest.mark.parametrize("name", _cases("json"))
def test_every_command_has_json(name):
    assert "--json" in _flags(name)


WRITES_NO_MESH = {"render": "a PNG image", "view": "an HTML page", "demo": "a folder of results",
                  "voxelize": "a voxel grid (.npz)"}


@pytest.mark.parametrize("name", _cases("ascii"))
def test_a_command_that_writes_has_output_and_ascii(name):
    flags = _flags(name)
    if name in WRITES_NO_MESH:
        assert {"-o", "--output"} <= flags
    elif "-o" in flags or "--output" in flags:
        assert {"-o", "--output", "--ascii"} <= flags


@pytest.mark.parametrize("name", _cases("feature-angle"))
def test_a_dihedral_threshold_is_called_feature_angle(name):
    assert not {flag for flag in _flags(name) if "crease-angle" in flag or flag == "--angle"}


@pytest.mark.parametrize("name", _cases("target-faces"))
def test_a_face_count_is_called_target_faces(name):
    assert "--faces" not in _flags(name)
