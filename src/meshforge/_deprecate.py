"""Deprecation of renamed public names: old keywords keep working for a release, with a warning naming the new one."""

from __future__ import annotations

import functools
import warnings

from .errors import ParameterError


def renamed_keyword(old: str, new: str, since: str = "0.2"):
    """Decorator: accept the keyword ``old`` as a deprecated spelling of ``new``.

    A call with ``old=value`` warns ``DeprecationWarning`` ("<function>: '<old>' is deprecated
    since <since>, use '<new>'") and passes the value on as ``new``; giving both is a
    :class:`~meshforge.errors.ParameterError`.
    """

    def decorate(function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            if old in kwargs:
                if new in kwargs:
                    raise ParameterError(f"{function.__name__}: give '{new}' only ('{old}' is its deprecated name)")
                warnings.warn(f"{function.__name__}: '{old}' is deprecated since meshforge {since}, use '{new}'",
                              DeprecationWarning, stacklevel=2)
                kwargs[new] = kwargs.pop(old)
            return function(*args, **kwargs)

        return wrapper

    return decorate


def renamed_function(function, old_name: str, since: str = "0.2"):
    """A deprecated alias of ``function`` under its old name ``old_name``: warns, then calls it."""

    @functools.wraps(function)
    def alias(*args, **kwargs):
        warnings.warn(f"{old_name} is deprecated since meshforge {since}, use {function.__module__}."
                      f"{function.__qualname__}", DeprecationWarning, stacklevel=2)
        return function(*args, **kwargs)

    alias.__name__ = alias.__qualname__ = old_name.rsplit(".", 1)[-1]
    return alias
