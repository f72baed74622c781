"""Read-only arrays and the compute-once cache shared by the immutable types (Mesh, HalfEdges)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numpy.typing import NDArray

_T = TypeVar("_T")
_A = TypeVar("_A", bound="NDArray[Any]")


def readonly(array: _A) -> _A:
    """``array`` itself, marked read-only."""
    array.flags.writeable = False
    return array


class Cached:
    """Derived data computed once per instance: ``self._cached(key, compute)``.

    Subclasses set ``self._cache = {}``; array values are made read-only, so a cached array can
    be handed out without a copy.
    """

    __slots__ = ()
    _cache: dict[str, object]  # set by each subclass's constructor

    def _cached(self, key: str, compute: Callable[[], _T]) -> _T:
        try:
            return cast(_T, self._cache[key])  # the value ``compute`` made for this key
        except KeyError:
            value = compute()
            if isinstance(value, np.ndarray):
                readonly(value)
            self._cache[key] = value
            return value
