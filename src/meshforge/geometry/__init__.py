"""Geometric measures of meshes (summary statistics now; normals, curvature, Laplacians, quality,
distances and the spatial index follow in later modules)."""

from .summary import GeometrySummary, geometry_summary

__all__ = ["GeometrySummary", "geometry_summary"]
