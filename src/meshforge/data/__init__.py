"""Small permissively licensed sample meshes shipped with meshforge (see ``SOURCES.md``).

>>> import meshforge as mf
>>> spot = mf.data.load("spot")          # 2,928 quads, closed, genus 0
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..mesh import Mesh

__all__ = ["load", "path", "names"]

_FILES = {
    "spot": "spot_quadrangulated.obj",
    "spot_control": "spot_control_mesh.obj",
    "chamfer_cube": "chamfer-cube.off",
    "hole_capsule": "hole_capsule.off",
    "multibody": "multibody.stl",
    "joined_tetrahedra": "joined_tetrahedra.obj",
}


def names() -> list[str]:
    """Names accepted by :func:`load` and :func:`path`."""
    return sorted(_FILES)


def path(name: str) -> Path:
    """Filesystem path of the bundled mesh ``name`` (:class:`~meshforge.errors.ParameterError` for another name)."""
    try:
        filename = _FILES[name]
    except KeyError:
        from ..errors import ParameterError

        raise ParameterError(f"name: no bundled mesh {name!r}; choose one of {', '.join(names())}") from None
    return Path(str(resources.files(__name__).joinpath(filename)))


def load(name: str) -> Mesh:
    """Load the bundled mesh ``name`` as a :class:`~meshforge.Mesh`."""
    from ..io import load as load_file

    return load_file(path(name))
