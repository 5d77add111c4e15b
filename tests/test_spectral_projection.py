"""The refinement of a vertex map to points inside the source's triangles."""

import numpy as np
import trimesh

from ib_addon.spectral_projection import BLOCK_PAIRS, best_on_triangles, corner_grams, refine_to_triangles


def test_the_best_point_of_a_triangle_matches_a_dense_search():
    rng = np.random.default_rng(0)
    steps = np.linspace(0, 1, 201)
    u, v = np.meshgrid(steps, steps)
    inside = u + v <= 1
    grid = np.stack([1 - u[inside] - v[inside], u[inside], v[inside]], axis=1)  # barycentric samples
    for _ in range(20):
        corners = rng.normal(size=(3, 5))  # a triangle in 5 dimensions
        query = rng.normal(size=5) * rng.choice([0.3, 3.0])
        grams = corner_grams(corners, np.array([[0, 1, 2]]))
        lam, value = best_on_triangles(grams, (corners @ query)[None, :])
        searched = np.min(np.sum((grid @ corners - query) ** 2, axis=1)) - query @ query
        assert np.all(lam >= -1e-12) and abs(lam.sum() - 1) < 1e-12
        assert value[0] <= searched + 1e-9 and value[0] >= searched - 1e-3
        assert np.isclose(value[0], np.sum((lam[0] @ corners - query) ** 2) - query @ query)


def test_points_inside_triangles_are_found_with_their_barycentric_coordinates():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    rng = np.random.default_rng(1)
    weights = rng.dirichlet([2.0, 2.0, 2.0], size=len(faces))
    points = np.einsum("fc,fcd->fd", weights, vertices[faces])  # one point in each flat triangle
    start = faces[np.arange(len(faces)), np.argmax(weights, axis=1)]  # matched to its heaviest corner
    pull_back = refine_to_triangles(vertices, points, faces, start)
    assert np.allclose(pull_back.sum(axis=1), 1.0)
    assert np.allclose(pull_back @ vertices, points, atol=1e-9)


def test_a_vertex_with_thousands_of_triangles_is_refined_in_blocks():
    """A fan: every target vertex matched to the hub, whose triangles outnumber a block."""
    count = BLOCK_PAIRS // 4
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    rim = np.stack([np.cos(angles), np.sin(angles), np.zeros(count)], axis=1)
    vertices = np.vstack([[0.0, 0.0, 0.0], rim])
    faces = np.stack([np.zeros(count, dtype=int), 1 + np.arange(count), 1 + (np.arange(count) + 1) % count], axis=1)
    targets = 0.5 * rim[:: count // 8]
    pull_back = refine_to_triangles(vertices, targets, faces, np.zeros(len(targets), dtype=int))
    assert np.allclose(pull_back @ vertices, targets, atol=1e-9)
