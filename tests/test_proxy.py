"""Proxies for large meshes: grid clustering, lifting a proxy's point map, and the intrinsic map through proxies."""

import numpy as np
import pytest
import trimesh

from ib_addon import InputError, Shape
from ib_addon.correspondence import IntrinsicOptions, estimate_map
from ib_addon.correspondence.proxies import uses_proxy
from ib_addon.proxy import grid_clusters, lift_point_map, proxy_mesh
from shapes import star


@pytest.mark.parametrize("count", [300, 2000])
def test_grid_clusters_reach_about_the_count_asked_for(count):
    mesh = trimesh.creation.icosphere(subdivisions=5)  # 10 242 vertices
    vertices, faces = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    cluster, coarse = grid_clusters(vertices, faces, count)
    used = np.unique(cluster[cluster >= 0])
    assert abs(used.size - count) <= 0.05 * count
    assert np.array_equal(used, np.arange(used.size))  # numbered from 0
    assert coarse.min() >= 0 and coarse.max() == used.size - 1
    assert np.all((coarse[:, 0] != coarse[:, 1]) & (coarse[:, 1] != coarse[:, 2]) & (coarse[:, 0] != coarse[:, 2]))
    again, coarse_again = grid_clusters(vertices, faces, count)
    assert np.array_equal(cluster, again) and np.array_equal(coarse, coarse_again)


def test_the_proxy_mesh_gives_every_vertex_a_nearby_proxy_vertex():
    shape = Shape(*star())
    vertices, faces = shape.mesh.vertices, shape.mesh.faces
    proxy_vertices, proxy_faces, cluster = proxy_mesh(vertices, faces, shape.graph, 500)
    assert abs(proxy_vertices.shape[0] - 500) <= 25
    assert cluster.min() >= 0 and cluster.max() < proxy_vertices.shape[0]
    spacing = np.sqrt(1.0 / 500)  # the shape has unit area
    assert np.linalg.norm(vertices - proxy_vertices[cluster], axis=1).max() < 2 * spacing
    assert np.unique(np.sort(proxy_faces, axis=1), axis=0).shape[0] == proxy_faces.shape[0]  # each triangle once
    assert Shape(proxy_vertices, proxy_faces, weld=False).vertex_count == proxy_vertices.shape[0]


def test_proxy_cells_stay_on_their_sheet_where_grid_cells_would_join_two():
    """Two parallel squares 0.02 apart, each a grid of 40 × 40 vertices: grid cells of side ~0.1 join the
    two sheets; cells along the edges never do, so the proxy stays in two pieces."""
    side = np.linspace(0.0, 1.0, 40)
    x, y = np.meshgrid(side, side)
    flat = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    quads = np.array([[i * 40 + j, i * 40 + j + 1, (i + 1) * 40 + j + 1, (i + 1) * 40 + j] for i in range(39) for j in range(39)])
    one = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    vertices = np.concatenate([flat, flat + [0.0, 0.0, 0.02]])
    faces = np.concatenate([one, one + flat.shape[0]])
    from ib_addon.sampling import edge_graph, mesh_edges

    graph = edge_graph(vertices, faces, mesh_edges(faces))
    _, _, cluster = proxy_mesh(vertices, faces, graph, 100)
    sheet = np.repeat([0, 1], flat.shape[0])
    assert all(np.unique(sheet[cluster == c]).size == 1 for c in np.unique(cluster))
    grid, _ = grid_clusters(vertices, faces, 100)
    assert any(np.unique(sheet[grid == c]).size == 2 for c in np.unique(grid[grid >= 0]))


def test_a_lifted_map_sends_each_cluster_to_the_source_vertex_nearest_its_match():
    source = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]])
    source_proxy = np.array([[0.1, 0, 0], [2.9, 0, 0]])
    target_proxy = np.array([[0.0, 1, 0], [1.0, 1, 0], [5.0, 1, 0]])
    proxy_p2p = np.array([1, -1, 0])  # target proxy vertex 1 has no match: it takes that of vertex 0, its nearest
    target_cluster = np.array([0, 0, 1, 2, 2])
    lifted = lift_point_map(proxy_p2p, target_cluster, target_proxy, source, source_proxy)
    assert lifted.tolist() == [3, 3, 3, 0, 0]


def test_the_intrinsic_map_through_proxies_finds_the_curled_star():
    """A re-indexed, curled star (2562 vertices) through proxies of about 600: as good as the map on the
    star itself, and the proxies' figures in the report."""
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    order = np.random.default_rng(1).permutation(len(curled))
    source, target = Shape(vertices, faces), Shape(curled[order], np.argsort(order)[faces])
    errors = {}
    for choice in ("on", "off"):
        estimate = estimate_map(source, target, 30, 30, "intrinsic", options=IntrinsicOptions(proxy=choice, proxy_vertices=600))
        errors[choice] = np.linalg.norm(vertices[estimate.p2p] - vertices[order], axis=1)  # target i is source order[i]
        assert np.mean(errors[choice] < 0.3) > 0.95
    assert estimate.quality.proxy is None
    through = estimate_map(source, target, 30, 30, "intrinsic", options=IntrinsicOptions(proxy="on", proxy_vertices=600))
    proxies = through.quality.proxy
    assert all(abs(n - 600) <= 30 for n in proxies.vertices)
    assert proxies.estimate.automatic_landmarks == 6  # the full estimate ran on the proxies
    assert proxies.estimate.direction is not None
    assert np.median(errors["on"]) < 2 * np.median(errors["off"]) + 0.02


def test_the_proxies_apply_only_where_asked_and_where_a_mesh_is_larger_than_a_proxy():
    small, large = Shape(*star()), Shape(*star(bend=0.1))
    assert not uses_proxy(IntrinsicOptions(), small, large)  # auto: above twice proxy_vertices (30K)
    assert uses_proxy(IntrinsicOptions(proxy_vertices=1000), small, large)  # 2562 > 2 · 1000
    assert not uses_proxy(IntrinsicOptions(proxy_vertices=1300), small, large)  # 2562 < 2 · 1300: its own proxy
    assert uses_proxy(IntrinsicOptions(proxy="on", proxy_vertices=600), small, large)
    assert not uses_proxy(IntrinsicOptions(proxy="on"), small, large)  # 2562 vertices: no coarser copy to make
    assert not uses_proxy(IntrinsicOptions(proxy="off", proxy_vertices=600), small, large)
    with pytest.raises(InputError, match="proxy must be one of"):
        estimate_map(small, large, 30, 30, "intrinsic", options=IntrinsicOptions(proxy="sometimes"))


def test_a_shape_not_much_larger_than_a_proxy_is_its_own_proxy():
    from ib_addon.correspondence.proxies import PROXY_KEEP_FACTOR, shape_proxy

    points, faces = star()
    # every vertex twice in the input, each triangle using one copy or the other: welded into one mesh
    doubled = np.concatenate([points, points])
    shape = Shape(doubled, np.where(np.arange(len(faces))[:, None] % 2 == 0, faces, faces + len(points)))
    assert shape.input_vertex_count == 2 * shape.vertex_count
    shape.spectrum(10)
    itself, cluster, vertices = shape_proxy(shape, shape.vertex_count // PROXY_KEEP_FACTOR)
    assert itself.input_vertex_count == itself.vertex_count == shape.vertex_count  # its inputs are the active vertices
    assert np.array_equal(cluster, np.arange(shape.vertex_count)) and np.allclose(itself.mesh.vertices, shape.mesh.vertices)
    assert itself.spectrum_k == 10  # the spectrum it had, not a new one
    coarse, cluster, vertices = shape_proxy(shape, 600)
    assert coarse is not shape and coarse.vertex_count == vertices.shape[0] and cluster.shape == (shape.vertex_count,)
    assert shape_proxy(shape, 600)[0] is coarse  # kept with the shape
