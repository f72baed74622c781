"""Laplacian surface editing: :func:`laplacian_edit` and the reusable :class:`Deformer`."""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any, NoReturn
from dataclasses import asdict, dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ..errors import ParameterError, check_real
from ..geometry.laplacian import WEIGHTS
from ..mesh import Mesh
from ._arap import ENERGIES, ArapSystem
from ._constraints import Constraints, handle_arrays, handle_positions
from ._linear import LeastSquares, delta_operator, similarity_operator

__all__ = ["METHODS", "CONSTRAINTS", "DeformationReport", "Deformer", "laplacian_edit"]

METHODS = ("lse", "naive", "arap")
"""``"lse"``: Sorkine et al. 2004's implicit similarity transforms; ``"naive"``: δ kept as is;
``"arap"``: Sorkine & Alexa 2007."""
CONSTRAINTS = ("hard", "soft")


@dataclass(frozen=True)
class DeformationReport:
    """What one deformation did (returned with the mesh when ``return_report=True``)."""

    method: str
    constraint: str
    moved_vertices: int
    """Vertices solved for (inside the region, not held by a hard constraint)."""
    handles: int
    anchors: int
    iterations: int
    """ARAP: global steps done (0 for the linear methods, which solve once)."""
    energies: tuple[float, ...] = ()
    """ARAP: the energy (plus the soft-constraint term) after each local step, non-increasing."""
    handle_error: float = 0.0
    """Largest distance of a handle vertex from its target (0 with hard constraints)."""
    factorizations: int = 0
    """Sparse factorisations the :class:`Deformer` has made so far (1 after any number of solves)."""
    seconds: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        record = asdict(self)
        record["energies"] = list(self.energies)
        return record


class Deformer:
    """A deformation problem factorised once for a set of handle and anchor vertices, solved per handle position.

    Interactive editing moves the same handles again and again: the sparse system of every
    method depends only on the mesh, the weights and which vertices are constrained, so it is
    factorised here, once; :meth:`deform` then costs back-substitutions.  ARAP's first solve
    starts from the harmonic edit (identity rotations); every later one warm-starts from the
    previous answer: its first global step uses the previous rotations (the previous frame plus
    the Poisson response to the handles' displacement, one back-substitution), from the third
    solve on extrapolated along the drag (b_k + α (b_k − b_{k−1})); the Anderson-accelerated
    iterations then stop at the relative energy ``tolerance``.  Parameters as
    :func:`laplacian_edit`, with ``handles`` the vertex ids only (a mapping's positions are
    ignored).

    Attributes
    ----------
    handles : (H,) int64 array
        The handle vertices, in the order :meth:`deform` expects their positions.
    factorizations : int
        How many sparse factorisations this object made (1 for all its solves).
    unknown : (U,) int64 array
        The vertices solved for.
    """

    def __init__(self, mesh: Mesh, *, handles: Any, anchors: Any = None, region: Any = None, method: str = "lse",
                 weights: str = "cotan", constraint: str = "hard", omega: float = 1.0,
                 energy: str | None = None, iterations: int = 10, tolerance: float = 1e-6,
                 anderson: int = 5) -> None:
        if method not in METHODS:
            raise ParameterError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
        if constraint not in CONSTRAINTS:
            raise ParameterError(f"unknown constraint {constraint!r}; choose 'hard' or 'soft'")
        if weights not in WEIGHTS:
            raise ParameterError(f"unknown weights {weights!r}; choose one of {', '.join(WEIGHTS)}")
        if energy is None:   # libigl's default rule: spokes and rims where they exist
            energy = "spokes-and-rims" if weights == "cotan" and mesh.is_triangle_mesh else "spokes"
        if energy not in ENERGIES:
            raise ParameterError(f"unknown energy {energy!r}; choose one of {', '.join(ENERGIES)}")
        self.iterations = _check_iterations(iterations)
        self.tolerance = check_real("tolerance", tolerance, minimum=0.0)
        self.anderson = _check_iterations(anderson, "anderson")
        self.omega = check_real("omega", omega, minimum=0.0, exclusive=True, maximum=1e150)
        self.mesh, self.method, self.constraint, self.weights, self.energy = mesh, method, constraint, weights, energy
        self.handles, _ = handle_arrays(mesh, handles)
        if not len(self.handles):
            raise ParameterError("handles: give at least one handle vertex")
        laplacian, degree = delta_operator(mesh, weights)
        c = self.constraints = Constraints(mesh, self.handles, anchors, region, constraint=constraint, degree=degree)
        c.check_determined(mesh, similarity=method == "lse", what=f"method {method!r}")
        self.unknown = c.unknown
        soft = np.searchsorted(c.unknown, c.soft)        # the soft vertices among the unknowns
        self.factorizations = 0
        self._system: LeastSquares | ArapSystem
        self._previous_rhs: NDArray[np.float64] | None = None       # ARAP: b(R) of the last two solves …
        self._before_rhs: NDArray[np.float64] | None = None
        self._previous_positions = self._before_positions = np.zeros((len(self.handles), 3))  # … and their handles
        self._anderson: _Anderson | None = None
        if not len(c.unknown):
            return
        rest = np.asarray(mesh.vertices, dtype=np.float64)
        what = f"Laplacian editing ({method})"
        if method == "naive":
            self._system = LeastSquares(laplacian, laplacian @ rest, c.unknown, c.known, soft, self.omega, what=what)
        elif method == "lse":
            deltas = laplacian @ rest
            similarity, degenerate = similarity_operator(laplacian, rest, deltas)
            matrix = sp.csr_array(sp.kron(laplacian, sp.eye_array(3), format="csr") - similarity)
            rhs = np.where(degenerate[:, None], deltas, 0.0).reshape(-1, 1)   # a 1-ring on a line keeps its δ
            self._system = LeastSquares(matrix, rhs, _coordinates(c.unknown), _coordinates(c.known),
                                        _coordinates(soft), self.omega, what=what)
        else:
            self._system = ArapSystem(mesh, weights, energy, c.unknown, c.known, soft, self.omega)
        self.factorizations = 1

    def deform(self, positions: Any, *, iterations: int | None = None, return_report: bool = False,
               callback: Callable[[int], object] | None = None) -> Mesh | tuple[Mesh, DeformationReport]:
        """The mesh with the handles at ``positions`` ((H, 3) in the order of :attr:`handles`, or a
        mapping {vertex: position}); ``iterations`` overrides the ARAP iteration count for this
        solve; ``callback(i)`` is called after ARAP iteration i."""
        started = time.perf_counter()
        positions = handle_positions(positions, self.handles)
        iterations = self.iterations if iterations is None else _check_iterations(iterations)
        c = self.constraints
        x = np.array(self.mesh.vertices, dtype=np.float64)
        known = c.known_positions(positions)
        soft_targets = c.soft_targets(positions)
        x[c.known] = known
        energies: list[float] = []
        steps = 0
        if len(c.unknown) and self.method == "arap":
            x, energies, steps = self._arap(x, known, soft_targets, positions, iterations, callback)
        elif len(c.unknown):
            linear = self._system
            assert isinstance(linear, LeastSquares)
            if self.method == "naive":
                x[c.unknown] = linear.solve(known, soft_targets)
            else:
                flat = linear.solve(known.reshape(-1, 1), soft_targets.reshape(-1, 1))
                x[c.unknown] = flat.reshape(-1, 3)
        result = self.mesh.moved(x)
        if not return_report:
            return result
        report = DeformationReport(
            method=self.method, constraint=self.constraint, moved_vertices=len(c.unknown),
            handles=len(self.handles), anchors=len(c.anchors), iterations=steps, energies=tuple(energies),
            handle_error=float(np.linalg.norm(x[self.handles] - positions, axis=1).max()),
            factorizations=self.factorizations, seconds=time.perf_counter() - started,
            details={"weights": self.weights, "omega": self.omega,
                     **({"energy": self.energy, "tolerance": self.tolerance} if self.method == "arap" else {})})
        return result, report

    def _predicted_rhs(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        """The right-hand side b of the first global step of a solve for handle ``positions``.

        First solve: identity rotations (b = K V, the harmonic edit).  Next solve: the previous
        answer's rotations b_k.  From the third on, b_k + α (b_k − b_{k−1}), the rotations
        extrapolated along the drag, with α = ⟨p − p_k, p_k − p_{k−1}⟩ / ‖p_k − p_{k−1}‖² the
        part of the new handle displacement that continues the last one (clipped to [0, 1]):
        a handle moving on steadily starts with its rotations turned on as they were turning.
        """
        if self._previous_rhs is None:
            return self._arap_system.rest_rhs
        if self._before_rhs is None:
            return self._previous_rhs
        last = (self._previous_positions - self._before_positions).ravel()
        new = (positions - self._previous_positions).ravel()
        norm2 = float(last @ last)
        alpha = min(max(float(new @ last) / norm2, 0.0), 1.0) if norm2 > 0.0 else 0.0
        if alpha == 0.0:
            return self._previous_rhs
        predicted: NDArray[np.float64] = self._previous_rhs + alpha * (self._previous_rhs - self._before_rhs)
        return predicted

    @property
    def _arap_system(self) -> ArapSystem:
        assert isinstance(self._system, ArapSystem)
        return self._system

    def _remember(self, positions: NDArray[np.float64]) -> None:
        """Keep the last two solves' handle positions and right-hand sides b(R) for the next start."""
        self._before_rhs, self._before_positions = self._previous_rhs, self._previous_positions
        self._previous_rhs, self._previous_positions = self._arap_system.rhs.copy(), positions.copy()

    def _arap(self, x: NDArray[np.float64], known: NDArray[np.float64], soft_targets: NDArray[np.float64],
              positions: NDArray[np.float64], iterations: int, callback: Callable[[int], object] | None
              ) -> tuple[NDArray[np.float64], list[float], int]:
        """Local/global iterations from a first global step with the identity rotations (the harmonic
        edit: the first solve) or with the previous solve's rotations (the previous frame plus the
        Poisson response to the new handle positions: every later solve); stop after ``iterations``
        or at the relative energy test of :func:`_converged`."""
        system, c = self._arap_system, self.constraints
        known_term, soft_term = system.constant_terms(known, soft_targets)
        start = self._predicted_rhs(positions)
        unknown = c.unknown

        def energy() -> float:
            value = system.local_step(x)
            if len(c.soft):
                value += system.omega2 * float(np.sum((x[c.soft] - soft_targets) ** 2))
            return float(value)

        x[unknown] = system.global_step(start, known_term, soft_term)
        energies = [energy()]
        if not iterations:
            self._remember(positions)
            return x, energies, 0
        accepted = x[unknown].copy()
        image = system.global_step(system.rhs, known_term, soft_term)     # G(accepted): one plain iteration
        if self._anderson is None:
            self._anderson = _Anderson(self.anderson, accepted.size)
        anderson = self._anderson
        anderson.new_map()
        window = self.anderson + 1     # accelerated energies fall unevenly: test their mean fall over a window
        steps = 0
        residual = image - accepted
        for steps in range(1, iterations + 1):
            candidate = anderson.extrapolate(image.ravel(), residual.ravel())
            if candidate is not None:
                candidate = candidate.reshape(-1, 3)
                x[unknown] = candidate
                value = energy()
                if not value < energies[-1]:   # the extrapolation did not lower E: forget it, take the plain step
                    anderson.reset()
                    candidate = None
            if candidate is None:
                x[unknown] = candidate = image
                value = energy()
            energies.append(value)
            if callback is not None:
                callback(steps)
            if steps == iterations or _converged(energies, self.tolerance, window):
                break
            accepted = candidate          # x[unknown] (fresh arrays, never written to again)
            image = system.global_step(system.rhs, known_term, soft_term)
            residual = image - accepted
            anderson.record(image.ravel(), residual.ravel())
        self._remember(positions)
        return x, energies, steps


def laplacian_edit(mesh: Mesh, *, handles: dict[Any, Any], anchors: Any = None, region: Any = None, method: str = "lse",
                   weights: str = "cotan", constraint: str = "hard", omega: float = 1.0,
                   energy: str | None = None, iterations: int = 10, tolerance: float = 1e-6, anderson: int = 5,
                   return_report: bool = False, callback: Callable[[int], object] | None = None
                   ) -> Mesh | tuple[Mesh, DeformationReport]:
    """Move handle vertices to new positions and let the surface follow, keeping its local detail.

    The detail is the Laplacian (differential) coordinate δ_i = (L V)_i = Σ_j w_ij (v_j − v_i) /
    Σ_j w_ij.  ``method``:

    - ``"naive"``: min Σ_i ‖L(V')_i − δ_i‖² + ω² Σ_{c∈C} ‖v'_c − u_c‖²; invariant to translation
      only (rotated or scaled handles leave δ unrotated, unscaled);
    - ``"lse"``: min Σ_i ‖T_i(V') δ_i − L(V')_i‖² + ω² Σ_{c∈C} ‖v'_c − u_c‖², T_i = s I + [h]×
      the linearised similarity that best maps vertex i's closed 1-ring from V to V' (linear in
      V'): one sparse least-squares system in the 3n coordinates, x, y and z coupled;
      invariant to translation, uniform scale and (to first order) rotation;
    - ``"arap"``: min Σ_i Σ_j w_ij ‖(v'_i − v'_j) − R_i (v_i − v_j)‖² over positions and per-vertex
      rotations, by local (SVD) and global (one factorised Poisson system) steps, Anderson-accelerated.

    With ``constraint="hard"`` the handles land exactly on their targets and the anchors stay;
    ``"soft"`` is the weighted term above (ω = 1 is the 2004 paper's energy).

    References: O. Sorkine, D. Cohen-Or, Y. Lipman, M. Alexa, C. Rössl, H.-P. Seidel, "Laplacian
    Surface Editing", Symposium on Geometry Processing 2004; O. Sorkine, M. Alexa,
    "As-Rigid-As-Possible Surface Modeling", Symposium on Geometry Processing 2007; I. Chao,
    U. Pinkall, P. Sanan, P. Schröder, "A Simple Geometric Model for Elastic Deformations",
    SIGGRAPH 2010 (the spokes-and-rims energy); Y. Peng, B. Deng, J. Zhang, F. Geng, W. Qin, L. Liu,
    "Anderson Acceleration for Geometry Optimization and Physics Simulation", SIGGRAPH 2018.

    Parameters
    ----------
    mesh : Mesh
        Triangles for cotan weights; any polygon mesh with ``weights="uniform"``.
    handles : dict {vertex: (x, y, z)}
        The vertices to move and where to.
    anchors : vertex indices or (V,) bool mask, optional
        Vertices that stay where they are.
    region : vertex indices or (V,) bool mask, optional
        The region of interest: only these vertices (and the handles) move, all others are held
        (see :func:`region_of_interest` for rings or a distance around the handles).  Default:
        the whole mesh.
    method : {"lse", "naive", "arap"}, default "lse"
    weights : {"cotan", "uniform", "inverse-length", "gaussian"}, default "cotan"
        Edge weights of L (cotan clamped and made non-negative for δ; raw for ARAP, as libigl).
    constraint : {"hard", "soft"}, default "hard"
    omega : float, default 1.0
        ω of the soft constraints.
    energy : {"spokes-and-rims", "spokes"}, optional
        ARAP only: the rotation of vertex i fits its spokes (Sorkine & Alexa 2007) or also the
        rims of its triangles (Chao et al. 2010).  Default as libigl: spokes and rims with cotan
        weights on a triangle mesh, spokes otherwise.
    iterations : int, default 10
        ARAP only: at most this many local/global iterations (libigl's default).
    tolerance : float, default 1e-6
        ARAP only: stop when the energy falls by less than this fraction of it per iteration, on
        average over the last w = ``anderson`` + 1 iterations, (E_{k−w} − E_k) ≤ w · tolerance ·
        E_{k−w}, tested from the min(w, 3)-th iteration on; 0 runs until it stops falling.
    anderson : int, default 5
        ARAP only: Anderson acceleration of the local/global iterations over this many past
        iterates (Peng et al. 2018), kept only where it lowers the energy; 0 gives Sorkine &
        Alexa's plain iterations.
    return_report : bool, default False
        Also return a :class:`DeformationReport`.
    callback : callable, optional
        ``callback(i)`` after ARAP iteration i (progress bars).

    Returns
    -------
    Mesh, or (Mesh, DeformationReport) with ``return_report=True``
        A new mesh with the same faces; normal attributes are dropped (they no longer fit).

    Examples
    --------
    >>> from meshforge import shapes
    >>> bar = shapes.cylinder(n_along=10)
    >>> z = bar.vertices[:, 2]                                  # the tube spans z = 0 … 2
    >>> top = {int(v): bar.vertices[v] + (0.5, 0, 0) for v in (z > 1.99).nonzero()[0]}
    >>> bent = laplacian_edit(bar, handles=top, anchors=z < 0.01, method="arap")
    >>> bool(abs(bent.vertices[z > 1.99, 0] - bar.vertices[z > 1.99, 0] - 0.5).max() < 1e-12)
    True
    """
    handle_ids, positions = handle_arrays(mesh, handles if isinstance(handles, dict) else _no_mapping(handles))
    deformer = Deformer(mesh, handles=handle_ids, anchors=anchors, region=region, method=method, weights=weights,
                        constraint=constraint, omega=omega, energy=energy, iterations=iterations,
                        tolerance=tolerance, anderson=anderson)
    return deformer.deform(positions, return_report=return_report, callback=callback)


def _no_mapping(handles: object) -> NoReturn:
    raise ParameterError(f"handles must be a mapping {{vertex: (x, y, z)}}, got {type(handles).__name__}")


_MINIMUM_FALLS = 3
"""The relative energy test waits for this many falls (or the whole window, if shorter)."""


def _converged(energies: list[float], tolerance: float, window: int) -> bool:
    """The relative energy test: E fell by at most ``tolerance`` × E per iteration, on average over the
    last ``window`` iterations (all of them while there are fewer), (E_{k−w} − E_k) ≤ w · tolerance ·
    E_{k−w}; with ``window`` 1 the plain test (E_{k−1} − E_k) ≤ tolerance · E_{k−1}.  Not before
    min(``window``, 3) falls: a warm start (a Deformer dragged) begins near the answer, where a first
    small fall says little about the slow modes left (one fall stopped drag frames 1e-4 to 4e-4 of
    the diagonal from the answer on bunny.obj, 3–10x farther than the cold solve that preceded them)."""
    falls = len(energies) - 1
    if falls < min(window, _MINIMUM_FALLS):
        return False
    w = min(window, falls)
    return energies[-1 - w] - energies[-1] <= w * tolerance * energies[-1 - w]


def _check_iterations(iterations: Any, name: str = "iterations") -> int:
    try:
        whole = not isinstance(iterations, bool) and int(iterations) == iterations
    except (TypeError, ValueError, OverflowError):
        whole = False
    if not whole or iterations < 0:
        raise ParameterError(f"{name} must be a non-negative integer, got {iterations!r}")
    return int(iterations)


def _coordinates(vertices: ArrayLike) -> NDArray[np.int64]:
    """The interleaved coordinate indices 3v, 3v+1, 3v+2 of ``vertices``."""
    return (3 * np.asarray(vertices, dtype=np.int64)[:, None] + np.arange(3)).ravel()




class _Anderson:
    """Anderson acceleration of the fixed-point map x ↦ G(x) (one ARAP local + global step), as Peng et
    al. 2018 apply it to local/global solvers: from the last m + 1 images g_j = G(x_j)
    and residuals f_j = g_j − x_j, the next iterate is g_k − Σ θ_j Δg_j with θ minimising
    ‖f_k − Σ θ_j Δf_j‖ (Δ: differences of consecutive entries).  The caller keeps it only where it
    lowers the energy, so the accepted energies never increase."""

    def __init__(self, window: int, size: int):
        self.window = window
        self._df = np.empty((window, size)) if window else np.empty((0, size))
        self._dg = np.empty_like(self._df)
        self._gram = np.zeros((window, window))      # ⟨Δf_a, Δf_b⟩, updated one row per record
        self._count = 0
        self._last: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def reset(self) -> None:
        self._count = 0
        self._last = None

    def new_map(self) -> None:
        """Keep the stored differences but not the last pair: the map changed by a constant only."""
        self._last = None

    def record(self, image: NDArray[np.float64], residual: NDArray[np.float64]) -> None:
        """Store the differences to the previous (image, residual) pair."""
        if not self.window:
            return
        if self._last is not None:
            slot = self._count % self.window
            np.subtract(image, self._last[0], out=self._dg[slot])
            np.subtract(residual, self._last[1], out=self._df[slot])
            self._count += 1
            m = min(self._count, self.window)
            row = self._df[:m] @ self._df[slot]
            self._gram[slot, :m] = row
            self._gram[:m, slot] = row
        self._last = (image.copy(), residual.copy())

    def extrapolate(self, image: NDArray[np.float64], residual: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """The accelerated iterate, or None without a history."""
        if not self.window:
            return None
        if self._last is None:          # the first pair after a reset: start the history
            self._last = (image.copy(), residual.copy())
        m = min(self._count, self.window)
        if m == 0:
            return None
        gram = self._gram[:m, :m].copy()
        scale = float(np.trace(gram)) / m
        if not scale > 0.0:
            return None
        gram[np.diag_indices(m)] += 1e-10 * scale
        try:
            theta = np.linalg.solve(gram, self._df[:m] @ residual)
        except np.linalg.LinAlgError:
            return None
        return image - theta @ self._dg[:m]
