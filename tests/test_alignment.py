"""Closest points on triangles and ICP (ib_addon.alignment)."""

import numpy as np
import trimesh

from ib_addon.alignment import SurfaceIndex, closest_points_on_triangles, icp_align

from map_shapes import lumpy_sphere


def test_closest_points_on_triangles_beats_dense_sampling():
    rng = np.random.default_rng(2)
    a, b, c = rng.normal(size=(3, 3))
    uv = rng.random((20000, 2))
    uv = uv[uv.sum(1) <= 1]
    samples = a + uv[:, :1] * (b - a) + uv[:, 1:] * (c - a)
    queries = rng.normal(size=(60, 3)) * 2
    w = closest_points_on_triangles(queries, *(np.repeat(p[None], 60, 0) for p in (a, b, c)))
    assert np.allclose(w.sum(1), 1) and np.all(w >= 0)
    exact = np.linalg.norm(w @ np.stack([a, b, c]) - queries, axis=1)
    sampled = np.linalg.norm(queries[:, None] - samples[None], axis=2).min(1)
    assert np.all(exact <= sampled + 1e-12) and np.all(sampled - exact < 0.05)

def test_surface_index_finds_the_closest_triangle():
    sphere = trimesh.creation.icosphere(2)
    queries = np.random.default_rng(3).normal(size=(200, 3)) * 0.8
    hit = SurfaceIndex(sphere.vertices, sphere.faces).closest(queries)
    tri = sphere.vertices[sphere.faces]
    every = []
    for q in queries:
        w = closest_points_on_triangles(np.repeat(q[None], len(tri), 0), tri[:, 0], tri[:, 1], tri[:, 2])
        every.append(np.linalg.norm(np.einsum("ij,ijk->ik", w, tri) - q, axis=1).min())
    assert np.allclose(hit.distance, every, atol=1e-12)

def test_surface_index_gives_the_same_points_in_blocks_and_threads(monkeypatch):
    """Blocks of ``CLOSEST_BLOCK`` points in threads: every answer as from one block (docs/performance.md)."""
    from ib_addon import alignment

    vertices, faces = lumpy_sphere(3)
    queries = np.random.default_rng(4).normal(size=(3001, 3))
    index = SurfaceIndex(vertices, faces)
    whole = index.closest(queries)
    monkeypatch.setattr(alignment, "CLOSEST_BLOCK", 250)  # 13 unequal-sized blocks
    monkeypatch.setattr(alignment, "CLOSEST_SPLIT", 100)
    monkeypatch.setattr(alignment.os, "cpu_count", lambda: 3)
    blocked = index.closest(queries)
    for name in ("face", "weights", "position", "distance"):
        assert np.array_equal(getattr(blocked, name), getattr(whole, name)), name
    assert whole.face.shape == (3001,) and index.closest(np.zeros((0, 3))).face.shape == (0,)

def test_icp_undoes_a_similarity_transform():
    vertices, faces = lumpy_sphere(2)
    rotation = trimesh.transformations.rotation_matrix(0.25, [1, 2, 3])[:3, :3]
    moved = 1.3 * vertices @ rotation.T + [0.3, -0.2, 0.1]
    alignment = icp_align(moved, SurfaceIndex(vertices, faces), scale=True)
    assert abs(alignment.scale - 1 / 1.3) < 0.01
    assert np.abs(alignment.apply(moved) - vertices).max() < 0.02
