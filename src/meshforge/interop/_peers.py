"""What the converters share: importing a peer on first use, and the attribute checks of both directions."""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import numpy.typing as npt

from ..errors import ParameterError
from ..mesh import Mesh

Array = npt.NDArray[Any]

#: The optional extra that installs every peer: ``pip install 'meshforge[interop]'``.
EXTRA = "interop"


def require(module: str, function: str, package: str | None = None) -> Any:
    """Import the peer ``module`` for ``function``; a missing one is an ImportError naming the extra."""
    try:
        return importlib.import_module(module)
    except ImportError as error:
        package = package or module.split(".")[0]
        raise ImportError(
            f"{function} needs {package}, which is not installed: pip install 'meshforge[{EXTRA}]' "
            f"(all converters' packages) or pip install {package}",
            name=module,
        ) from error


def check_mesh(mesh: object, function: str) -> Mesh:
    """``mesh`` itself when it is a :class:`Mesh`, else a ParameterError."""
    if not isinstance(mesh, Mesh):
        raise ParameterError(f"{function}: mesh must be a meshforge.Mesh, got {type(mesh).__name__}")
    return mesh


def share(array: Array, copy: bool) -> Array:
    """``array`` itself (read-only, shared) or a writable C-contiguous copy."""
    return np.array(array, order="C", copy=True) if copy else array


def face_array(indices: npt.ArrayLike) -> Array:
    """Peer face indices for :class:`Mesh`, which keeps an int32 C-contiguous array as its own
    (and copies any other): a peer's int32 array is copied first, as the peer may still write it.
    Vertices and attributes need no such care: :class:`Mesh` always copies them."""
    array = np.asarray(indices)
    if array.dtype == np.int32:
        return np.array(array, copy=True)
    return array


def per_element(values: object, count: int) -> Array | None:
    """``values`` as an array with one row per element, or ``None`` when it is not one."""
    if values is None:
        return None
    try:
        array = np.asarray(values)
    except (TypeError, ValueError):
        return None
    if array.ndim == 0 or array.shape[0] != count or array.dtype.kind not in "biuf":
        return None
    return array


def warn_dropped(function: str, dropped: Iterable[str], hint: str = "") -> None:
    """One warning naming the attributes a peer cannot hold."""
    names = sorted(set(dropped))
    if names:
        warnings.warn(f"{function}: the peer cannot hold {', '.join(names)}; dropped{hint}", UserWarning,
                      stacklevel=3)


def without(attributes: Mapping[str, Array], names: Iterable[str]) -> dict[str, Array]:
    """``attributes`` less ``names``."""
    skip = set(names)
    return {k: v for k, v in attributes.items() if k not in skip}
