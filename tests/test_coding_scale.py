"""The sparse-Gram coding paths against the dense ones and a textbook pursuit, on a small mesh."""

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh

from ib_addon import coding
from ib_addon.indicator_basis import IndicatorBasis
from ib_addon.shape import Shape


@pytest.fixture(scope="module")
def problem():
    mesh = trimesh.creation.icosphere(subdivisions=4)
    shape = Shape(mesh.vertices, mesh.faces)
    basis = IndicatorBasis.build(shape, k=40, sample_ratio=0.1)
    v = shape.mesh.vertices
    functions = np.stack([(v[:, 2] > 0.3 * v[:, 2].max()).astype(float), (v[:, 0] > -0.2).astype(float) * (v[:, 1] > 0)], 1)
    return basis.matrix, shape.mass, functions


def test_batch_omp_sparse_gram_equals_dense(problem):
    matrix, mass, functions = problem
    gram = coding.sparse_mass_gram(matrix, mass)
    norms = np.sqrt(gram.diagonal())
    dense_unit = gram.toarray() / np.outer(norms, norms)
    sparse_unit = gram.multiply(1 / np.outer(norms, norms)).tocsc()
    correlations = (matrix.T @ (mass[:, None] * functions)) / norms[:, None]
    energies = np.einsum("ij,i,ij->j", functions, mass, functions)
    prices = 0.75 * energies / matrix.shape[1]
    dense = coding.batch_omp(dense_unit, correlations, energies, prices)
    sparse = coding.batch_omp(sparse_unit, correlations, energies, prices)
    assert np.count_nonzero(dense) > 2
    assert np.allclose(dense, sparse, rtol=1e-12, atol=1e-14)


def test_omp_supports_grow_past_the_initial_capacity(problem):
    matrix, mass, functions = problem
    alpha = coding.sparse_coefficients(matrix, mass, functions, rho=0.0, max_atoms=150)
    assert np.count_nonzero(alpha[:, 0]) > 64


def test_large_basis_least_squares_match_the_pseudo_inverse(problem):
    # above the dense limit: the ridged Gram by Cholesky, and above the Cholesky limit LSQR without the Gram
    matrix, mass, functions = problem
    exact = coding.least_squares_coefficients(matrix, mass, functions)
    ridge = coding.least_squares_coefficients(matrix, mass, functions, dense_limit=0)
    iterative = coding.least_squares_coefficients(matrix, mass, functions, dense_limit=0, cholesky_limit=0)
    residual = lambda a: np.sqrt(np.einsum("ij,i,ij->j", matrix @ a - functions, mass, matrix @ a - functions))
    for alpha in (ridge, iterative):
        assert alpha.shape == exact.shape
        assert np.allclose(residual(alpha), residual(exact), rtol=1e-5)
        assert np.linalg.norm(alpha - exact) <= 1e-3 * np.linalg.norm(exact)


def unit_problem(matrix, mass, functions, rho):
    """Unit atoms (mass inner product), their dense Gram, correlations, energies and prices."""
    norms = np.sqrt(coding.mass_norms_squared(matrix, mass))
    atoms = np.sqrt(mass)[:, None] * matrix.toarray() / norms  # Euclidean = mass inner product
    signals = np.sqrt(mass)[:, None] * functions
    energies = np.sum(signals**2, axis=0)
    return norms, atoms, signals, energies, rho * energies / matrix.shape[1]


def textbook_pursuit(atoms, signal, price):
    """Greedy eq. 9 the slow way: least squares on the support at every step."""
    support, coefs = [], np.zeros(0)
    residual = signal
    while True:
        scores = np.abs(atoms.T @ residual)
        scores[support] = -1
        atom = int(np.argmax(scores))
        trial = support + [atom]
        trial_coefs = np.linalg.lstsq(atoms[:, trial], signal, rcond=None)[0]
        trial_residual = signal - atoms[:, trial] @ trial_coefs
        if residual @ residual - trial_residual @ trial_residual < price:
            return support, coefs
        support, coefs, residual = trial, trial_coefs, trial_residual


def test_unit_gram_columns_are_the_dense_gram_columns(problem):
    matrix, mass, _ = problem
    norms = np.sqrt(coding.mass_norms_squared(matrix, mass))
    dense = coding.mass_gram(matrix, mass) / np.outer(norms, norms)
    columns = coding.UnitGramColumns(matrix, mass, norms)
    atoms = [0, 5, 17, matrix.shape[1] - 1]
    columns.fetch(atoms[:3])  # several at once, and one on demand
    for j in atoms:
        rows, values = columns(j)
        rebuilt = np.zeros(matrix.shape[1])
        rebuilt[rows] = values
        assert np.array_equal(np.sort(rows), np.flatnonzero(dense[:, j]))
        assert np.allclose(rebuilt, dense[:, j], rtol=1e-13, atol=0)


def test_sparse_coefficients_match_a_textbook_pursuit_with_prices(problem):
    matrix, mass, functions = problem
    functions = np.column_stack([functions, functions[:, 0] * (1 - functions[:, 1])])
    rho = 0.75
    ours = coding.sparse_coefficients(matrix, mass, functions, rho)
    norms, atoms, signals, _, prices = unit_problem(matrix, mass, functions, rho)
    for s in range(functions.shape[1]):
        support, coefs = textbook_pursuit(atoms, signals[:, s], prices[s])
        expected = np.zeros(matrix.shape[1])
        expected[support] = coefs / norms[support]
        assert len(support) > 3
        assert np.array_equal(np.flatnonzero(ours[:, s]), np.sort(support))
        assert np.allclose(ours[:, s], expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def test_each_signal_is_pursued_as_if_alone(problem):
    matrix, mass, functions = problem
    together = coding.sparse_coefficients(matrix, mass, functions, 0.75)
    for s in range(functions.shape[1]):
        alone = coding.sparse_coefficients(matrix, mass, functions[:, [s]], 0.75)
        assert np.array_equal(alone[:, 0], together[:, s])


def test_of_two_identical_atoms_the_first_is_taken(problem):
    matrix, mass, functions = problem
    q = matrix.shape[1]
    copies = np.arange(0, q, 3)
    doubled = sp.hstack([matrix, matrix[:, copies]]).tocsc()  # atom q + i repeats atom copies[i]
    single = coding.sparse_coefficients(matrix, mass, functions, 0.75)
    double = coding.sparse_coefficients(doubled, mass, functions, 0.75 * (q + copies.size) / q)  # same price per atom
    assert not np.any(double[q:])
    assert np.allclose(double[:q], single, rtol=1e-10, atol=1e-12 * np.abs(single).max())


def test_signals_set_aside_for_memory_get_the_same_coefficients(problem, monkeypatch):
    matrix, mass, functions = problem
    functions = np.column_stack([functions, 1 - functions[:, 0], functions[:, 1] * 0.5])
    free = coding.sparse_coefficients(matrix, mass, functions, 0.1)
    monkeypatch.setattr(coding, "OMP_WORKING_BYTES", 1)  # one signal at a time after the first round
    assert np.array_equal(coding.sparse_coefficients(matrix, mass, functions, 0.1), free)
    assert np.count_nonzero(free, axis=0).min() > 10
