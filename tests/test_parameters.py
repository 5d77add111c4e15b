"""Each parameter of the method reaches it: τ, γ, the sample ratio, ρ, k and the coefficient rule.

Every test compares the core with an oracle computed here from its own
formula (dense eigenpairs, dense Gaussians, scikit-learn's OMP, a dense
least-squares solve) at several values of one parameter, so a parameter
that is ignored, or replaced by a constant, fails at the other values. The
last test checks that ``transfer_groups`` hands each of them on to a real
transfer (the paper's rule through an estimated map, onto a bent and
re-indexed copy).
"""

import numpy as np
import pytest
import scipy.linalg
from sklearn.linear_model import orthogonal_mp_gram

from ib_addon import IndicatorBasis, Settings, Shape, estimate_map, relative_error, transfer_groups
from ib_addon.blas_threads import sized_blas_threads
from ib_addon.coding import mass_gram
from conftest import geodesic_balls
from shapes import star

K = 30


@pytest.fixture(scope="module")
def shape(bumpy):
    return Shape(*bumpy)


@pytest.fixture(scope="module")
def dense_spectrum(shape):
    """The first 60 eigenpairs of ``W φ = λ A φ`` from the dense solver: the oracle of the spectrum."""
    return scipy.linalg.eigh(shape.stiffness.toarray(), np.diag(shape.mass), subset_by_index=[0, 59])


def dense_indicators(values, vectors, centres, tau, gamma):
    """Alg. 1 written out densely: ``g_p = Σ_l exp(-τ(λ_l - λ_1)) φ_l(p) φ_l``, then ``|g| > γ max|g|`` per Gaussian."""
    weights = np.exp(-tau * (values - values[0]))
    gaussians = vectors @ (weights[:, None] * vectors[centres].T)
    magnitude = np.abs(gaussians)
    return magnitude > gamma * magnitude.max(axis=0, keepdims=True)


def flipped_share(basis, expected):
    """Share of the basis's 0/1 entries that differ from the oracle's (single precision may flip a value on the threshold)."""
    return float(np.mean((basis.matrix.toarray() > 0) != expected))


@pytest.mark.parametrize("gamma", [0.3, 0.6, 0.9])
def test_gamma_is_the_binarisation_threshold(shape, dense_spectrum, gamma):
    values, vectors = dense_spectrum[0][:K], dense_spectrum[1][:, :K]
    basis = IndicatorBasis.build(shape, K, taus=(0.005,), gamma=gamma, sample_ratio=0.05)
    assert basis.gamma == gamma
    assert flipped_share(basis, dense_indicators(values, vectors, basis.samples, 0.005, gamma)) < 1e-4


def test_a_higher_gamma_gives_smaller_atoms(shape):
    sizes = [IndicatorBasis.build(shape, K, taus=(0.005,), gamma=g, sample_ratio=0.05).matrix.nnz for g in (0.3, 0.6, 0.9)]
    assert sizes[0] > 1.5 * sizes[1] and sizes[1] > 1.5 * sizes[2], sizes


@pytest.mark.parametrize("tau", [0.002, 0.02, 0.2])
def test_tau_is_the_spread_of_each_gaussian(shape, dense_spectrum, tau):
    """On a unit-area mesh λ_30 ≈ 400, so τ from 0.002 to 0.2 runs from flat weights to a few eigenfunctions."""
    values, vectors = dense_spectrum[0][:K], dense_spectrum[1][:, :K]
    basis = IndicatorBasis.build(shape, K, taus=(tau,), gamma=0.75, sample_ratio=0.05)
    assert basis.taus == (tau,)
    assert flipped_share(basis, dense_indicators(values, vectors, basis.samples, tau, 0.75)) < 1e-4


def test_several_taus_give_one_atom_each_per_centre_widening_with_tau(shape, dense_spectrum):
    values, vectors = dense_spectrum[0][:K], dense_spectrum[1][:, :K]
    taus = (0.002, 0.02, 0.2)
    basis = IndicatorBasis.build(shape, K, taus=taus, gamma=0.75, sample_ratio=0.05)
    assert basis.size == len(taus) * basis.samples.size
    dense = basis.matrix.toarray() > 0
    for j, tau in enumerate(taus):  # the paper's order: every τ of the first centre, then the next centre
        expected = dense_indicators(values, vectors, basis.samples, tau, 0.75)
        assert np.mean(dense[:, j :: len(taus)] != expected) < 1e-4
    widths = [dense[:, j :: len(taus)].sum() for j in range(len(taus))]
    assert widths[0] < widths[1] < widths[2], widths


@pytest.mark.parametrize("k", [10, 25, 50])
def test_k_is_the_number_of_eigenfunctions_the_gaussians_are_built_from(shape, dense_spectrum, k):
    values, vectors = dense_spectrum[0][:k], dense_spectrum[1][:, :k]
    basis = IndicatorBasis.build(shape, k, taus=(0.002,), gamma=0.75, sample_ratio=0.05)
    assert basis.coefficients.shape[0] == k
    assert flipped_share(basis, dense_indicators(values, vectors, basis.samples, 0.002, 0.75)) < 1e-4


@pytest.mark.parametrize("ratio", [0.02, 0.1, 0.4])
def test_the_sample_ratio_sets_the_number_of_centres(shape, ratio):
    n = shape.vertex_count
    basis = IndicatorBasis.build(shape, K, taus=(0.001, 0.01), sample_ratio=ratio, max_samples=0)
    assert basis.samples.size == len(np.unique(basis.samples)) == round(ratio * n)
    assert basis.size == 2 * round(ratio * n)
    # farthest-point order: each centre is at least as far from the earlier ones as any later centre is
    from scipy.sparse.csgraph import dijkstra

    distance = dijkstra(shape.graph, indices=basis.samples)
    gaps = [distance[: i, basis.samples[i]].min() for i in range(1, basis.samples.size)]
    assert np.all(np.diff(gaps) <= 1e-9)


def omp_oracle(basis, mass, f, rho):
    """Eq. 9 by plain OMP (scikit-learn) in the mass inner product: atoms are added, one more at a time,
    while the next lowers the relative squared residual ``||Bα - f||²_A / ||f||²_A`` by at least ``ρ / q``."""
    gram = mass_gram(basis, mass)
    norms = np.sqrt(np.diag(gram))
    correlations = (basis.T @ (mass * f)) / norms
    energy = float(f @ (mass * f))
    q = basis.shape[1]

    def coded(count):
        if count == 0:
            return np.zeros(q)
        unit = orthogonal_mp_gram(gram / np.outer(norms, norms), correlations, n_nonzero_coefs=count)
        return unit.ravel() / norms

    def residual(alpha):
        r = basis @ alpha - f
        return float(r @ (mass * r)) / energy

    count, alpha = 0, coded(0)
    while count < q:
        longer = coded(count + 1)
        if residual(alpha) - residual(longer) < rho / q:
            break
        count, alpha = count + 1, longer
    return alpha


@pytest.mark.parametrize("rho", [0.05, 0.75, 4.0])
def test_rho_is_the_price_of_one_atom(shape, rho):
    basis = IndicatorBasis.build(shape, K, sample_ratio=0.05)
    f = geodesic_balls(shape, 1, seed=3)[:, 0]
    ours = basis.encode(f, method="sparse", rho=rho)
    oracle = omp_oracle(basis.matrix, shape.mass, f, rho)
    assert np.count_nonzero(ours) == np.count_nonzero(oracle) > 0
    assert np.allclose(ours, oracle, atol=1e-8)


def test_the_coefficient_rule_chooses_eq_8_or_eq_9(shape):
    basis = IndicatorBasis.build(shape, K, sample_ratio=0.05)
    f = geodesic_balls(shape, 1, seed=3)[:, 0]
    least = basis.encode(f, method="lstsq")
    root = np.sqrt(shape.mass)[:, None]
    oracle = np.linalg.lstsq(root * basis.matrix.toarray(), root[:, 0] * f, rcond=None)[0]  # minimum norm
    assert np.allclose(basis.matrix @ least, basis.matrix @ oracle, atol=1e-6)
    assert np.linalg.norm(least) <= np.linalg.norm(oracle) * (1 + 1e-6)
    sparse = basis.encode(f, method="sparse")
    assert np.allclose(sparse, omp_oracle(basis.matrix, shape.mass, f, 0.75), atol=1e-8)
    assert np.count_nonzero(sparse) < 0.2 * np.count_nonzero(least)


# Through a whole transfer: eq. 13 through an estimated map onto a bent, re-indexed star.


@pytest.fixture(scope="module")
def star_pair():
    points, faces = star()
    bent, _ = star(bend=0.1)
    order = np.random.default_rng(7).permutation(len(bent))  # target vertex i is source vertex order[i]
    source, target = Shape(points, faces), Shape(bent[order], np.argsort(order)[faces])
    groups = {"arm": (points[:, 0] > 1.5).astype(float), "upper": (points[:, 2] > 0.3).astype(float)}
    maps = {k: estimate_map(source, target, k, k, "intrinsic") for k in (20, K)}
    return source, target, groups, order, maps


@sized_blas_threads  # as transfer_groups runs them: BLAS's threads change the last bits of the products
def paper_transfer_by_hand(source, target, groups, settings, estimate):
    """Alg. 1, eq. 8/9, eq. 11–12 and eq. 13 called one by one with ``settings``."""
    basis = IndicatorBasis.build(
        source, settings.k, settings.taus, settings.gamma, settings.sample_ratio, settings.seed, max_samples=settings.max_samples
    )
    values = np.stack(list(groups.values()), axis=1)
    alpha = basis.encode(values, method=settings.coefficients, rho=settings.rho)
    moved = basis.transfer(target, estimate.functional_map)
    return np.clip(target.to_input(moved.matrix @ alpha), 0.0, 1.0)


@pytest.mark.parametrize(
    "changed",
    [{}, {"gamma": 0.55}, {"taus": (0.02,)}, {"sample_ratio": 0.12}, {"rho": 3.0}, {"coefficients": "lstsq"}, {"k": 20}],
    ids=["paper", "gamma", "tau", "sample ratio", "rho", "lstsq", "k"],
)
def test_transfer_groups_hands_each_parameter_to_the_method(star_pair, changed):
    source, target, groups, order, maps = star_pair
    settings = Settings(**{"k": K, "output_rule": "ib", **changed})
    estimate = maps[settings.k]
    moved = transfer_groups(source, target, groups, settings, map_estimate=estimate)
    assert moved.report["map"]["mode"] == "intrinsic"
    assert np.array_equal(moved.weights, paper_transfer_by_hand(source, target, groups, settings, estimate))
    truth = np.stack(list(groups.values()), axis=1)[order]
    assert relative_error(truth, moved.weights, target.input_mass).max() < 0.5  # a transfer, not noise
    if changed:  # the parameter changes the output
        paper = Settings(k=K, output_rule="ib")
        assert not np.array_equal(moved.weights, paper_transfer_by_hand(source, target, groups, paper, maps[K]))
