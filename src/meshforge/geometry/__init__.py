"""Geometric measures and queries of meshes: normals, curvature, Laplacians, quality, distances,
features and the spatial index, one submodule each, imported on first access
(``mf.geometry.distance.surface_distance`` works right after ``import meshforge``)."""

from .._lazy import attach
from .summary import GeometrySummary, geometry_summary

SUBMODULES = ("curvature", "distance", "features", "laplacian", "normals", "quality", "spatial", "summary")

__all__ = ["GeometrySummary", "geometry_summary", *SUBMODULES]

__getattr__, __dir__ = attach(__name__, SUBMODULES)
