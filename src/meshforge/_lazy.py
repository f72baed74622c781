"""Submodules and names of a package imported on first access (PEP 562 module ``__getattr__``).

A package's ``__init__`` writes ``__getattr__, __dir__ = attach(__name__, submodules, names)``:
``package.sub`` imports ``package.sub`` when first read, ``package.name`` imports the module
``names[name]`` and returns its attribute; both are then stored on the package, so later reads
cost nothing.  ``import meshforge`` stays cheap this way, and a command loads only what it uses.
"""

from __future__ import annotations

import importlib
import sys

TYPE_CHECKING = False  # typing's flag without importing typing: ``import meshforge`` stays light
if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Mapping


def attach(package: str, submodules: Iterable[str] = (), names: Mapping[str, str] | None = None
           ) -> tuple[Callable[[str], object], Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for the package ``package`` (its ``__name__``)."""
    modules = frozenset(submodules)
    defined_in = dict(names or {})

    def __getattr__(name: str) -> object:
        value: object
        if name in defined_in:
            value = getattr(importlib.import_module(f".{defined_in[name]}", package), name)
        elif name in modules:
            value = importlib.import_module(f".{name}", package)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        setattr(sys.modules[package], name, value)
        return value

    def __dir__() -> list[str]:
        return sorted(set(vars(sys.modules[package])) | modules | set(defined_in))

    return __getattr__, __dir__
