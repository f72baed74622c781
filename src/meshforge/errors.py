"""The meshforge error hierarchy.

Every error a user can meet is a :class:`MeshError`; each carries a message that names the
element, file or line at fault and says what to do.  Kernels return status codes and the Python
layer raises one of these, so no traceback from inside numpy or numba reaches the user.

The module imports nothing heavy (numpy only when an error listing elements is raised), so
``import meshforge`` can offer every error class at once.
"""

from __future__ import annotations

import math

TYPE_CHECKING = False  # typing's flag without importing typing (this module must stay light)
if TYPE_CHECKING:
    import os
    from collections.abc import Iterable
    from typing import SupportsFloat

    from numpy.typing import ArrayLike

__all__ = [
    "MeshError",
    "ParameterError",
    "InvalidMeshError",
    "MeshIOError",
    "NotTriangleMeshError",
    "NonManifoldError",
    "NonManifoldEdgeError",
    "NonManifoldVertexError",
    "InconsistentOrientationError",
    "DegenerateFaceError",
    "SolverError",
    "NotSolidError",
    "MissingDependencyError",
]

_LIST_AT_MOST = 10


def _list_elements(elements: ArrayLike) -> str:
    """``"3 (4, 17, 90)"`` for up to ten elements, ``"12 (4, 17, …)"`` beyond."""
    import numpy as np

    elements = np.asarray(elements)
    shown = ", ".join(str(e.tolist()) for e in elements[:_LIST_AT_MOST])
    more = ", …" if len(elements) > _LIST_AT_MOST else ""
    return f"{len(elements)} ({shown}{more})"


class MeshError(Exception):
    """Base class of every meshforge error."""


class ParameterError(MeshError, ValueError):
    """A parameter of a public function (or a command-line option) is out of range, of the wrong kind, or
    conflicts with another; the message names the parameter, the value given and what is accepted."""


class InvalidMeshError(MeshError, ValueError):
    """Arrays given to :class:`~meshforge.Mesh` do not describe a mesh (shape, range, NaN …)."""


class MeshIOError(MeshError, OSError):
    """A file could not be read or written.

    Attributes ``path``, ``line`` (1-based, text formats) and ``offset`` (byte offset, binary
    formats) locate the fault; either may be ``None``.
    """

    def __init__(self, path: str | os.PathLike[str], message: str, *, line: int | None = None,
                 offset: int | None = None) -> None:
        self.path = str(path)
        self.line = line
        self.offset = offset
        self.reason = message
        where = self.path
        if line is not None:
            where += f", line {line}"
        if offset is not None:
            where += f", byte {offset}"
        super().__init__(f"{where}: {message}")

    def __str__(self) -> str:  # OSError's __str__ would print errno fields
        return str(self.args[0])


class NotTriangleMeshError(MeshError, ValueError):
    """An algorithm that needs triangles was given polygons."""


class NonManifoldError(MeshError, ValueError):
    """The face list cannot be represented by half-edges.

    ``elements`` holds the offending elements (edges as (k, 2) vertex pairs, vertices as
    indices), ``count`` their number.
    """

    what = "non-manifold elements"

    def __init__(self, elements: ArrayLike, hint: str = "run `meshforge repair` to fix it") -> None:
        import numpy as np

        self.elements = np.asarray(elements)
        self.count = len(self.elements)
        super().__init__(f"{_list_elements(self.elements)} {self.what}; {hint}")


class NonManifoldEdgeError(NonManifoldError):
    """Edges shared by more than two faces (``elements``: (k, 2) vertex pairs)."""

    what = "non-manifold edges (shared by more than two faces)"


class NonManifoldVertexError(NonManifoldError):
    """Vertices whose faces form more than one fan (bow-ties; ``elements``: vertex ids)."""

    what = "non-manifold vertices (more than one fan of faces)"


class InconsistentOrientationError(NonManifoldError):
    """Edges whose two faces traverse it in the same direction (``elements``: (k, 2) pairs)."""

    what = "inconsistently oriented edges (both faces run the same way)"

    def __init__(self, elements: ArrayLike, hint: str = "run `meshforge orient` to fix it") -> None:
        super().__init__(elements, hint)


class DegenerateFaceError(NonManifoldError):
    """Faces that use a vertex more than once (``elements``: face ids); no half-edge mesh can hold them."""

    what = "degenerate faces (a vertex repeated within the face)"

    def __init__(self, elements: ArrayLike, hint: str = "run `meshforge repair` to remove them") -> None:
        super().__init__(elements, hint)


class SolverError(MeshError, RuntimeError):
    """A numerical solve failed (singular system, no convergence)."""


class NotSolidError(MeshError, ValueError):
    """An operation on solids (booleans, crop) was given a surface that bounds no solid: it has
    boundary or non-manifold edges, or its faces are not consistently oriented."""


class MissingDependencyError(MeshError, ImportError):
    """An optional package a function needs is not installed; the message names the pip extra."""


def check_interval(name: str, value: Iterable[SupportsFloat | str], *,
                   names: str = "low, high") -> tuple[float, float]:
    """``value`` as two finite floats ``(low, high)`` with low < high, or :class:`ParameterError`
    naming ``name``, the value and what is accepted (``names`` names the two ends)."""
    try:
        low, high = (float(x) for x in value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be two numbers ({names}), got {value!r}") from None
    if not (math.isfinite(low) and math.isfinite(high) and low < high):
        first, second = (part.strip() for part in names.split(","))
        raise ParameterError(f"{name} must be two finite numbers {first} < {second}, got {value!r}")
    return low, high


def check_real(name: str, value: SupportsFloat | str, *, minimum: float | None = None, exclusive: bool = False,
               maximum: float | None = None) -> float:
    """``value`` as a finite float, or :class:`ParameterError` naming ``name``, the value and the range.

    ``minimum`` (strict with ``exclusive``) and ``maximum`` bound it; a weight that enters a
    computation squared is given ``maximum=1e150`` so its square stays finite.
    """
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    low_ok = minimum is None or (number > minimum if exclusive else number >= minimum)
    if number == number and abs(number) != float("inf") and low_ok and (maximum is None or number <= maximum):
        return number
    bounds = []
    if minimum is not None:
        bounds.append(f"{'>' if exclusive else '>='} {minimum:g}")
    if maximum is not None:
        bounds.append(f"<= {maximum:g}")
    raise ParameterError(f"{name} must be {' and '.join(['finite', *bounds])}, got {value!r}")
