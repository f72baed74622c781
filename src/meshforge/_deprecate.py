"""Deprecation of renamed public names: old keywords keep working for a release, with a warning naming the new one."""

from __future__ import annotations

import functools
import warnings
from typing import Any, Callable, TypeVar, cast

from .errors import ParameterError

F = TypeVar("F", bound=Callable[..., Any])


def renamed_keyword(old: str, new: str, since: str = "0.2") -> Callable[[F], F]:
    """Decorator: accept the keyword ``old`` as a deprecated spelling of ``new``.

    A call with ``old=value`` warns ``DeprecationWarning`` ("<function>: '<old>' is deprecated
    since <since>, use '<new>'") and passes the value on as ``new``; giving both is a
    :class:`~meshforge.errors.ParameterError`.  Stacked decorators of one function make one
    wrapper (the renames merged), so the warning always points at the caller's line: Python
    shows a ``DeprecationWarning`` by default only when it is attributed to ``__main__``.
    """

    def decorate(function: F) -> F:
        renames: dict[str, tuple[str, str]] = {**getattr(function, "_renamed_keywords", {}), old: (new, since)}
        target: Callable[..., Any] = getattr(function, "_renamed_target", function)

        @functools.wraps(target)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            for old_name, (new_name, version) in renames.items():
                if old_name in kwargs:
                    if new_name in kwargs:
                        raise ParameterError(f"{target.__name__}: give '{new_name}' only ('{old_name}' is its "
                                             f"deprecated name)")
                    warnings.warn(f"{target.__name__}: '{old_name}' is deprecated since meshforge {version}, "
                                  f"use '{new_name}'", DeprecationWarning, stacklevel=2)
                    kwargs[new_name] = kwargs.pop(old_name)
            return target(*args, **kwargs)

        vars(wrapper).update(_renamed_keywords=renames, _renamed_target=target)
        return cast(F, wrapper)

    return decorate


def renamed_function(function: F, old_name: str, since: str = "0.2") -> F:
    """A deprecated alias of ``function`` under its old name ``old_name``: warns, then calls it."""

    @functools.wraps(function)
    def alias(*args: Any, **kwargs: Any) -> Any:
        warnings.warn(f"{old_name} is deprecated since meshforge {since}, use {function.__module__}."
                      f"{function.__qualname__}", DeprecationWarning, stacklevel=2)
        return function(*args, **kwargs)

    alias.__name__ = alias.__qualname__ = old_name.rsplit(".", 1)[-1]
    return cast(F, alias)
