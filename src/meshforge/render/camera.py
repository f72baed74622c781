"""Cameras: named views, fitting a view to a mesh, and the projection onto the pixel grid.

A camera looks from ``eye`` at ``target`` with ``up`` pointing up on screen.  Its frame is
forward f = (target − eye)/|·|, right r = f × up/|·|, true up u = r × f; a point p has view
coordinates x = (p − eye)·r, y = (p − eye)·u and depth d = (p − eye)·f.  Perspective maps it to
normalised device coordinates x / (d tan(φ/2) a), y / (d tan(φ/2)) (φ the vertical field of
view, a = width / height); orthographic to x / (h a), y / h (h half the visible height).  Pixel
(column, row) covers [column, column + 1) × [row, row + 1) with row 0 at the top, as in an
image, so device (−1, 1) is the top-left corner of the image: the same convention as OpenGL's
viewport followed by a read-back flipped to image order, which keeps the software render and
the WebGL viewer pixel for pixel on one camera.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError

__all__ = ["Camera", "VIEWS", "PROJECTIONS", "view_direction", "fit_camera"]

PROJECTIONS = ("perspective", "orthographic")

# Direction from the target to the eye for each named view, with +y up (the convention of
# most scans and of OBJ files); ``up="z"`` rotates them so +z is up (CAD, STL).
VIEWS = {
    "front": (0.0, 0.0, 1.0),
    "back": (0.0, 0.0, -1.0),
    "right": (1.0, 0.0, 0.0),
    "left": (-1.0, 0.0, 0.0),
    "top": (0.0, 1.0, 0.0),
    "bottom": (0.0, -1.0, 0.0),
    "iso": (1.0, 0.8, 1.3),
    "iso-back": (-1.0, 0.8, -1.3),
}
_UP_AXES = {"y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}
_Y_TO_Z = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # +y -> +z, +z -> -y
FIT_MARGIN = 0.92
"""Share of the image's half-width or half-height that the fitted mesh fills at most."""


@dataclass(frozen=True)
class Camera:
    """A pinhole (perspective) or parallel (orthographic) camera.

    Parameters
    ----------
    eye, target, up : 3-vectors
        Where the camera is, what it looks at, and the direction shown upwards.
    fov : float
        Vertical field of view in degrees (perspective).
    projection : {"perspective", "orthographic"}
    height : float
        Visible height in length units at the target (orthographic).
    """

    eye: tuple[float, ...]
    target: tuple[float, ...]
    up: tuple[float, ...] = (0.0, 1.0, 0.0)
    fov: float = 30.0
    projection: str = "perspective"
    height: float = 2.0

    def __post_init__(self) -> None:
        for name in ("eye", "target", "up"):
            value = np.asarray(getattr(self, name), dtype=float)
            if value.shape != (3,) or not np.all(np.isfinite(value)):
                raise ParameterError(f"Camera {name} must be three finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))
        if self.projection not in PROJECTIONS:
            raise ParameterError(f"Camera projection must be one of {', '.join(PROJECTIONS)}, got {self.projection!r}")
        if not 0.0 < float(self.fov) < 180.0:
            raise ParameterError(f"Camera fov must be in (0, 180) degrees, got {self.fov!r}")
        if not float(self.height) > 0.0:
            raise ParameterError(f"Camera height must be > 0, got {self.height!r}")
        forward = np.subtract(self.target, self.eye)
        if np.linalg.norm(forward) == 0.0:
            raise ParameterError("Camera eye and target must differ")
        if np.linalg.norm(np.cross(forward, self.up)) <= 1e-12 * np.linalg.norm(forward) * np.linalg.norm(self.up):
            raise ParameterError(f"Camera up {self.up} must not be parallel to the viewing direction")

    def frame(self) -> np.ndarray:
        """(3, 3) rows: right r, true up u, forward f (orthonormal)."""
        forward = np.subtract(self.target, self.eye)
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, self.up)
        right /= np.linalg.norm(right)
        return np.stack([right, np.cross(right, forward), forward])

    def to_dict(self) -> dict[str, object]:
        return {"eye": list(self.eye), "target": list(self.target), "up": list(self.up), "fov": float(self.fov),
                "projection": self.projection, "height": float(self.height)}

    def project(self, points: np.ndarray, width: int, height: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Pixel coordinates, depth along the view axis and the depth that is affine on screen.

        Returns ``(column, row, depth, screen_depth)``: ``depth`` d is the distance along the
        forward axis; ``screen_depth`` is −1/d (perspective) or d (orthographic), which varies
        linearly across a projected triangle, so a z-buffer can interpolate it.  Points at or
        behind the eye of a perspective camera get NaN columns.
        """
        local = view_coordinates(points, self.eye, self.frame())
        x, y, depth = local[:, 0], local[:, 1], local[:, 2]
        aspect = width / height
        if self.projection == "perspective":
            scale = np.tan(np.radians(self.fov) / 2.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                inverse = np.where(depth > 0.0, 1.0 / depth, np.nan)
            ndc_x, ndc_y = x * inverse / (scale * aspect), y * inverse / scale
            screen_depth = -inverse
        else:
            half = self.height / 2.0
            ndc_x, ndc_y = x / (half * aspect), y / half
            screen_depth = depth
        return (ndc_x + 1.0) * (0.5 * width), (1.0 - ndc_y) * (0.5 * height), depth, screen_depth


def view_coordinates(points: ArrayLike, origin: ArrayLike, frame: ArrayLike) -> NDArray[np.float64]:
    """(N, 3) coordinates of ``points`` relative to ``origin`` along the rows of ``frame``."""
    from ._raster import to_view

    flat = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    out = np.empty_like(flat)
    to_view(flat, np.asarray(origin, dtype=float), np.ascontiguousarray(frame, dtype=float), out)
    return out


def view_direction(view: str, up: str = "y") -> tuple[np.ndarray, np.ndarray]:
    """Unit direction from the target to the eye of a named view, and the up vector."""
    if view not in VIEWS:
        raise ParameterError(f"view must be a Camera or one of {', '.join(VIEWS)}, got {view!r}")
    if up not in _UP_AXES:
        raise ParameterError(f"up must be one of {', '.join(_UP_AXES)}, got {up!r}")
    direction = np.array(VIEWS[view])
    up_vector = np.array(_UP_AXES["y"])
    if view in ("top", "bottom"):  # looking along the up axis: the screen's up is −z (top) or +z (bottom)
        up_vector = np.array([0.0, 0.0, -1.0 if view == "top" else 1.0])
    if up == "z":
        direction, up_vector = _Y_TO_Z @ direction, _Y_TO_Z @ up_vector
    return direction / np.linalg.norm(direction), up_vector


def fit_camera(points: np.ndarray, view: str = "iso", *, aspect: float = 4 / 3, up: str = "y",
               projection: str = "perspective", fov: float = 30.0) -> Camera:
    """The camera of a named view that shows all ``points``, centred, filling ``FIT_MARGIN`` of the frame.

    The target is the centre of the bounding box.  Orthographic: the visible height is the
    larger of the points' vertical extent and their horizontal extent over the aspect ratio.
    Perspective: the eye moves back along the view direction until every point lies inside the
    frustum, d ≥ z_i + max(|x_i| / (t a), |y_i| / t) with t = tan(φ/2)·margin, where (x_i, y_i)
    are the point's offsets across the view and z_i its offset towards the eye.
    """
    if projection not in PROJECTIONS:
        raise ParameterError(f"projection must be one of {', '.join(PROJECTIONS)}, got {projection!r}")
    points = np.ascontiguousarray(points, dtype=float).reshape(-1, 3)
    direction, up_vector = view_direction(view, up)
    if len(points) == 0:
        points = np.zeros((1, 3))
    low, high = points.min(axis=0), points.max(axis=0)
    target = 0.5 * (low + high)
    camera = Camera(eye=tuple(target + direction), target=tuple(target), up=tuple(up_vector), fov=fov,
                    projection=projection)
    right, true_up, _ = camera.frame()
    local = view_coordinates(points, target, np.stack([right, true_up, direction]))
    x, y, z = local[:, 0], local[:, 1], local[:, 2]
    extent = max(float(np.abs(x).max()) / aspect, float(np.abs(y).max()), 1e-12 * max(1.0, float(np.abs(target).max())))
    if projection == "orthographic":
        height = 2.0 * extent / FIT_MARGIN
        depth = float(np.abs(z).max()) + extent
        return replace(camera, eye=tuple(target + direction * (depth + height)), height=height)
    slope = np.tan(np.radians(fov) / 2.0) * FIT_MARGIN
    needed = z + np.maximum(np.abs(x) / (slope * aspect), np.abs(y) / slope)
    # the nearest point must stay in front of the eye even when it lies on the view axis
    distance = max(float(needed.max()), float(z.max()) + 0.1 * extent, extent / slope)
    return replace(camera, eye=tuple(target + direction * distance))
