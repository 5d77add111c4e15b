import numpy as np
import pytest

from ib_addon import IndicatorBasis, InputError, Shape
from ib_addon.basis import (
    binarize,
    gaussian_coefficients,
    indicators_from_coefficients,
    spectral_gaussian,
    transfer_coefficients,
)


def test_spectral_gaussian_is_eq6():
    eigenvalues = np.array([0.0, 2.0, 5.0])
    assert np.allclose(spectral_gaussian(eigenvalues, 0.1), np.exp(-0.1 * eigenvalues))
    shifted = spectral_gaussian(eigenvalues + 3.0, 0.1)
    assert np.allclose(shifted, np.exp(-0.1 * eigenvalues))  # centred on λ_1


def test_gaussian_coefficients_follow_the_papers_column_order():
    eigenvalues = np.array([0.0, 1.0])
    eigenvectors = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])
    coefs = gaussian_coefficients(eigenvalues, eigenvectors, np.array([2, 0]), (0.5, 1.0))
    assert coefs.shape == (2, 4)
    # column 0: centre 2, τ=0.5; column 1: centre 2, τ=1; column 2: centre 0, τ=0.5
    assert np.allclose(coefs[:, 0], [5.0, 6.0 * np.exp(-0.5)])
    assert np.allclose(coefs[:, 1], [5.0, 6.0 * np.exp(-1.0)])
    assert np.allclose(coefs[:, 2], [1.0, 2.0 * np.exp(-0.5)])


def test_binarize_normalises_by_max_absolute_value():
    g = np.array([[-4.0, 1.0], [3.5, 0.5], [1.0, 0.8]])
    b = binarize(g, 0.75)
    assert b[:, 0].tolist() == [True, True, False]
    assert b[:, 1].tolist() == [True, False, True]


def test_blockwise_indicators_equal_dense_binarisation(sphere, monkeypatch):
    import ib_addon.basis as basis_module

    rng = np.random.default_rng(1)
    phi = rng.standard_normal((50, 6))
    coefs = rng.standard_normal((6, 23))
    monkeypatch.setattr(basis_module, "BLOCK_COLUMNS", 5)
    sparse = indicators_from_coefficients(phi, coefs, 0.6)
    assert np.array_equal(sparse.toarray() > 0, binarize(phi @ coefs, 0.6))


def test_basis_functions_are_local_indicators_containing_their_centre(sphere):
    shape = Shape(*sphere)
    basis = IndicatorBasis.build(shape, k=40, sample_ratio=0.05)
    assert basis.size == 3 * basis.samples.size
    dense = basis.matrix.toarray()
    assert set(np.unique(dense)) <= {0.0, 1.0}
    centres = np.repeat(basis.samples, 3)
    assert dense[centres, np.arange(basis.size)].mean() > 0.95
    assert dense.sum(axis=0).max() < 0.5 * shape.vertex_count


def test_larger_tau_gives_wider_indicators(sphere):
    shape = Shape(*sphere)
    basis = IndicatorBasis.build(shape, k=60, taus=(0.001, 0.01))
    support = np.asarray(basis.matrix.sum(axis=0)).ravel()
    assert support[1::2].mean() > support[0::2].mean()


def test_identity_map_transfer_reproduces_the_basis(sphere):
    shape = Shape(*sphere)
    basis = IndicatorBasis.build(shape, k=30)
    moved = basis.transfer(shape, np.eye(30))
    assert (moved.matrix != basis.matrix).nnz == 0


def test_rectangular_map_with_more_target_eigenfunctions(bumpy):
    shape = Shape(*bumpy)
    # one spectrum of 30 pairs, so the basis (its first 20) and the target (all 30) share their
    # eigenvectors: the bumpy sphere's eigenvalues come in near-repeated clusters, within which a
    # separate k = 20 solve (residuals of 1e-4) fixes the vectors only up to a rotation within it
    shape.spectrum(30)
    basis = IndicatorBasis.build(shape, k=20)
    wide = np.vstack([np.eye(20), np.zeros((10, 20))])  # k_N = 30 > k_M = 20
    moved = basis.transfer(shape, wide)
    assert (moved.matrix != basis.matrix).nnz == 0
    with pytest.raises(InputError, match="columns"):
        transfer_coefficients(np.eye(30), basis.coefficients, 30)


def test_transfer_of_some_columns_builds_those_and_leaves_the_rest_empty(bumpy):
    shape = Shape(*bumpy)
    basis = IndicatorBasis.build(shape, k=20)
    rng = np.random.default_rng(3)
    C = np.eye(20) + 0.05 * rng.standard_normal((20, 20))
    full = basis.transfer(shape, C)
    chosen = np.array([basis.size - 1, 0, 5, 5])
    part = basis.transfer(shape, C, columns=chosen)
    assert part.matrix.shape == full.matrix.shape
    for j in range(basis.size):
        expected = full.matrix[:, j] if j in chosen else 0 * full.matrix[:, j]
        assert (part.matrix[:, j] != expected).nnz == 0
    alpha = np.zeros(basis.size)
    alpha[[0, 5]] = [0.7, 0.4]
    assert np.array_equal(part.decode(alpha), full.decode(alpha))


def test_max_samples_keeps_the_first_farthest_point_samples(sphere):
    shape = Shape(*sphere)
    free = IndicatorBasis.build(shape, k=30, sample_ratio=0.1, max_samples=0)
    capped = IndicatorBasis.build(shape, k=30, sample_ratio=0.1, max_samples=7)
    assert free.samples.size == round(0.1 * shape.vertex_count) > 7
    assert np.array_equal(capped.samples, free.samples[:7])  # the greedy order makes a cap a prefix
    assert capped.size == 7 * 3
    assert (capped.matrix != free.matrix[:, : capped.size]).nnz == 0
    roomy = IndicatorBasis.build(shape, k=30, sample_ratio=0.1, max_samples=10**6)
    assert np.array_equal(roomy.samples, free.samples)
