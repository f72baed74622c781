"""Mesh decimation by greedy edge collapse (quadric error, edge length, Melax, 1-ring distance).

>>> import meshforge as mf
>>> from meshforge.decimation import decimate
>>> coarse, result = decimate(mf.shapes.icosphere(4), ratio=0.1)
>>> result.reached, coarse.n_faces
(True, 512)

One engine (:mod:`._engine`, a single numba loop over the editable half-edge state of
:mod:`meshforge.editing`) with pluggable costs (:mod:`._costs`).  Formulas, defaults,
benchmarks and citations: ``docs/decimation.md``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ..editing import EditableMesh
from ..errors import DegenerateFaceError, NonManifoldError, ParameterError
from ..mesh import Mesh
from ._attributes import CarriedAttributes, check_quadric_attributes, seam_valence
from ._costs import (
    COST_QEM,
    COST_QEM_ATTRIBUTES,
    COST_RING,
    COSTS,
    MAX_QUADRIC_ATTRIBUTES,
)
from ._engine import (
    I_AREA_WEIGHTED,
    I_BOUNDARY_QUADRICS,
    I_COST,
    I_MAX_VALENCE,
    I_TARGET_FACES,
    I_TARGET_VERTICES,
    N_FLOAT_PARAMS,
    N_INT_PARAMS,
    P_BOUNDARY_WEIGHT,
    P_MAX_ASPECT,
    P_MAX_COST,
    P_MIN_ANGLE,
    P_MIN_COS,
    S_COLLAPSES,
    S_POPPED,
    S_REFUSED_NORMAL,
    S_REFUSED_QUALITY,
    S_REFUSED_TOPOLOGY,
    S_REFUSED_VALENCE,
    S_STATUS,
    STOP_MAX_ERROR,
    STOP_NAMES,
    STOP_TARGET,
    Engine,
)
from ._settings import (
    DEFAULT_BOUNDARY_WEIGHT,
    DEFAULT_MAX_NORMAL_ANGLE,
    ENGINES,
    FEATURE_MODES,
    NONMANIFOLD_MODES,
    DecimationSettings,
)
from ._settings import FIELDS as SETTINGS_FIELDS
from ._parts import (
    LEAF_SHARE,
    PART_FACES,
    PARTS_MIN_FACES,
    decimate_in_parts,
    parts_for,
    surviving_slots,
)
from ._passes import decimate_in_passes
from ._targets import check_triangles, face_target, sharp_edges
from ._vertex_removal import vertex_decimation

if TYPE_CHECKING:
    from ._engine import _Records

__all__ = ["COST_NAMES", "DEFAULT_MAX_NORMAL_ANGLE", "ENGINES", "FEATURE_MODES", "LEAF_SHARE", "MAX_QUADRIC_ATTRIBUTES",
           "NONMANIFOLD_MODES", "PARTS_MIN_FACES", "PART_FACES", "DecimationResult", "DecimationSettings", "decimate",
           "precompile_tour", "vertex_decimation"]

COST_NAMES = tuple(COSTS)
"""Accepted values of ``cost``: ``"qem"``, ``"length"``, ``"melax"``, ``"ring"``."""

@dataclass(frozen=True)
class DecimationResult:
    """What :func:`decimate` did.

    ``reached`` is True when the face target was met (or, with only ``max_error``, when the run
    stopped at the error bound); ``stop_reason`` is one of ``"target reached"``, ``"max_error
    reached"``, ``"no valid collapse left"``.  ``max_cost`` is the largest cost of a collapse
    done, and ``max_error`` its error in length units (QEM and ring: √cost; length and Melax:
    the cost itself).  The ``refused_*`` counts are candidates popped from the heap and
    refused by each check (a candidate may be refused several times).
    """

    cost: str
    faces_before: int
    faces_after: int
    vertices_before: int
    vertices_after: int
    target_faces: int
    reached: bool
    stop_reason: str
    collapses: int
    candidates_popped: int
    refused_topology: int
    refused_normal_flip: int
    refused_quality: int
    refused_valence: int
    max_cost: float
    max_error: float
    seconds: float
    parts: int = 1
    locked_cut_vertices: int = 0
    seam_corners: int = 0
    """Vertices locked because one, or three or more, seam (or sliding feature) edges meet there."""
    records: dict[str, NDArray[Any]] | None = field(default=None, repr=False, compare=False)
    """With ``record=True``: the collapse records as arrays (see :mod:`meshforge.progressive`)."""

    def to_dict(self) -> dict[str, Any]:
        out = asdict(self)
        out.pop("records")
        return out


def decimate(
    mesh: Mesh,
    *,
    target_faces: int | None = None,
    ratio: float | None = None,
    target_vertices: int | None = None,
    max_error: float | None = None,
    cost: str = "qem",
    keep_boundary: bool = False,
    feature_angle: float | None = None,
    settings: DecimationSettings | None = None,
    progress: Callable[[int], object] | None = None,
    **options: Any,
) -> tuple[Mesh, DecimationResult]:
    """Simplify a triangle mesh by greedy edge collapses, cheapest first.

    Each candidate collapse of an edge costs what the chosen ``cost`` says; the cheapest is
    checked (link condition, boundary rules, no face turning by more than
    ``max_normal_angle``) and applied, its neighbourhood re-costed, until a stop rule holds.
    M. Garland, P. Heckbert, "Surface Simplification Using Quadric Error Metrics", SIGGRAPH 97;
    S. Melax, "A Simple, Fast, and Effective Polygon Reduction Algorithm", Game Developer 1998.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh (boundaries, non-manifold spots allowed); not changed.
    target_faces : int, optional
        Stop when at most this many faces are left.
    ratio : float, optional
        ``target_faces = round(ratio × faces)``, 0 < ratio ≤ 1 (give one of the two).
    target_vertices : int, optional
        Stop when at most this many vertices are left (with a face target: whichever first).
    max_error : float, optional
        Stop before the first collapse whose error exceeds this (length units: QEM and ring
        compare √cost — for unweighted QEM an upper bound of the distance to every merged
        plane — length and Melax compare the cost).  Alone, it decimates as far as the bound
        allows; with a target, whichever comes first.
    cost : {"qem", "length", "melax", "ring"}, default "qem"
        Garland & Heckbert quadrics with optimal placement; edge length (midpoint); Melax's
        length × curvature factor (half-edge collapse); the 1-ring distance (centroid).
    keep_boundary : bool, default False
        Lock boundary vertices and edges: the boundary stays exactly where it is.
    feature_angle : float, optional
        Degrees in [0, 180]: the edges whose dihedral angle exceeds this are sharp features,
        treated as ``settings.features`` says (locked by default).
    settings : DecimationSettings, optional
        The less common options (:class:`DecimationSettings`: quality bounds, attributes,
        seams, boundary planes, recording, parts, non-manifold input).
    progress : callable, optional
        Called as ``progress(faces_now)`` about every 1 % of the work.
    **options
        Fields of :class:`DecimationSettings` given one by one (``decimate(mesh, ratio=0.1,
        min_angle=20)``): they replace those of ``settings``.

    Returns
    -------
    (Mesh, DecimationResult)
        The simplified mesh and what was done.  Numeric vertex attributes are interpolated at
        each new position (projected onto the collapsed edge; integer and boolean ones come
        from the nearer end), those of ``quadric_attributes`` come from the minimiser; face
        attributes of the surviving faces are kept; corner attributes as ``corner_attributes``
        says.  The progressive-mesh records hold positions only, no corner data.

    Raises
    ------
    NotTriangleMeshError
        For polygon faces (triangulate first).
    NonManifoldError
        (and subclasses) with ``nonmanifold="refuse"`` when the faces are not an oriented
        manifold; ``DegenerateFaceError`` for faces that repeat a vertex (run `meshforge repair`).
    ParameterError
        For bad parameters (a ``ValueError``); TypeError for an unknown keyword.
    """
    start = time.perf_counter()
    if not isinstance(mesh, Mesh):
        raise TypeError(f"decimate expects a meshforge Mesh, got {type(mesh).__name__}")
    plan = _plan(mesh, target_faces=target_faces, ratio=ratio, target_vertices=target_vertices, max_error=max_error,
                 cost=cost, feature_angle=feature_angle, settings=settings, options=options)
    s = plan.settings
    n_faces = mesh.n_faces
    work, origin, locked = _manifold_work_mesh(mesh, refuse=s.nonmanifold == "refuse")
    carried = CarriedAttributes.prepare(work, quadric_attributes=plan.quadric_attributes,
                                        attribute_weight=s.attribute_weight, corner_names=plan.corner_names)
    n_parts = plan.parts
    records = None
    source: NDArray[np.integer[Any]]  # the slot (of the work mesh) of each output vertex
    seam_corners = 0
    if s.engine == "passes":
        em = EditableMesh.from_mesh(carried.mesh)
        if keep_boundary:
            em.lock_boundary()
        if locked is not None:
            em.locked_vertex[locked] = True
        if feature_angle is not None and n_faces:
            em.locked_edge[sharp_edges(em, work, float(feature_angle))] = True
        stats, worst = decimate_in_passes(em, plan.fparams, plan.iparams, seam=locked)
        out, vertex_map, _ = em.compact()
        source = surviving_slots(vertex_map)
        out = carried.finish(out, source, None)
        if progress is not None:
            progress(out.n_faces)
    elif n_parts > 1:
        out, stats, worst, source = decimate_in_parts(carried.mesh, plan.fparams, plan.iparams, n_parts=n_parts,
                                                      keep_boundary=keep_boundary, locked=locked, threads=s.threads,
                                                      progress=progress)
    else:
        em = EditableMesh.from_mesh(carried.mesh)
        if keep_boundary:
            em.lock_boundary()
        if locked is not None:
            em.locked_vertex[locked] = True
        seam_edge = carried.seam_edges() if carried.corner_mode else None
        if feature_angle is not None and n_faces:
            sharp = sharp_edges(em, work, float(feature_angle))
            if s.features == "lock":
                em.locked_edge[sharp] = True
            else:
                seam_edge = sharp if seam_edge is None else seam_edge | sharp
        on_seam = None
        if seam_edge is not None:
            valence = seam_valence(em.state.he_to, seam_edge, em.vertex_slots)
            corners = (valence != 0) & (valence != 2)
            em.locked_vertex[corners] = True
            on_seam, seam_corners = valence > 0, int(np.count_nonzero(corners))
        engine = Engine(em, plan.fparams, plan.iparams, record=s.record, seam=locked,  # cut copies: like part seams
                        coords=carried.coords, seam_edge=seam_edge, on_seam=on_seam,
                        corner_nearest=carried.corner_nearest)
        engine.run(progress=progress)
        stats, worst, records = engine.stats, engine.max_cost, engine.records
        out, vertex_map, _ = em.compact()
        source = surviving_slots(vertex_map)
        out = carried.finish(out, source, engine.coords)
    if origin is not None:  # glue the cut copies back: the input's non-manifold spots come back as they were
        from ..repair import weld

        assert locked is not None  # the cut copies come with their origins
        out = weld(out, np.where(locked[source], origin[source], len(origin) + np.arange(out.n_vertices)))
    status = int(stats[S_STATUS])
    reached = status == STOP_TARGET or (status == STOP_MAX_ERROR and target_faces is None and ratio is None
                                        and target_vertices is None)
    result = DecimationResult(
        cost=cost,
        faces_before=n_faces, faces_after=out.n_faces,
        vertices_before=mesh.n_vertices, vertices_after=out.n_vertices,
        target_faces=plan.target, reached=bool(reached), stop_reason=STOP_NAMES[status],
        collapses=int(stats[S_COLLAPSES]), candidates_popped=int(stats[S_POPPED]),
        refused_topology=int(stats[S_REFUSED_TOPOLOGY]), refused_normal_flip=int(stats[S_REFUSED_NORMAL]),
        refused_quality=int(stats[S_REFUSED_QUALITY]), refused_valence=int(stats[S_REFUSED_VALENCE]),
        max_cost=worst, max_error=math.sqrt(worst) if plan.code in _SQUARED_COSTS else worst,
        seconds=time.perf_counter() - start, parts=n_parts,
        # (origin is given whenever locked is: the cut copies come with their origins)
        locked_cut_vertices=0 if locked is None else int(np.count_nonzero(
            np.bincount(origin) > 1)),  # type: ignore[arg-type]
        seam_corners=seam_corners,
        records=_records(records, work, origin) if s.record else None,
    )
    return out, result


_SQUARED_COSTS = (COST_QEM, COST_QEM_ATTRIBUTES, COST_RING)
"""Costs in squared length units: ``max_error`` is compared with √cost."""


@dataclass(frozen=True)
class _Plan:
    """A checked run of :func:`decimate`: its settings, face target, cost code, attribute names,
    the engine's parameter arrays and the number of leaf parts."""

    settings: DecimationSettings
    target: int
    code: int
    quadric_attributes: tuple[str, ...] | None
    corner_names: tuple[str, ...]
    fparams: NDArray[np.float64]
    iparams: NDArray[np.int64]
    parts: int


def _plan(mesh: Mesh, *, target_faces: int | None, ratio: float | None, target_vertices: int | None,
          max_error: float | None, cost: str, feature_angle: float | None, settings: DecimationSettings | None,
          options: dict[str, Any]) -> _Plan:
    """Every check of :func:`decimate`'s parameters (the settings record checks its own fields)."""
    if settings is None:
        settings = DecimationSettings(**_known(options))
    elif not isinstance(settings, DecimationSettings):
        raise ParameterError(f"settings must be a DecimationSettings, got {type(settings).__name__}")
    elif options:
        settings = settings.replace(**options)
    if cost not in COSTS:
        raise ParameterError(f"cost must be one of {', '.join(COST_NAMES)}, got {cost!r}")
    if target_faces is not None and ratio is not None:
        raise ParameterError("give target_faces or ratio, not both")
    if target_faces is None and ratio is None and max_error is None and target_vertices is None:
        raise ParameterError("give target_faces, ratio, target_vertices or max_error")
    if target_vertices is not None and int(target_vertices) < 0:
        raise ParameterError(f"target_vertices must be >= 0, got {target_vertices}")
    if feature_angle is not None and not 0.0 <= float(feature_angle) <= 180.0:
        raise ParameterError(f"feature_angle must be in [0, 180] degrees, got {feature_angle}")
    check_triangles(mesh, "decimation")
    target = face_target(mesh.n_faces, target_faces=target_faces, ratio=ratio, max_error=max_error,
                         max_normal_angle=settings.max_normal_angle)
    corner_names = _corner_names(mesh, settings.corner_attributes)
    quadric_attributes = settings.quadric_attributes
    if quadric_attributes is not None:
        if cost != "qem":
            raise ParameterError(f"quadric_attributes need cost='qem', got {cost!r}")
        check_quadric_attributes(mesh, quadric_attributes)
    code = COSTS[cost] if quadric_attributes is None else COST_QEM_ATTRIBUTES
    fparams, iparams = _parameters(code=code, target=target, target_vertices=target_vertices, max_error=max_error,
                                   settings=settings)
    if settings.engine == "passes":
        _check_passes(settings, cost=cost, corner_names=corner_names, n_faces=mesh.n_faces)
        return _Plan(settings, target, code, quadric_attributes, corner_names, fparams, iparams, 1)
    parts = parts_for(mesh, cost=cost, parts=settings.parts, record=settings.record, feature_angle=feature_angle,
                      target_vertices=target_vertices, target=target,
                      attributes=quadric_attributes is not None or bool(corner_names and mesh.n_faces))
    return _Plan(settings, target, code, quadric_attributes, corner_names, fparams, iparams, parts)


def _check_passes(settings: DecimationSettings, *, cost: str, corner_names: tuple[str, ...], n_faces: int) -> None:
    """What ``engine="passes"`` supports: QEM, one piece, no quality, valence, seam or record options."""
    unsupported = [name for name, used in (
        ("cost", cost != "qem"), ("quadric_attributes", settings.quadric_attributes is not None),
        ("corner_attributes", bool(corner_names and n_faces)), ("features='slide'", settings.features == "slide"),
        ("min_angle", settings.min_angle is not None), ("max_aspect", settings.max_aspect is not None),
        ("max_valence", settings.max_valence is not None), ("record", settings.record),
        ("parts", settings.parts is not None and settings.parts > 1)) if used]
    if unsupported:
        raise ParameterError(f"engine='passes' supports cost='qem' without quadric_attributes, corner_attributes, "
                             f"features='slide', min_angle, max_aspect, max_valence, record or parts > 1; "
                             f"got {', '.join(unsupported)} (use engine='greedy')")


def _known(options: dict[str, Any]) -> dict[str, Any]:
    """``options`` if every name is a field of DecimationSettings (TypeError naming the others)."""
    unknown = sorted(set(options) - SETTINGS_FIELDS)
    if unknown:
        raise TypeError(f"decimate() got unexpected keyword arguments {', '.join(map(repr, unknown))}; "
                        f"DecimationSettings fields: {', '.join(sorted(SETTINGS_FIELDS))}")
    return options


def _records(records: _Records | None, work: Mesh, origin: NDArray[Any] | None) -> dict[str, NDArray[Any]]:
    """The engine's collapse records, in the work mesh's numbering; for a cut input with the cut
    (``vertex_origin``, ``cut_faces``) that :class:`meshforge.progressive.ProgressiveMesh` welds back."""
    assert records is not None  # a recording run has one engine (no parts)
    out = records.result()
    if origin is not None:
        out.update(vertex_origin=np.asarray(origin, np.int32), cut_faces=np.asarray(work.triangles, np.int32))
    return out


def _parameters(*, code: int, target: int, target_vertices: int | None, max_error: float | None,
                settings: DecimationSettings) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """The engine's float and integer parameter arrays."""
    fparams = np.zeros(N_FLOAT_PARAMS)
    fparams[P_MIN_COS] = math.cos(math.radians(settings.max_normal_angle))
    if max_error is None:
        fparams[P_MAX_COST] = np.inf
    else:
        # A bound past 1e150 is no bound; squaring it would overflow.
        fparams[P_MAX_COST] = min(float(max_error), 1e150) ** 2 if code in _SQUARED_COSTS else float(max_error)
    fparams[P_MIN_ANGLE] = math.radians(settings.min_angle) if settings.min_angle is not None else 0.0
    fparams[P_MAX_ASPECT] = settings.max_aspect if settings.max_aspect is not None else np.inf
    fparams[P_BOUNDARY_WEIGHT] = settings.boundary_weight
    iparams = np.zeros(N_INT_PARAMS, np.int64)
    iparams[I_COST] = code
    iparams[I_TARGET_FACES] = target
    iparams[I_TARGET_VERTICES] = int(target_vertices) if target_vertices is not None else -1
    iparams[I_MAX_VALENCE] = settings.max_valence if settings.max_valence is not None else 0
    iparams[I_AREA_WEIGHTED] = int(settings.area_weighted)
    iparams[I_BOUNDARY_QUADRICS] = int(settings.boundary_quadrics)
    return fparams, iparams


def _corner_names(mesh: Mesh, corner_attributes: bool | Sequence[str] | None) -> tuple[str, ...]:
    """The names of the corner attributes to carry (ValueError for unknown or non-numeric ones)."""
    if corner_attributes is None or corner_attributes is False:
        return ()
    if corner_attributes is True:
        return tuple(k for k, v in mesh.corner_attributes.items() if np.asarray(v).dtype.kind in "biuf")
    names = (corner_attributes,) if isinstance(corner_attributes, str) else tuple(corner_attributes)
    for name in names:
        if name not in mesh.corner_attributes:
            raise ParameterError(f"corner attribute {name!r} is not in the mesh; it has {sorted(mesh.corner_attributes)}")
        if np.asarray(mesh.corner_attributes[name]).dtype.kind not in "biuf":
            raise ParameterError(f"corner attribute {name!r} is not numeric ({mesh.corner_attributes[name].dtype})")
    return names


def _manifold_work_mesh(mesh: Mesh, *, refuse: bool) -> tuple[Mesh, NDArray[Any] | None, NDArray[np.bool_] | None]:
    """(work mesh, origin, locked): ``mesh`` itself when it is an oriented manifold (origin and
    locked None); else (unless ``refuse``) ``mesh`` cut along its non-manifold and inconsistent
    edges and vertices (:func:`meshforge.repair.split_nonmanifold`), the origin of each of its
    vertices, and its copied vertices, to be locked."""
    try:
        _ = mesh.halfedges  # the check (cached on the mesh for the engine)
        return mesh, None, None
    except DegenerateFaceError:
        raise
    except NonManifoldError:
        if refuse:
            raise
    from ..repair import (
        split_nonmanifold,  # repair's cut is decimation's way around non-manifold spots
    )

    work, split = split_nonmanifold(mesh)
    origin = np.asarray(split.vertex_origin)
    locked = np.bincount(origin, minlength=mesh.n_vertices)[origin] > 1
    return work, origin, locked


def precompile_tour() -> None:
    """Run every compiled variant of the engine once on a tiny mesh (for ``meshforge precompile``):
    each cost's plain engine and its engine with seams (quality bounds, corner records, sliding
    features), the attribute quadric's two, the parts, pass-engine, cut-input and recording paths."""
    from ..shapes import grid

    for name in COST_NAMES:
        decimate(grid(4, 4), ratio=0.5, cost=name, max_valence=12, record=True)  # the plain engine
        decimate(grid(4, 4), ratio=0.5, cost=name, min_angle=1.0, max_aspect=50.0)  # the engine with seams
    decimate(grid(8, 8), ratio=0.25, parts=2)
    decimate(grid(8, 8), ratio=0.25, engine="passes")
    from .. import data

    decimate(data.load("joined_tetrahedra"), ratio=0.5)  # a cut input (non-manifold edges)
    mesh = grid(6, 6)
    corners = mesh.vertices[mesh.triangles].reshape(-1, 3)
    chart = np.repeat(mesh.vertices[mesh.triangles].mean(axis=1)[:, 0] > 0.5, 3)
    mesh = mesh.copy_with(vertex_attributes={"color": mesh.vertices.copy()},
                          corner_attributes={"uv": corners[:, :2] + chart[:, None], "chart": chart})
    decimate(mesh, ratio=0.3, quadric_attributes=("color",))
    decimate(mesh, ratio=0.3, quadric_attributes=("color",), corner_attributes=True, feature_angle=30.0,
             features="slide")
