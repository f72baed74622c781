"""The settings record of :func:`meshforge.decimation.decimate`: its less common options, validated once."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from ..errors import ParameterError

DEFAULT_MAX_NORMAL_ANGLE = 90.0
"""Degrees: a surviving face may not turn by more (Garland & Heckbert 1997 reject flipped normals)."""
DEFAULT_BOUNDARY_WEIGHT = 1000.0
"""Weight of the perpendicular boundary planes (QSlim's default penalty, not the paper's: the
1997 paper names the planes and no weight)."""
FEATURE_MODES = ("lock", "slide")
"""Accepted values of ``features``: sharp edges locked, or collapsed only along themselves."""
NONMANIFOLD_MODES = ("keep", "refuse")
"""Accepted values of ``nonmanifold``: decimate around the defects and keep them, or raise."""
ENGINES = ("greedy", "passes")
"""Accepted values of ``engine``: the greedy heap, or passes of disjoint collapses."""


@dataclass(frozen=True)
class DecimationSettings:
    """The less common options of :func:`~meshforge.decimation.decimate` (the common ones —
    targets, ``max_error``, ``cost``, ``keep_boundary``, ``feature_angle`` — are its keywords).

    Each field is checked when the record is made (:class:`~meshforge.errors.ParameterError`
    naming the field, the value and what is accepted); the checks that need the mesh or the
    cost (attribute names, what decimation in parts supports) are made by ``decimate``.
    ``settings.replace(**changes)`` gives a copy with some fields changed.

    Fields
    ------
    max_normal_angle : float, default 90
        Degrees a surviving face may turn in one collapse (90: no flipped faces), in (0, 180];
        degenerate results are refused too.
    min_angle : float, optional
        Degrees in [0, 60]: refuse a collapse that leaves a triangle with a smaller angle (unless
        the neighbourhood was already worse).
    max_aspect : float, optional
        ≥ 1: refuse a collapse that leaves a triangle with a larger aspect ratio √3 l²_max / (4A)
        (unless the neighbourhood was already worse).
    max_valence : int, optional
        ≥ 3: refuse a collapse whose kept vertex would get more neighbours.
    features : {"lock", "slide"}, default "lock"
        What ``feature_angle``'s sharp edges do: ``"lock"``, never move; ``"slide"``, collapse
        only along themselves, like seams: a vertex on one sharp line moves along it, a vertex
        where the number of sharp edges is not 2 is a locked corner.
    quadric_attributes : sequence of str, optional
        Float vertex attributes (at most ``MAX_QUADRIC_ATTRIBUTES`` = 9 columns in all, e.g.
        ``("color", "uv")``) that join the position in the quadric: Garland & Heckbert's 1998
        quadric in R^n, n = 3 + columns, and the kept vertex takes their values at the
        minimiser.  Each attribute is scaled by ``attribute_weight`` × bounding-box diagonal /
        its range (the largest max − min over its columns).  QEM only.  ``()``: the R^n engine
        with no attribute (it equals the plain QEM).
    attribute_weight : float, default 1
        The attributes' weight in the quadric against the position (finite, > 0).
    corner_attributes : True or sequence of str, optional
        Corner attributes to carry (``True``: all numeric ones; e.g. ``("uv",)`` for per-corner
        UVs), respecting their seams: an edge whose two faces' values differ at either end, or a
        boundary edge, is a seam; a seam vertex is removed only along a seam edge onto the next
        vertex of its seam (PMP's feature rule), and stays on the input seam; a vertex with one
        or three or more seam edges is locked.  The values of the merged wedges are
        interpolated at the new position.  By default (None) corner attributes are dropped, as
        are those not named.
    area_weighted : bool, default False
        Weight each plane of the QEM by its triangle's area (Garland's thesis; the 1997 paper
        used unweighted planes).  Boundary planes are then weighted by the edge length².
    boundary_quadrics : bool, default True
        QEM: add a plane through each boundary edge, perpendicular to its face, weighted by
        ``boundary_weight``.
    boundary_weight : float, default 1000
        The weight of those planes (finite, ≥ 0; QSlim's default).
    record : bool, default False
        Record every collapse (for :class:`meshforge.progressive.ProgressiveMesh`) in
        ``result.records``.
    parts : int, optional
        ≥ 1: decimate in this many leaf parts (see ``docs/decimation.md``, *Large meshes*); by
        default ``ceil(F / PART_FACES)`` leaves for QEM runs on meshes of at least
        ``PARTS_MIN_FACES`` faces, else 1.
    threads : int, optional
        ≥ 1: threads for the parts (default: the number of CPUs).
    engine : {"greedy", "passes"}, default "greedy"
        ``"greedy"``: one collapse at a time from an indexed heap, cheapest first (in parts on
        large meshes); ``"passes"``: passes of endpoint-disjoint collapses under a cost bound,
        each pass in memory order (QEM only, one piece, without quality, valence, seam and
        recording options; see ``docs/decimation.md``, *Passes*).
    nonmanifold : {"keep", "refuse"}, default "keep"
        A mesh that is not an oriented manifold: ``"keep"`` cuts it there, decimates the rest
        and glues the cuts back (the output is non-manifold exactly where the input was);
        ``"refuse"`` raises the half-edge build's ``NonManifoldError``.
    """

    max_normal_angle: float = DEFAULT_MAX_NORMAL_ANGLE
    min_angle: float | None = None
    max_aspect: float | None = None
    max_valence: int | None = None
    features: str = "lock"
    quadric_attributes: tuple[str, ...] | None = None
    attribute_weight: float = 1.0
    corner_attributes: bool | tuple[str, ...] | None = None
    area_weighted: bool = False
    boundary_quadrics: bool = True
    boundary_weight: float = DEFAULT_BOUNDARY_WEIGHT
    record: bool = False
    parts: int | None = None
    threads: int | None = None
    nonmanifold: str = "keep"
    engine: str = "greedy"

    def __post_init__(self) -> None:
        def fix(name: str, value: object) -> None:  # frozen: normalise once
            object.__setattr__(self, name, value)

        fix("max_normal_angle", _number("max_normal_angle", self.max_normal_angle, low=0.0, high=180.0,
                                        low_open=True, what="in (0, 180] degrees"))
        if self.min_angle is not None:
            fix("min_angle", _number("min_angle", self.min_angle, low=0.0, high=60.0, what="in [0, 60] degrees"))
        if self.max_aspect is not None:
            fix("max_aspect", _number("max_aspect", self.max_aspect, low=1.0, what=">= 1"))
        if self.max_valence is not None:
            fix("max_valence", _integer("max_valence", self.max_valence, low=3))
        _choice("features", self.features, FEATURE_MODES)
        if self.quadric_attributes is not None:
            names = (self.quadric_attributes,) if isinstance(self.quadric_attributes, str) \
                else tuple(self.quadric_attributes)
            if not all(isinstance(n, str) for n in names):
                raise ParameterError(f"quadric_attributes must be attribute names, got {self.quadric_attributes!r}")
            if len(set(names)) != len(names):
                raise ParameterError(f"quadric attributes repeat a name: {names}")
            fix("quadric_attributes", names)
        fix("attribute_weight", _number("attribute_weight", self.attribute_weight, low=0.0, low_open=True,
                                        what="a finite number > 0"))
        corners = self.corner_attributes
        if corners is False:
            fix("corner_attributes", None)
        elif corners is not None and corners is not True:
            names = (corners,) if isinstance(corners, str) else tuple(corners)
            if not all(isinstance(n, str) for n in names):
                raise ParameterError(f"corner_attributes must be True or attribute names, got {corners!r}")
            fix("corner_attributes", names)
        for name in ("area_weighted", "boundary_quadrics", "record"):
            fix(name, bool(getattr(self, name)))
        fix("boundary_weight", _number("boundary_weight", self.boundary_weight, low=0.0, what="a finite number >= 0"))
        if self.parts is not None:
            fix("parts", _integer("parts", self.parts, low=1))
        if self.threads is not None:
            fix("threads", _integer("threads", self.threads, low=1))
        _choice("nonmanifold", self.nonmanifold, NONMANIFOLD_MODES)
        _choice("engine", self.engine, ENGINES)

    def replace(self, **changes: Any) -> DecimationSettings:
        """A copy with the given fields changed (checked as a new record)."""
        unknown = sorted(set(changes) - FIELDS)
        if unknown:
            raise TypeError(f"DecimationSettings has no field {', '.join(map(repr, unknown))}; "
                            f"its fields are {', '.join(sorted(FIELDS))}")
        return dataclasses.replace(self, **changes)


FIELDS = frozenset(field.name for field in dataclasses.fields(DecimationSettings))


def _number(name: str, value: Any, *, low: float | None = None, high: float | None = None, low_open: bool = False,
            what: str = "") -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number {what}, got {value!r}") from None
    if not math.isfinite(number) or (low is not None and (number < low or (low_open and number == low))) or \
            (high is not None and number > high):
        raise ParameterError(f"{name} must be {what}, got {value!r}")
    return number


def _integer(name: str, value: Any, *, low: int) -> int:
    try:
        number = int(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}") from None
    if number != value or number < low:
        raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    return number


def _choice(name: str, value: object, choices: tuple[str, ...]) -> None:
    if value not in choices:
        raise ParameterError(f"{name} must be one of {', '.join(map(repr, choices))}, got {value!r}")
