"""Shared test settings: the location of ../shared/meshes (tests using it skip when absent)."""

from pathlib import Path

import pytest

SHARED_MESHES = Path(__file__).resolve().parents[2] / "shared" / "meshes"


def shared_mesh(name: str) -> Path:
    """Path of a shared mesh; skips the calling test when ../shared/meshes is absent."""
    path = SHARED_MESHES / name
    if not path.exists():
        pytest.skip(f"{path} not present (../shared/meshes is optional)")
    return path
