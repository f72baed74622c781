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


def random_spd(n: int, seed: int) -> sp.csr_array:
    """A sparse random SPD matrix: BᵀB + I for a sparse random B (a few entries per row)."""
    rng = np.random.default_rng(seed)
    b = sp.random_array((n, n), density=4.0 / n, random_state=rng, format="csr")
    return sp.csr_array(b.T @ b + sp.eye_array(n))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_triangular_kernel_solves_the_superlu_factors_like_spsolve_triangular(seed):
    """The numba kernel's forward and back substitution with both permutations against scipy's
    spsolve_triangular on the same SuperLU factors, and the solve against a dense solve."""
    import scipy.sparse.linalg as spla

    from meshforge.linalg import lu_solve

    matrix = random_spd(60, seed)
    lu = spla.splu(sp.csc_matrix(matrix), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                   options={"SymmetricMode": True})
    rhs = np.random.default_rng(seed + 10).normal(size=(60, 3))
    pr = sp.csr_array((np.ones(60), (lu.perm_r, np.arange(60))), shape=(60, 60))
    pc = sp.csr_array((np.ones(60), (np.arange(60), lu.perm_c)), shape=(60, 60))
    y = spla.spsolve_triangular(sp.csr_array(lu.L), pr @ rhs, lower=True)
    expected = pc @ spla.spsolve_triangular(sp.csr_array(lu.U), y, lower=False)
    lower, upper = sp.csr_array(lu.L), sp.csr_array(lu.U)
    lower.sort_indices()
    upper.sort_indices()
    out = np.empty((60, 3))
    lu_solve(lower.indptr.astype(np.int64), lower.indices.astype(np.int32), lower.data, upper.indptr.astype(np.int64),
             upper.indices.astype(np.int32), upper.data, lu.perm_r.astype(np.int64), lu.perm_c.astype(np.int64),
             rhs, out, np.empty((60, 3)))
    assert np.abs(out - expected).max() < 1e-12 * np.abs(expected).max()
    assert np.abs(out - np.linalg.solve(matrix.toarray(), rhs)).max() < 1e-10


@pytest.mark.parametrize("shape", [(40,), (40, 1), (40, 3), (40, 5), (40, 0)])
@pytest.mark.parametrize("symmetric", [True, False])
def test_factorize_triangular_solves_like_a_dense_solve_for_any_column_count(shape, symmetric):
    matrix = random_spd(40, 3)
    if not symmetric:
        matrix = sp.csr_array(matrix + sp.diags_array(np.linspace(0, 0.5, 39), offsets=1, shape=(40, 40)))
    rhs = np.random.default_rng(4).normal(size=shape)
    x = factorize(matrix, symmetric=symmetric, triangular=True)(rhs)
    assert x.shape == rhs.shape
    assert np.abs(x - np.linalg.solve(matrix.toarray(), rhs)).max(initial=0.0) < 1e-10
    assert np.array_equal(x, factorize(matrix, symmetric=symmetric, triangular=True)(rhs))   # deterministic
