"""Point maps and functional maps (ib_addon.maps): conversions, nearest neighbours, surface patches."""

import numpy as np
import pytest
import trimesh

from ib_addon import maps
from ib_addon.errors import InputError
from ib_addon.maps import SurfacePatches, functional_map_from_p2p, nearest_neighbours, nearest_on_surface, p2p_from_functional_map, validate_p2p
from ib_addon.shape import Shape

from map_shapes import lumpy_sphere


def test_p2p_to_functional_map_and_back_recovers_identity():
    vertices, faces = lumpy_sphere(3)
    shape = Shape(vertices, faces)
    phi = shape.spectrum(40).eigenvectors
    identity = np.arange(shape.vertex_count)
    c = functional_map_from_p2p(phi, shape.mass, phi, identity)
    assert np.allclose(c, np.eye(40), atol=1e-8)
    back = p2p_from_functional_map(c, phi, phi)
    assert np.mean(back == identity) > 0.95

def test_nearest_neighbours_matches_brute_force_in_low_and_high_dimension():
    rng = np.random.default_rng(0)
    for dim in (3, 40):
        points, queries = rng.normal(size=(700, dim)), rng.normal(size=(300, dim))
        brute = np.argmin(((queries[:, None, :] - points[None]) ** 2).sum(-1), axis=1)
        assert np.array_equal(nearest_neighbours(points, queries), brute)

def test_surface_patches_cover_every_vertex_and_search_their_neighbourhood(monkeypatch):
    monkeypatch.setattr(maps, "PATCH_VERTICES", 60)
    shape = Shape(*lumpy_sphere(4))
    patches = SurfacePatches(shape.graph)
    n = shape.vertex_count
    assert patches.labels.shape == (n,) and patches.labels.min() >= 0
    assert 10 < patches.count < 60
    assert sorted(np.concatenate(patches.members).tolist()) == list(range(n))
    # each answer is the nearest among the start's patch and the patches touching it
    rng = np.random.default_rng(0)
    points, queries = rng.normal(size=(n, 5)), rng.normal(size=(300, 5))
    start = rng.integers(n, size=300)
    found = patches.nearest(points, queries, start)
    for q in range(0, 300, 37):
        near = np.isin(patches.labels, patches.touching[patches.labels[start[q]]].indices)
        allowed = np.flatnonzero(near)
        assert found[q] == allowed[np.argmin(((points[allowed] - queries[q]) ** 2).sum(1))]

def test_surface_patches_search_from_a_start_can_jump_to_the_jump_vertices(monkeypatch):
    monkeypatch.setattr(maps, "PATCH_VERTICES", 60)
    monkeypatch.setattr(maps, "JUMP_VERTICES", 50)
    shape = Shape(*lumpy_sphere(4))
    patches = SurfacePatches(shape.graph)
    assert patches.jumps.size == 50 and np.unique(patches.jumps).size == 50
    rng = np.random.default_rng(1)
    points = rng.normal(size=(shape.vertex_count, 6))
    targets = patches.jumps[rng.integers(50, size=200)]
    start = rng.integers(shape.vertex_count, size=200)  # mostly far from the targets
    local = patches.nearest(points, points[targets], start)
    found = patches.nearest(points, points[targets], start, jumps=True)
    assert np.array_equal(found, targets)
    assert np.mean(local == targets) < 0.5
    # otherwise the local answer stands whenever it is at least as close
    queries = rng.normal(size=(200, 6))
    found = patches.nearest(points, queries, start, jumps=True)
    local = patches.nearest(points, queries, start)
    best_jump = patches.jumps[np.argmin(((queries[:, None] - points[patches.jumps][None]) ** 2).sum(-1), axis=1)]
    distance = lambda chosen: ((points[chosen] - queries) ** 2).sum(1)
    assert np.allclose(distance(found), np.minimum(distance(local), distance(best_jump)), rtol=1e-5)

def test_surface_patches_give_unreached_pieces_a_patch_of_their_own(monkeypatch):
    big, small = trimesh.creation.icosphere(3), trimesh.creation.icosphere(1)
    mesh = trimesh.util.concatenate([big, trimesh.Trimesh(small.vertices + 5, small.faces)])
    shape = Shape(mesh.vertices, mesh.faces)
    monkeypatch.setattr(maps, "PATCH_VERTICES", 700)
    patches = SurfacePatches(shape.graph)  # one centre for 684 vertices: one piece is unreached
    assert sorted(np.bincount(patches.labels).tolist()) == [42, 642]
    points = np.random.default_rng(0).normal(size=(shape.vertex_count, 4))
    rows = np.r_[500:600, 650:684]  # both pieces
    found = patches.nearest(points, points[rows], rows)
    assert np.array_equal(found, rows)  # each query is one of the points, in its start's patch

def test_nearest_on_surface_above_the_exhaustive_limit_finds_a_smooth_embedding(monkeypatch):
    shape = Shape(*lumpy_sphere(4))
    phi = shape.spectrum(30).eigenvectors
    truth = np.random.default_rng(1).permutation(shape.vertex_count)
    monkeypatch.setattr(maps, "PATCH_VERTICES", 100)
    monkeypatch.setattr(maps, "EXHAUSTIVE_PAIRS", 10)  # force the patch search
    seeds = np.arange(0, shape.vertex_count, 9)
    found = nearest_on_surface(phi, phi[truth], SurfacePatches(shape.graph), seeds=seeds)
    assert np.mean(found == truth) > 0.99
    assert np.array_equal(nearest_on_surface(phi, phi[truth]), nearest_neighbours(phi, phi[truth]))  # no patches: exhaustive

def test_descent_along_the_edges_ends_at_a_local_minimum_and_finds_vertices_of_a_sphere():
    sphere = trimesh.creation.icosphere(4)
    shape = Shape(sphere.vertices, sphere.faces)
    patches = SurfacePatches(shape.graph)
    rng = np.random.default_rng(2)
    n = shape.vertex_count
    # the vertices' own positions: greedy descent on the sphere reaches each from anywhere
    targets = rng.integers(n, size=300)
    found = patches.descend(shape.mesh.vertices, shape.mesh.vertices[targets], rng.integers(n, size=300))
    assert np.array_equal(found, targets)
    # any embedding: no neighbour of the answer is closer, and never farther than the start
    points, queries = rng.normal(size=(n, 6)), rng.normal(size=(300, 6))
    start = rng.integers(n, size=300)
    found = patches.descend(points, queries, start)
    distance = lambda chosen, q: ((points[chosen] - queries[q]) ** 2).sum(-1)
    graph = shape.graph.tocsr()
    for q in range(300):
        neighbours = graph.indices[graph.indptr[found[q]] : graph.indptr[found[q] + 1]]
        assert distance(neighbours, q).min() >= distance(found[q], q) - 1e-5
        assert distance(found[q], q) <= distance(start[q], q) + 1e-5

def test_thinned_patches_answer_among_their_vertices_only(monkeypatch):
    monkeypatch.setattr(maps, "PATCH_VERTICES", 60)
    monkeypatch.setattr(maps, "JUMP_VERTICES", 30)
    shape = Shape(*lumpy_sphere(4))
    patches = SurfacePatches(shape.graph)
    thin = patches.thinned(500)
    assert patches.thinned(500) is thin and patches.thinned(10**6) is patches
    kept = np.concatenate(thin.members)
    assert 500 <= kept.size <= 530 and np.all(np.isin(thin.jumps, kept))  # the jumps stay candidates
    rng = np.random.default_rng(3)
    points, queries = rng.normal(size=(shape.vertex_count, 5)), rng.normal(size=(200, 5))
    start = rng.integers(shape.vertex_count, size=200)
    found = thin.nearest(points, queries, start)
    assert np.all(np.isin(found, kept))
    for q in range(0, 200, 23):
        near = np.isin(patches.labels, patches.touching[patches.labels[start[q]]].indices)
        allowed = np.intersect1d(np.flatnonzero(near), kept)
        assert found[q] == allowed[np.argmin(((points[allowed] - queries[q]) ** 2).sum(1))]

def test_validate_p2p_rejects_bad_maps_and_accepts_minus_one():
    assert validate_p2p([0, 1, -1], 3, 2).tolist() == [0, 1, -1]
    with pytest.raises(InputError):
        validate_p2p([0, 5], 2, 3)
    with pytest.raises(InputError):
        validate_p2p([0.5, 1], 2, 3)
