"""Eigensolvers: agreement with the dense solver, guarantees of laplacian_spectrum."""

import numpy as np
import pytest
import scipy.linalg
import trimesh

from ib_addon import spectrum as spectrum_module
from ib_addon.eigensolvers import NotConverged
from ib_addon.errors import InputError
from ib_addon.laplacian import cotangent_stiffness, lumped_mass
from ib_addon.mesh import prepare_mesh
from ib_addon.spectrum import laplacian_spectrum, select_method


def operators(mesh):
    prepared = prepare_mesh(mesh.vertices, mesh.faces)
    return cotangent_stiffness(prepared.vertices, prepared.faces), lumped_mass(prepared.vertices, prepared.faces)


def dense_reference(stiffness, mass, k):
    return scipy.linalg.eigh(stiffness.toarray(), np.diag(mass), subset_by_index=[0, k - 1])


def max_principal_angle(a, b, mass):
    cosines = np.linalg.svd(a.T @ (mass[:, None] * b), compute_uv=False)
    return float(np.arccos(np.clip(cosines.min(), -1, 1)))


@pytest.fixture(scope="module")
def bumpy():
    """A sphere with bumps: no symmetric multiplicities, 642 vertices."""
    sphere = trimesh.creation.icosphere(subdivisions=3)
    v = sphere.vertices * (1 + 0.15 * np.sin(3 * sphere.vertices[:, [0]]) * np.cos(2 * sphere.vertices[:, [1]]))
    return operators(trimesh.Trimesh(v, sphere.faces, process=False))


@pytest.mark.parametrize("method", ["arpack", "block-lanczos", "interior-lanczos"])
def test_solvers_agree_with_dense(bumpy, method):
    stiffness, mass = bumpy
    k = 30
    values, vectors = dense_reference(stiffness, mass, k)
    spectrum = laplacian_spectrum(stiffness, mass, k, method=method)
    assert np.allclose(spectrum.eigenvalues[1:], values[1:], rtol=1e-8)
    # compare the span of the first 20 with the dense first 30 (insensitive to near ties at the cut)
    assert max_principal_angle(spectrum.eigenvectors[:, :20], vectors, mass) < 1e-5
    gram = spectrum.eigenvectors.T @ (mass[:, None] * spectrum.eigenvectors)
    assert np.abs(gram - np.eye(k)).max() < 1e-10
    assert np.all(np.diff(spectrum.eigenvalues) >= 0)


def test_block_lanczos_bit_identical_on_repeat(bumpy):
    stiffness, mass = bumpy
    first = laplacian_spectrum(stiffness, mass, 30, method="block-lanczos")
    second = laplacian_spectrum(stiffness, mass, 30, method="block-lanczos")
    assert np.array_equal(first.eigenvalues, second.eigenvalues)
    assert np.array_equal(first.eigenvectors, second.eigenvectors)


def test_signs_are_fixed(bumpy):
    stiffness, mass = bumpy
    vectors = laplacian_spectrum(stiffness, mass, 20, method="block-lanczos").eigenvectors
    magnitude = np.abs(vectors)
    first_near_peak = np.argmax(magnitude >= (1 - 1e-6) * magnitude.max(axis=0), axis=0)
    assert np.all(vectors[first_near_peak, np.arange(20)] > 0)


@pytest.mark.parametrize("method", ["dense", "arpack", "block-lanczos", "interior-lanczos"])
def test_several_components(method):
    a = trimesh.creation.icosphere(subdivisions=3)
    b = trimesh.creation.icosphere(subdivisions=3)
    c = trimesh.creation.icosphere(subdivisions=2)
    mesh = trimesh.util.concatenate([a, trimesh.Trimesh(b.vertices * 2 + 5, b.faces), trimesh.Trimesh(c.vertices + 10, c.faces)])
    stiffness, mass = operators(mesh)
    spectrum = laplacian_spectrum(stiffness, mass, 12, method=method)
    assert np.sum(spectrum.eigenvalues < 1e-8) == 3
    assert spectrum.eigenvalues[3] > 1.0
    gram = spectrum.eigenvectors.T @ (mass[:, None] * spectrum.eigenvectors)
    assert np.abs(gram - np.eye(12)).max() < 1e-10


@pytest.mark.parametrize("method", ["block-lanczos", "interior-lanczos"])
def test_unit_sphere_eigenvalues_follow_l_l_plus_1(method):
    """For a unit-area sphere, λ = l(l+1)·4π with multiplicity 2l+1 (up to discretisation)."""
    stiffness, mass = operators(trimesh.creation.icosphere(subdivisions=5))
    spectrum = laplacian_spectrum(stiffness, mass, 36, method=method)
    expected = np.concatenate([np.full(2 * l + 1, l * (l + 1) * 4 * np.pi) for l in range(6)])
    assert spectrum.eigenvalues[0] < 1e-8
    assert np.allclose(spectrum.eigenvalues[1:], expected[1:], rtol=0.01)
    # a gap between consecutive l: the multiplicities come out right
    assert np.all(np.diff(spectrum.eigenvalues)[[0, 3, 8, 15, 24]] > 0.1 * spectrum.eigenvalues[[1, 4, 9, 16, 25]])


def test_method_selection_and_validation():
    assert select_method(600) == "dense"
    assert select_method(601) == "interior-lanczos"
    assert select_method(13380) == "interior-lanczos"
    assert select_method(200_000) == "interior-lanczos"
    assert select_method(13380, "block-lanczos") == "block-lanczos"
    assert select_method(601, k=100) == "interior-lanczos"
    assert select_method(599 + 1, k=100) == "dense"
    assert select_method(1000, k=200) == "arpack"  # no room for 6 k Krylov vectors
    with pytest.raises(InputError):
        select_method(1000, "magic")


def test_auto_uses_arpack_when_k_leaves_block_lanczos_no_room_and_falls_back_to_it(monkeypatch):
    stiffness, mass = operators(trimesh.creation.icosphere(subdivisions=3))  # 642 vertices
    dense = laplacian_spectrum(stiffness, mass, 600, method="dense").eigenvalues
    assert select_method(642, k=600) == "arpack"
    assert np.allclose(laplacian_spectrum(stiffness, mass, 600).eigenvalues, dense, rtol=1e-8, atol=1e-8)
    monkeypatch.setattr(spectrum_module, "KRYLOV_ROOM", 1)  # block Lanczos chosen, runs out of room
    assert select_method(642, k=600) == "interior-lanczos"
    assert np.allclose(laplacian_spectrum(stiffness, mass, 600).eigenvalues, dense, rtol=1e-8, atol=1e-8)
    with pytest.raises(NotConverged):
        laplacian_spectrum(stiffness, mass, 600, method="interior-lanczos")
