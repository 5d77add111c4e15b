"""Operators of the descriptor-based map: blocked sums equal the textbook formulas."""

import numpy as np
import trimesh

from ib_addon import descriptor_map
from ib_addon.descriptor_map import face_gradients, face_normals_and_areas, multiplication_operators, orientation_operators
from ib_addon.shape import Shape


def shape_and_descriptors():
    sphere = trimesh.creation.icosphere(subdivisions=3)
    vertices = sphere.vertices * (1.0 + 0.2 * sphere.vertices[:, [1]] ** 2)
    shape = Shape(vertices, sphere.faces)
    descriptors = np.random.default_rng(0).random((shape.vertex_count, 6))
    return shape, shape.spectrum(12).eigenvectors, descriptors


def test_multiplication_operators_in_blocks_equal_phi_t_a_diag_f_phi(monkeypatch):
    shape, phi, f = shape_and_descriptors()
    monkeypatch.setattr(descriptor_map, "OPERATOR_BLOCK_BYTES", 8 * 6 * 12 * 50)  # blocks of 50 vertices
    operators = multiplication_operators(phi, shape.mass, f)
    for column in (0, 5):
        expected = phi.T @ (shape.mass[:, None] * f[:, [column]] * phi)
        assert np.allclose(operators[column], expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_orientation_operators_in_blocks_equal_the_per_face_sum(monkeypatch):
    shape, phi, f = shape_and_descriptors()
    vertices, faces = shape.mesh.vertices, shape.mesh.faces
    whole = orientation_operators(vertices, faces, phi, f)
    monkeypatch.setattr(descriptor_map, "OPERATOR_BLOCK_BYTES", 8 * 6 * 12 * 70)  # blocks of 70 faces
    blocked = orientation_operators(vertices, faces, phi, f)
    normals, areas = face_normals_and_areas(vertices, faces)
    grad_f = face_gradients(vertices, faces, f[:, [2]])[:, :, 0]
    grad_f /= np.linalg.norm(grad_f, axis=1, keepdims=True)
    direction = np.cross(normals, grad_f)
    along = np.einsum("md,mdk->mk", direction, face_gradients(vertices, faces, phi))
    expected = (phi[faces].mean(axis=1) * areas[:, None]).T @ along
    assert np.allclose(blocked, whole, rtol=0, atol=1e-12 * np.abs(whole).max())
    assert np.allclose(blocked[2], expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_face_gradients_of_a_linear_function_are_its_tangential_part():
    shape, _, _ = shape_and_descriptors()
    vertices, faces = shape.mesh.vertices, shape.mesh.faces
    slopes = np.array([[0.3, -1.2], [2.0, 0.5], [-0.7, 0.1]])  # two linear functions x ↦ x · a
    gradients = face_gradients(vertices, faces, vertices @ slopes)  # m × 3 × 2
    normals, _ = face_normals_and_areas(vertices, faces)
    for j in range(2):
        a = slopes[:, j]
        tangential = a[None, :] - (normals @ a)[:, None] * normals
        assert np.allclose(gradients[:, :, j], tangential, rtol=0, atol=1e-9)


def test_minimise_solves_positive_and_indefinite_forms():
    """Cholesky for the positive definite energies, LU where the form is not positive: both solve Q v = r."""
    from ib_addon.descriptor_map import minimise

    rng = np.random.default_rng(3)
    a = rng.standard_normal((12, 20))
    positive = a @ a.T
    indefinite = positive - 3.0 * np.trace(positive) / 12 * np.eye(12)
    rhs = rng.standard_normal(12)
    for q in (positive, indefinite):
        v = minimise(q, rhs, (3, 4)).reshape(-1)
        assert np.allclose(q @ v, rhs, atol=1e-6 * np.abs(rhs).max())


def documented_energy(c, a, b, eig_m, eig_n, d_m, d_n, o_m, o_n, weights, sign):
    """E(C) of the module docstring, term by term, with the orientation term's scale chosen as
    :func:`descriptor_map_energy` documents (at C = I it weighs as much as the other terms together)."""
    w_d, w_l, w_c, w_o = weights
    gaps = (eig_n[:, None] - eig_m[None, :]) ** 2

    def others(m):
        return (w_d * np.sum((m @ a - b) ** 2) + w_l * np.sum(gaps * m**2) / gaps.sum()
                + w_c * sum(np.sum((m @ x - y @ m) ** 2) for x, y in zip(d_m, d_n)))

    def orientation(m, s):
        return sum(np.sum((m @ x - s * y @ m) ** 2) for x, y in zip(o_m, o_n))

    identity = np.eye(*c.shape)
    scale = w_o * others(identity) / orientation(identity, 1.0)
    return others(c) + scale * orientation(c, sign)


def test_the_energy_form_is_the_documented_sum_of_terms():
    """vᵀ Q v − 2 rᵀ v + w_d ‖B‖² equals E(C) evaluated from its definition at random maps, for both orientations,
    on a non-square map (k_N = 4, k_M = 5)."""
    from ib_addon.descriptor_map import descriptor_map_energy

    rng = np.random.default_rng(4)
    k_m, k_n, p, q = 5, 4, 7, 3
    a, b = rng.standard_normal((k_m, p)), rng.standard_normal((k_n, p))
    eig_m, eig_n = np.sort(rng.random(k_m)), np.sort(rng.random(k_n))
    d_m, d_n = rng.standard_normal((q, k_m, k_m)), rng.standard_normal((q, k_n, k_n))
    o_m, o_n = rng.standard_normal((q, k_m, k_m)), rng.standard_normal((q, k_n, k_n))
    weights = (1e-1, 1e-3, 1.0, 1.0)
    preserving, reversing, rhs = descriptor_map_energy(a, b, eig_m, eig_n, d_m, d_n, o_m, o_n, weights)
    for form, sign in ((preserving, 1.0), (reversing, -1.0)):
        for _ in range(3):
            c = rng.standard_normal((k_n, k_m))
            v = c.reshape(-1)
            energy = v @ form @ v - 2 * rhs @ v + weights[0] * np.sum(b**2)
            assert np.isclose(energy, documented_energy(c, a, b, eig_m, eig_n, d_m, d_n, o_m, o_n, weights, sign))
