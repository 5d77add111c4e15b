"""Block Lanczos internals: inertia, the interior shift, and the interior solver against ARPACK."""

import numpy as np
import pytest
import scipy.linalg
import trimesh

from ib_addon import eigensolvers
from ib_addon.eigensolvers import (
    INTERIOR_SHARE_RANGE,
    NotConverged,
    block_lanczos,
    interior_block_lanczos,
    interior_shift,
    shifted_factor,
    weyl_estimate,
)
from ib_addon.laplacian import cotangent_stiffness, lumped_mass
from ib_addon.mesh import prepare_mesh
from ib_addon.spectrum import SHIFT, laplacian_spectrum


def operators(vertices, faces):
    prepared = prepare_mesh(vertices, faces)
    return cotangent_stiffness(prepared.vertices, prepared.faces), lumped_mass(prepared.vertices, prepared.faces)


def principal_angles_degrees(a, b, mass):
    cosines = np.linalg.svd(a.T @ (mass[:, None] * b), compute_uv=False)
    return np.degrees(np.arccos(np.clip(cosines, -1.0, 1.0)))


@pytest.fixture(scope="module")
def bumpy_operators():
    """A bumpy sphere, 642 vertices, with its dense spectrum."""
    sphere = trimesh.creation.icosphere(subdivisions=3)
    v = sphere.vertices * (1 + 0.15 * np.sin(3 * sphere.vertices[:, [0]]) * np.cos(2 * sphere.vertices[:, [1]]))
    stiffness, mass = operators(v, sphere.faces)
    return stiffness, mass, scipy.linalg.eigh(stiffness.toarray(), np.diag(mass), eigvals_only=True)


@pytest.fixture(scope="module")
def torus():
    """A bumpy torus of 6000 vertices (no symmetry) with ARPACK's first 100 eigenpairs."""
    mesh = trimesh.creation.torus(major_radius=1.0, minor_radius=0.35, major_sections=100, minor_sections=60)
    v = mesh.vertices * (1 + 0.1 * np.sin(2 * mesh.vertices[:, [0]] + 0.5) * np.cos(3 * mesh.vertices[:, [1]]))
    stiffness, mass = operators(v, mesh.faces)
    return stiffness, mass, laplacian_spectrum(stiffness, mass, 100, method="arpack")


def test_inertia_counts_the_eigenvalues_below_the_shift(bumpy_operators):
    stiffness, mass, exact = bumpy_operators
    for shift in (SHIFT, 0.5 * (exact[7] + exact[8]), 0.5 * (exact[40] + exact[41]), 0.5 * (exact[90] + exact[91])):
        factor, below = shifted_factor(stiffness, mass, shift)
        assert factor is not None
        assert below == np.sum(exact < shift)


def test_interior_shift_lands_in_the_middle_of_the_wanted_eigenvalues(bumpy_operators):
    stiffness, mass, exact = bumpy_operators
    k = 40
    shift, _, below = interior_shift(stiffness, mass, k)
    assert below == np.sum(exact < shift)
    assert INTERIOR_SHARE_RANGE[0] * k <= below <= INTERIOR_SHARE_RANGE[1] * k


def test_interior_shift_corrects_a_wrong_weyl_estimate(monkeypatch, bumpy_operators):
    """Starting 20 times too high, the inertia count brings the shift back into range."""
    stiffness, mass, exact = bumpy_operators
    k = 40
    monkeypatch.setattr(eigensolvers, "weyl_estimate", lambda m, count: 20 * weyl_estimate(m, count))
    shift, _, below = interior_shift(stiffness, mass, k)
    assert INTERIOR_SHARE_RANGE[0] * k <= below <= INTERIOR_SHARE_RANGE[1] * k
    values, _ = interior_block_lanczos(stiffness, mass, k, SHIFT)
    assert np.allclose(values[1:], exact[1:k], rtol=1e-8)


def test_interior_lanczos_matches_arpack_on_a_torus(torus):
    stiffness, mass, reference = torus
    k = 100
    spectrum = laplacian_spectrum(stiffness, mass, k, method="interior-lanczos")
    relative = np.abs(spectrum.eigenvalues[1:] - reference.eigenvalues[1:]) / reference.eigenvalues[1:]
    assert relative.max() < 1e-7
    assert spectrum.eigenvalues[0] < 1e-8
    angles = principal_angles_degrees(spectrum.eigenvectors, reference.eigenvectors, mass)
    first = principal_angles_degrees(spectrum.eigenvectors[:, : k - 10], reference.eigenvectors, mass)
    assert angles.max() < 0.05 and first.max() < 0.01
    gram = spectrum.eigenvectors.T @ (mass[:, None] * spectrum.eigenvectors)
    assert np.abs(gram - np.eye(k)).max() < 1e-10
    # the sign convention of spectrum.fix_signs: the first entry near the peak magnitude is positive
    magnitude = np.abs(spectrum.eigenvectors)
    rows = np.argmax(magnitude >= (1 - 1e-6) * magnitude.max(axis=0), axis=0)
    assert np.all(spectrum.eigenvectors[rows, np.arange(k)] > 0)


def test_interior_lanczos_is_bit_identical_on_repeat(torus):
    stiffness, mass, _ = torus
    first = laplacian_spectrum(stiffness, mass, 50, method="interior-lanczos")
    second = laplacian_spectrum(stiffness, mass, 50, method="interior-lanczos")
    assert np.array_equal(first.eigenvalues, second.eigenvalues)
    assert np.array_equal(first.eigenvectors, second.eigenvectors)


def test_residuals_wait_for_settled_ritz_values_without_changing_the_result(monkeypatch, torus):
    """The residual test, run only once the Ritz values have settled, stops at the same block as at every block."""
    stiffness, mass, _ = torus
    eigenvector_solves = []
    exact_eigh = scipy.linalg.eigh

    def counted(matrix, *args, **kwargs):
        if not kwargs.get("eigvals_only") and matrix.shape[0] > 40:  # H, not a block's Gram matrix
            eigenvector_solves.append(matrix.shape[0])
        return exact_eigh(matrix, *args, **kwargs)

    monkeypatch.setattr(eigensolvers.scipy.linalg, "eigh", counted)
    gated = interior_block_lanczos(stiffness, mass, 60, SHIFT)
    gated_solves = list(eigenvector_solves)
    eigenvector_solves.clear()
    monkeypatch.setattr(eigensolvers, "ritz_values_settled", lambda values, previous, tolerance: True)
    every_block = interior_block_lanczos(stiffness, mass, 60, SHIFT)
    assert np.array_equal(gated[0], every_block[0]) and np.array_equal(gated[1], every_block[1])
    assert gated_solves[-1] == eigenvector_solves[-1]  # the same final dimension
    assert len(gated_solves) < len(eigenvector_solves) / 2


def test_ritz_values_settle_within_the_tolerance():
    values = np.array([-4.0, 2.0, 10.0])
    assert not eigensolvers.ritz_values_settled(values, None, 1e-4)
    assert eigensolvers.ritz_values_settled(values, values * (1 - 5e-5), 1e-4)
    assert not eigensolvers.ritz_values_settled(values, values - np.array([0.0, 0.0, 0.01]), 1e-4)


def test_small_k_uses_the_shift_below_the_spectrum(bumpy_operators):
    """For k = 1 no count lies in the share range: the exact solver's shift is used."""
    stiffness, mass, exact = bumpy_operators
    assert interior_shift(stiffness, mass, 1) is None
    values, vectors = interior_block_lanczos(stiffness, mass, 1, SHIFT)
    assert abs(values[0]) < 1e-8
    # the constant, to the accuracy the residual tolerance 10⁻⁴ gives
    assert np.allclose(np.abs(vectors[:, 0]), 1.0 / np.sqrt(mass.sum()), rtol=1e-3)
    # k = 3 takes the interior shift again (one eigenvalue below it)
    values, _ = interior_block_lanczos(stiffness, mass, 3, SHIFT)
    assert abs(values[0]) < 1e-6
    assert np.allclose(values[1:], exact[1:3], rtol=1e-8)


def test_too_small_a_dimension_raises_not_converged(bumpy_operators):
    stiffness, mass, _ = bumpy_operators
    with pytest.raises(NotConverged):
        block_lanczos(stiffness, mass, 30, SHIFT, max_dimension=32)


def test_eigenvalues_repeated_more_often_than_the_block_are_all_found():
    """Two identical icospheres: 10-fold eigenvalues (two copies of the 5-fold ones), more than 8."""
    sphere = trimesh.creation.icosphere(subdivisions=3)
    mesh = trimesh.util.concatenate([sphere, trimesh.Trimesh(sphere.vertices + 5, sphere.faces)])
    stiffness, mass = operators(mesh.vertices, mesh.faces)
    k = 40
    reference = laplacian_spectrum(stiffness, mass, k, method="arpack").eigenvalues
    values, _ = interior_block_lanczos(stiffness, mass, k, SHIFT)
    assert eigensolvers.largest_cluster(values) >= 8
    assert np.allclose(values[2:], reference[2:], rtol=1e-8)
