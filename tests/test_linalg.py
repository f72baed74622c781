"""The shared sparse solvers: factorisation and CG against dense solves, singular systems, fallbacks."""

import numpy as np
import pytest
import scipy.sparse as sp

from meshforge import shapes
from meshforge.errors import ParameterError, SolverError
from meshforge.geometry.laplacian import laplacian, mass_matrix
from meshforge.linalg import SPDSolver, factorize


def fairing_system(t: float = 5.0):
    """M − t L of a sphere (symmetric positive definite) and a right-hand side."""
    mesh = shapes.icosphere(2)
    matrix = mass_matrix(mesh) - t * laplacian(mesh, "cotan", clamp=False)
    rhs = np.random.default_rng(0).normal(size=(mesh.n_vertices, 3))
    return sp.csr_array(matrix), rhs


@pytest.mark.parametrize("symmetric", [True, False])
def test_factorize_solves_like_a_dense_solve(symmetric):
    matrix, rhs = fairing_system()
    if not symmetric:
        matrix = sp.csr_array(matrix + sp.diags_array(np.linspace(0, 0.1, matrix.shape[0]), offsets=1,
                                                      shape=matrix.shape))
    x = factorize(matrix, symmetric=symmetric, what="test")(rhs)
    assert np.abs(x - np.linalg.solve(matrix.toarray(), rhs)).max() < 1e-10


def test_cg_and_direct_agree_and_cg_counts_its_steps():
    matrix, rhs = fairing_system()
    direct = SPDSolver(matrix, solver="direct").solve(rhs)
    cg = SPDSolver(matrix, solver="cg")
    assert np.abs(cg.solve(rhs) - direct).max() < 1e-8 * np.abs(direct).max()
    assert cg.method == "cg" and len(cg.iterations) == 1 and cg.iterations[0] > 0
    assert cg.solve(rhs, x0=direct) is not None and cg.iterations[-1] <= 2  # warm start from the answer


def test_auto_picks_direct_below_the_limit_and_cg_above():
    matrix, _ = fairing_system()
    assert SPDSolver(matrix).method == "direct"
    assert SPDSolver(matrix, direct_limit=10).method == "cg"
    assert SPDSolver(matrix, direct_limit=10, symmetric=False).method == "direct"


def test_cg_that_does_not_converge_falls_back_to_the_factorisation():
    matrix, rhs = fairing_system()
    solver = SPDSolver(matrix, solver="cg")
    solver._max_steps = 1
    x = solver.solve(rhs)
    assert solver.method == "direct" and np.abs(matrix @ x - rhs).max() < 1e-10


def test_singular_and_indefinite_systems_raise_solver_errors():
    singular = sp.csr_array(-laplacian(shapes.icosphere(1), "uniform"))  # constants in its kernel
    with pytest.raises(SolverError, match="singular"):
        factorize(sp.csr_array(np.zeros((3, 3))), symmetric=True, what="zeros")
    with pytest.raises(SolverError, match="positive definite"):
        SPDSolver(-singular - sp.eye_array(singular.shape[0]), solver="cg")
    with pytest.raises(ParameterError, match="unknown solver"):
        SPDSolver(singular, solver="lu")
