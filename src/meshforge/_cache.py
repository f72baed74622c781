"""Read-only arrays and the compute-once cache shared by the immutable types (Mesh, HalfEdges)."""

from __future__ import annotations

import numpy as np


def readonly(array: np.ndarray) -> np.ndarray:
    """``array`` itself, marked read-only."""
    array.flags.writeable = False
    return array


class Cached:
    """Derived data computed once per instance: ``self._cached(key, compute)``.

    Subclasses set ``self._cache = {}``; array values are made read-only, so a cached array can
    be handed out without a copy.
    """

    __slots__ = ()

    def _cached(self, key, compute):
        try:
            return self._cache[key]
        except KeyError:
            value = compute()
            if isinstance(value, np.ndarray):
                readonly(value)
            self._cache[key] = value
            return value
