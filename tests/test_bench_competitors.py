"""The Section 5.2 competitors on small meshes: shapes, exact cases, sanity."""

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp
import trimesh

from ib_addon import InputError, Shape
from bench import competitors as comp
from bench.regions import random_regions
from ib_addon.coding import least_squares_coefficients, sparse_coefficients
from ib_addon.maps import functional_map_from_p2p


@pytest.fixture(scope="module")
def shape(bumpy):
    return Shape(*bumpy)


@pytest.fixture(scope="module")
def regions(shape):
    return random_regions(shape, 6, seed=3, radius_range=(0.1, 0.3)).indicators


@pytest.fixture(scope="module")
def samples(shape):
    return shape.farthest_point_samples(0.05, seed=0)


def test_std_with_every_eigenfunction_reproduces_the_function():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    small = Shape(mesh.vertices, mesh.faces)
    _, vectors = scipy.linalg.eigh(small.stiffness.toarray(), np.diag(small.mass))
    f = (mesh.vertices[:, 0] > 0.2).astype(float)[:, None]
    assert np.allclose(comp.std_approximation(vectors, small.mass, f), f, atol=1e-8)


def test_std_transfer_with_the_identity_map_is_the_approximation(shape, regions):
    phi = shape.spectrum(20).eigenvectors
    approx = comp.std_approximation(phi, shape.mass, regions)
    moved = comp.std_transfer(phi, shape.mass, phi, np.eye(20), regions)
    assert np.allclose(moved, approx)
    error = np.sum(shape.mass[:, None] * (approx - regions) ** 2) / np.sum(shape.mass[:, None] * regions**2)
    assert 0 < error < 1


def test_p2p_with_the_identity_map_reproduces_the_function_exactly(shape, regions):
    phi = shape.spectrum(30).eigenvectors
    p2p = comp.spectral_point_map(np.eye(30), phi, phi)
    assert np.array_equal(p2p, np.arange(shape.vertex_count))
    assert np.array_equal(comp.p2p_transfer(regions, p2p), regions)


def test_p2p_recovers_a_vertex_permutation(bumpy, shape):
    vertices, faces = bumpy
    order = np.random.default_rng(1).permutation(len(vertices))  # new vertex i = old vertex order[i]
    inverse = np.argsort(order)
    permuted = Shape(vertices[order], inverse[faces])
    phi_m = shape.spectrum(30).eigenvectors
    phi_n = permuted.spectrum(30).eigenvectors
    C = functional_map_from_p2p(phi_n, permuted.mass, phi_m, order)
    assert np.array_equal(comp.spectral_point_map(C, phi_m, phi_n), order)


def test_tall_maps_find_the_same_nearest_neighbours_as_brute_force(shape):
    phi = shape.spectrum(24).eigenvectors
    C = np.random.default_rng(2).normal(size=(24, 8))
    got = comp.spectral_point_map(C, phi, phi)
    embedded = phi[:, :8] @ C.T
    distances = ((phi[:, None, :] - embedded[None, :, :]) ** 2).sum(axis=2)
    assert np.array_equal(got, np.argmin(distances, axis=1))


def test_icp_keeps_a_perfect_map(shape):
    phi = shape.spectrum(30).eigenvectors
    p2p = comp.icp_point_map(np.eye(30), phi, phi, iterations=2)
    assert np.array_equal(p2p, np.arange(shape.vertex_count))


@pytest.mark.parametrize("k, products", [(1, 0), (2, 1), (10, 10), (30, 28), (90, 78)])
def test_product_pairs_give_about_2k_functions(k, products):
    pairs = comp.product_pairs(k)
    assert len(pairs) == products
    assert all(1 <= i <= j < k for i, j in pairs)  # never the constant, only the first k
    assert len(set(pairs)) == len(pairs)


def test_product_dictionary_holds_the_functions_and_their_products(shape):
    phi = shape.spectrum(10).eigenvectors
    pairs = comp.product_pairs(10)
    dictionary = comp.product_dictionary(phi, pairs)
    assert dictionary.shape == (shape.vertex_count, 20)
    assert np.array_equal(dictionary[:, :10], phi)
    i, j = pairs[3]
    assert np.allclose(dictionary[:, 13], phi[:, i] * phi[:, j])


def test_mass_least_squares_reproduces_a_function_in_the_span(shape):
    phi = shape.spectrum(10).eigenvectors
    dictionary = comp.product_dictionary(phi, comp.product_pairs(10))
    f = dictionary @ np.linspace(-1, 1, dictionary.shape[1])[:, None]
    alpha = comp.mass_least_squares(dictionary, shape.mass, f, rcond=1e-12)
    assert np.allclose(dictionary @ alpha, f, atol=1e-8)


def test_geodesic_atoms_are_nested_balls_around_the_samples(shape, samples):
    radii = comp.geodesic_radii(shape.graph, samples)
    atoms = comp.geodesic_ball_atoms(shape.graph, samples, radii).toarray()
    t = len(comp.GEODESIC_RADIUS_FACTORS)
    assert atoms.shape == (shape.vertex_count, t * len(samples))
    assert set(np.unique(atoms)) <= {0.0, 1.0}
    for i, p in enumerate(samples):
        block = atoms[:, i * t : (i + 1) * t]
        assert np.all(block[p] == 1)
        assert np.all(np.diff(block, axis=1) >= 0)  # larger radius, larger ball
    # the smallest radius is the covering radius: the smallest balls cover the shape
    assert np.all(atoms[:, ::t].max(axis=1) == 1)


def test_heat_scales_span_the_heat_kernel_signature_range(shape):
    values = shape.spectrum(20).eigenvalues
    scales = comp.heat_scales(values, 5)
    assert np.isclose(scales[0], 4 * np.log(10) / values[-1])
    assert np.isclose(scales[-1], 4 * np.log(10) / values[1])
    assert np.allclose(np.diff(np.log(scales)), np.log(scales[1] / scales[0]))


def test_heat_atoms_are_binary_and_grow_with_time(shape, samples):
    spectrum = shape.spectrum(20)
    scales = comp.heat_scales(spectrum.eigenvalues)
    atoms = comp.heat_atoms(spectrum.eigenvalues, spectrum.eigenvectors, samples, scales, 0.75)
    dense = atoms.toarray()
    assert dense.shape == (shape.vertex_count, len(samples) * len(scales))
    assert set(np.unique(dense)) <= {0.0, 1.0}
    area = shape.mass @ dense
    assert np.all(area > 0)
    per_scale = area.reshape(len(samples), len(scales)).mean(axis=0)
    assert np.all(np.diff(per_scale) >= 0) and per_scale[0] < 0.5 * per_scale[-1]


@pytest.mark.parametrize("method", ["lstsq", "sparse"])
def test_dictionaries_merge_repeated_atoms_exactly(shape, regions, samples, method):
    spectrum = shape.spectrum(12)
    atoms = comp.heat_atoms(spectrum.eigenvalues, spectrum.eigenvectors, samples, comp.heat_scales(spectrum.eigenvalues), 0.75)
    unique, group = comp.distinct_atoms(atoms)
    assert unique.shape[1] < atoms.shape[1]  # the wide kernels repeat
    assert (atoms - unique[:, group]).nnz == 0
    dictionary = comp.Dictionary(atoms)
    assert dictionary.size == atoms.shape[1] and dictionary.counts.sum() == atoms.shape[1]
    beta = dictionary.coefficients(shape.mass, regions, method, 0.75)
    if method == "lstsq":
        alpha = least_squares_coefficients(atoms, shape.mass, regions)
    else:
        alpha = sparse_coefficients(atoms, shape.mass, regions, 0.75)
    merged = np.zeros_like(beta)
    np.add.at(merged, group, alpha)
    assert np.allclose(beta, merged, atol=1e-9)
    assert np.allclose(dictionary.atoms @ beta, atoms @ alpha, atol=1e-9)


def test_dictionaries_refuse_unknown_rules(shape, regions, samples):
    atoms = comp.geodesic_ball_atoms(shape.graph, samples, comp.geodesic_radii(shape.graph, samples))
    with pytest.raises(InputError):
        comp.Dictionary(atoms).coefficients(shape.mass, regions, "magic", 0.75)


def test_smooth_transfer_is_the_std_transfer_of_the_approximation(shape, regions, samples):
    phi = shape.spectrum(16).eigenvectors
    dictionary = comp.Dictionary(comp.geodesic_ball_atoms(shape.graph, samples, comp.geodesic_radii(shape.graph, samples)))
    atoms = dictionary.atoms
    alpha = dictionary.coefficients(shape.mass, regions, "sparse", 0.75)
    C = np.diag(np.linspace(1.0, 0.5, 16))
    coefficients = C @ comp.fourier_coefficients(atoms, phi, shape.mass)
    moved = comp.smooth_transfer(phi, coefficients, alpha)
    assert np.allclose(moved, comp.std_transfer(phi, shape.mass, phi, C, atoms @ alpha))


def test_transferred_atoms_are_saturated_fourier_images(shape, samples):
    phi = shape.spectrum(30).eigenvectors
    atoms = comp.geodesic_ball_atoms(shape.graph, samples, comp.geodesic_radii(shape.graph, samples))
    coefficients = comp.fourier_coefficients(atoms, phi, shape.mass)
    assert np.allclose(coefficients, phi.T @ (shape.mass[:, None] * atoms.toarray()))
    moved = comp.transferred_atoms(phi, coefficients, 0.75)
    assert sp.issparse(moved) and moved.shape == atoms.shape
    smooth = np.abs(phi @ coefficients[:, :5])
    assert np.array_equal(moved[:, :5].toarray() > 0, smooth > 0.75 * smooth.max(axis=0))


def test_the_gram_of_wide_atoms_matches_the_sparse_product(shape, samples, monkeypatch):
    import ib_addon.coding as coding

    spectrum = shape.spectrum(8)
    atoms = comp.heat_atoms(spectrum.eigenvalues, spectrum.eigenvectors, samples, comp.heat_scales(spectrum.eigenvalues), 0.75)
    assert atoms.nnz > coding.DENSE_GRAM_FILL * atoms.shape[0] * atoms.shape[1]  # takes the dense path
    monkeypatch.setattr(coding, "GRAM_BLOCK_ROWS", 100)  # several blocks on this small mesh
    dense = coding.mass_gram(atoms, shape.mass)
    expected = (atoms.T @ sp.diags(shape.mass) @ atoms).toarray()
    assert np.allclose(dense, expected, atol=1e-14)
