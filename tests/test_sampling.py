"""Farthest-point sampling: the fast update gives exactly the samples of plain bounded Dijkstra."""

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh
from scipy.sparse.csgraph import dijkstra

from ib_addon import sampling
from ib_addon.sampling import NeighbourTable, edge_graph, farthest_point_samples, mesh_edges
from ib_addon.shape import Shape

from map_shapes import lumpy_sphere


def reference_fps(graph, count, seed=0):
    """The textbook version: one Dijkstra per sample, bounded by the covering radius."""
    n = graph.shape[0]
    rng = np.random.default_rng(seed)
    samples = [int(rng.integers(n))]
    nearest = dijkstra(graph, directed=False, indices=samples[0])
    for _ in range(1, count):
        nxt = int(np.argmax(nearest))
        samples.append(nxt)
        radius = nearest[nxt]
        dist = dijkstra(graph, directed=False, indices=nxt, limit=radius if np.isfinite(radius) else np.inf)
        np.minimum(nearest, dist, out=nearest)
    return np.array(samples)


def bumpy_graph(subdivisions=4):
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    v = mesh.vertices * (1 + 0.2 * np.sin(4 * mesh.vertices[:, [0]]))
    return edge_graph(v, mesh.faces)


@pytest.mark.parametrize("seed", [0, 3])
def test_same_samples_as_reference(seed):
    graph = bumpy_graph()
    count = 300  # many steps run through the local relaxation
    assert np.array_equal(farthest_point_samples(graph, count, seed), reference_fps(graph, count, seed))


def test_every_component_gets_samples():
    a = trimesh.creation.icosphere(subdivisions=2)
    mesh = trimesh.util.concatenate([a, trimesh.Trimesh(a.vertices + 5, a.faces)])
    graph = edge_graph(mesh.vertices, mesh.faces)
    samples = farthest_point_samples(graph, 10)
    half = a.vertices.shape[0]
    assert np.any(samples < half) and np.any(samples >= half)
    assert np.array_equal(samples, reference_fps(graph, 10))


def test_relaxation_matches_dijkstra_value_for_value():
    graph = bumpy_graph(3)
    n = graph.shape[0]
    earlier = dijkstra(graph, directed=False, indices=[0, 100, 400], min_only=True)
    expected = np.minimum(earlier, dijkstra(graph, directed=False, indices=250))
    nearest = np.append(earlier, -np.inf)
    NeighbourTable(graph).relax(nearest, 250)
    assert np.array_equal(nearest[:n], expected)
    assert nearest[n] == -np.inf
    assert np.count_nonzero(expected < earlier) > 10


def test_neighbour_table_lists_the_edges_padded_with_an_extra_vertex():
    graph = bumpy_graph(1)
    n = graph.shape[0]
    table = NeighbourTable(graph)
    rows = np.repeat(np.arange(n + 1), table.neighbours.shape[1])
    real = table.neighbours.ravel() < n
    rebuilt = sp.csr_matrix((table.lengths.ravel()[real], (rows[real], table.neighbours.ravel()[real])), shape=(n, n))
    assert (rebuilt != graph).nnz == 0
    assert np.all(np.isinf(table.lengths.ravel()[~real])) and np.all(table.neighbours[n] == n)


@pytest.mark.parametrize("share", [0.0, 1.0])
def test_dijkstra_only_and_relaxation_only_give_the_same_samples(share, monkeypatch):
    graph = bumpy_graph()
    monkeypatch.setattr(sampling, "WAVE_SHARE", share)  # 0: Dijkstra every step; 1: relaxation from step 2
    assert np.array_equal(farthest_point_samples(graph, 200, 1), reference_fps(graph, 200, 1))


@pytest.mark.parametrize("share", [0.0, 1.0])
def test_ties_go_to_the_lowest_index(share, monkeypatch):
    monkeypatch.setattr(sampling, "WAVE_SHARE", share)
    side = 12  # unit-length grid graph: many vertices at exactly the same distance
    index = np.arange(side * side).reshape(side, side)
    edges = np.concatenate([np.stack([index[:, :-1].ravel(), index[:, 1:].ravel()], 1), np.stack([index[:-1].ravel(), index[1:].ravel()], 1)])
    graph = sp.coo_matrix((np.ones(2 * len(edges)), (np.concatenate(edges.T), np.concatenate(edges.T[::-1]))), shape=(side**2,) * 2).tocsr()
    for seed in range(3):
        assert np.array_equal(farthest_point_samples(graph, 40, seed), reference_fps(graph, 40, seed))


def test_mesh_edges_lists_each_edge_once_in_lexicographic_order():
    mesh = trimesh.creation.icosphere(2)
    faces = mesh.faces[np.random.default_rng(0).permutation(len(mesh.faces))]
    edges = mesh_edges(faces)
    expected = np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)
    assert np.array_equal(edges, expected)
    assert edges.shape[0] == len(mesh.edges_unique)  # closed surface: E = 3F / 2
    graph = edge_graph(mesh.vertices, faces)
    assert graph.nnz == 2 * edges.shape[0]
    assert np.array_equal(mesh_edges(np.zeros((0, 3), dtype=np.int64)), np.zeros((0, 2), dtype=np.int64))


def test_uniform_cells_give_each_vertex_its_nearest_drawn_vertex():
    from ib_addon.sampling import uniform_cells

    shape = Shape(*lumpy_sphere(3))
    rows, nearest = uniform_cells(shape.graph, 60, seed=4)
    assert rows.size == 60 and np.all(np.diff(rows) > 0)
    distances = dijkstra(shape.graph, directed=False, indices=rows)  # 60 × n
    own = distances[np.searchsorted(rows, nearest), np.arange(shape.vertex_count)]
    assert np.all(np.isin(nearest, rows)) and np.allclose(own, distances.min(axis=0))
    assert shape.cells(60) is shape.cells(60)  # kept with the shape
    # a piece no drawn vertex reaches: its vertices are rows of their own
    big, small = trimesh.creation.icosphere(3), trimesh.creation.icosphere(1)
    mesh = trimesh.util.concatenate([big, trimesh.Trimesh(small.vertices + 5, small.faces)])
    two = Shape(mesh.vertices, mesh.faces)
    from scipy.sparse.csgraph import connected_components

    _, piece = connected_components(two.graph, directed=False)
    for seed in range(5):
        rows, nearest = uniform_cells(two.graph, 3, seed=seed)
        assert np.all(np.isin(nearest, rows)) and np.array_equal(piece[nearest], piece)
