"""Correspondence: conversions, closest points, landmarks, spatial / intrinsic / auto maps."""

import numpy as np
import pytest
import trimesh
from scipy.sparse.csgraph import dijkstra

from ib_addon.alignment import SurfaceIndex, closest_points_on_triangles, icp_align
from ib_addon.correspondence import IntrinsicOptions, estimate_map, intrinsic_candidates, map_quality, same_topology
from ib_addon.errors import InputError
from ib_addon.landmarks import landmarks_from_groups, load_landmarks, parse_landmarks
from ib_addon import maps
from ib_addon.maps import (
    SurfacePatches,
    functional_map_from_p2p,
    nearest_neighbours,
    nearest_on_surface,
    p2p_from_functional_map,
    validate_p2p,
)
from ib_addon.orientation import orientation_score, outward_faces, vertex_normals
from ib_addon.shape import Shape


def lumpy_sphere(subdivisions=3, mirror_symmetric=False):
    """A sphere with bumps; without ``mirror_symmetric`` it has no symmetry at all."""
    sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
    x, y, z = sphere.vertices.T
    bump = 0.35 * y + 0.25 * z**2 + 0.2 * np.exp(-8 * ((y - 0.6) ** 2 + (z - 0.6) ** 2))
    if not mirror_symmetric:
        bump = bump + 0.3 * x * (y + 0.5) + 0.15 * x
    vertices = sphere.vertices * (1.0 + bump)[:, None] * [1.0, 1.8, 1.0]
    return vertices, sphere.faces


def permuted(vertices, faces, seed=0):
    """The same mesh with its vertices re-indexed; ``order[new] = old``."""
    order = np.random.default_rng(seed).permutation(len(vertices))
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    return vertices[order], inverse[faces], order


def bend(vertices, radius=3.0):
    """Roll the long (y) axis onto a circle of ``radius``: a near-isometric bend."""
    x, y, z = vertices.T
    return np.stack([x, (radius - z) * np.sin(y / radius), radius - (radius - z) * np.cos(y / radius)], 1)


def geodesic_error(shape, p2p, truth, count=150):
    rows = np.random.default_rng(1).choice(len(truth), size=count, replace=False)
    d = dijkstra(shape.graph, directed=False, indices=truth[rows])
    return float(d[np.arange(count), p2p[rows]].mean())


# ---------------------------------------------------------------- conversions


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


def test_intrinsic_map_on_thinned_searches_matches_the_full_one(monkeypatch):
    """Above ``THINNING_ABOVE_VERTICES`` vertices the map's searches and rounds run on samples (docs/correspondence.md)."""
    vertices, faces = lumpy_sphere(4)
    new_vertices, new_faces, order = permuted(bend(vertices), faces)
    monkeypatch.setattr(maps, "PATCH_VERTICES", 120)
    monkeypatch.setattr(maps, "EXHAUSTIVE_PAIRS", 10)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    full = estimate_map(source, target, 40, 40, "intrinsic")
    monkeypatch.setattr(maps, "THINNED_VERTICES", 600)
    monkeypatch.setattr(maps, "THINNING_ABOVE_VERTICES", 1200)  # 2562 vertices: the large-mesh path
    calls = []
    original = SurfacePatches.descend
    monkeypatch.setattr(SurfacePatches, "descend", lambda *a, **k: calls.append(1) or original(*a, **k))
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    thinned = estimate_map(source, target, 40, 40, "intrinsic")
    assert calls and ("cells", 600) in target.derived
    assert geodesic_error(source, thinned.p2p, order) < 1.2 * geodesic_error(source, full.p2p, order) + 0.005


def test_validate_p2p_rejects_bad_maps_and_accepts_minus_one():
    assert validate_p2p([0, 1, -1], 3, 2).tolist() == [0, 1, -1]
    with pytest.raises(InputError):
        validate_p2p([0, 5], 2, 3)
    with pytest.raises(InputError):
        validate_p2p([0.5, 1], 2, 3)


# ---------------------------------------------------------------- closest points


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


# ---------------------------------------------------------------- landmarks


def test_landmark_file_parsing(tmp_path):
    text = "# source target\n0 5\n\n3\t2  # a comment\n7,1\n"
    assert parse_landmarks(text, 10, 10).tolist() == [[0, 5], [3, 2], [7, 1]]
    path = tmp_path / "lm.txt"
    path.write_text(text)
    assert load_landmarks(path, 10, 10).shape == (3, 2)


@pytest.mark.parametrize(
    "text, message",
    [("0 1 2\n", "line 1"), ("a b\n", "integers"), ("0 1\n3 12\n", "line 2: target index 12 out of range"),
     ("-1 0\n", "out of range"), ("0 1\n2 1\n", "more than one landmark")],
)
def test_bad_landmark_lines_are_input_errors(text, message):
    with pytest.raises(InputError, match=message):
        parse_landmarks(text, 10, 10)


def test_missing_landmark_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="not found"):
        load_landmarks(tmp_path / "none.txt")


def test_landmarks_from_vertex_groups_match_by_name():
    source = {"landmark_head": np.array([0, 0, 1.0]), "landmark_hand": np.array([1.0, 0, 0]), "arm": np.ones(3)}
    target = {"landmark_hand": np.array([0, 0.5, 0.2]), "landmark_head": np.array([0.9, 0, 0])}
    assert landmarks_from_groups(source, target).tolist() == [[0, 1], [2, 0]]


@pytest.mark.parametrize("side", ["source", "target"])
def test_two_landmark_groups_on_one_vertex_are_refused(side):
    one, other = {"landmark_a": np.array([0, 1.0, 0]), "landmark_b": np.array([0, 0.9, 0.1])}, {
        "landmark_a": np.array([1.0, 0, 0]),
        "landmark_b": np.array([0, 0, 1.0]),
    }
    source, target = (one, other) if side == "source" else (other, one)
    with pytest.raises(InputError, match=f"'landmark_a' and 'landmark_b' mark the same {side} vertex 1"):
        landmarks_from_groups(source, target)


def test_landmark_array_with_a_target_vertex_twice_is_refused():
    from ib_addon.landmarks import validate_landmarks

    assert validate_landmarks([[0, 1], [0, 2]], 3, 3).tolist() == [[0, 1], [0, 2]]
    with pytest.raises(InputError, match="target vertex 2 has more than one landmark"):
        validate_landmarks([[0, 2], [1, 2]], 3, 3)


# ---------------------------------------------------------------- orientation


def test_orientation_score_tells_a_mirror_from_the_identity():
    vertices, faces = lumpy_sphere(2, mirror_symmetric=True)
    faces = outward_faces(vertices, faces)
    normals = vertex_normals(vertices, faces)
    areas = trimesh.Trimesh(vertices, faces, process=False).area_faces
    identity = np.arange(len(vertices))
    mirror = SurfaceIndex(vertices, faces).closest(vertices * [-1, 1, 1]).nearest_corner(faces)
    assert orientation_score(vertices, normals, faces, areas, identity) == 1.0
    assert orientation_score(vertices, normals, faces, areas, mirror) < 0.1


def test_outward_faces_repairs_flipped_triangles():
    sphere = trimesh.creation.icosphere(2)
    broken = sphere.faces.copy()
    broken[::3] = broken[::3, ::-1]
    fixed = outward_faces(sphere.vertices, broken[:, ::-1])
    assert np.array_equal(fixed, sphere.faces)


def test_outward_faces_repairs_every_piece_of_a_mesh_in_many_pieces():
    rng = np.random.default_rng(0)
    spheres = [trimesh.creation.icosphere(1) for _ in range(200)]
    mesh = trimesh.util.concatenate([trimesh.Trimesh(s.vertices + 10 * rng.normal(size=3), s.faces) for s in spheres])
    broken = mesh.faces.copy()
    flipped = rng.random(len(broken)) < 0.3
    broken[flipped] = broken[flipped][:, ::-1]
    fixed = outward_faces(mesh.vertices, broken)
    assert np.array_equal(fixed, mesh.faces)  # each piece wound consistently and outward, as built


# ---------------------------------------------------------------- modes


def test_spatial_recovers_a_vertex_permutation_that_identity_gets_wrong():
    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(vertices, faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    identity = estimate_map(source, target, 30, 30, "identity")
    assert np.mean(identity.p2p == order) < 0.01
    spatial = estimate_map(source, target, 30, 30, "spatial")
    assert np.array_equal(spatial.p2p, order)
    assert spatial.quality["mean_gap"] == 0.0


def test_spatial_on_another_connectivity_of_the_same_surface():
    coarse, fine = trimesh.creation.icosphere(3), trimesh.creation.icosphere(4)
    source, target = Shape(coarse.vertices, coarse.faces), Shape(fine.vertices, fine.faces)
    estimate = estimate_map(source, target, 30, 30, "spatial")
    truth = SurfaceIndex(coarse.vertices, coarse.faces).closest(fine.vertices).nearest_corner(coarse.faces)
    # same corner up to ties (fine vertices on coarse edge midpoints)
    gap = np.linalg.norm(coarse.vertices[estimate.p2p] - fine.vertices, axis=1)
    assert np.all(gap <= np.linalg.norm(coarse.vertices[truth] - fine.vertices, axis=1) + 1e-9)
    assert estimate.quality["max_gap"] < 0.01
    # C of the barycentric map is close to orthonormal in the low frequencies
    c = estimate.functional_map[:9, :9]  # degrees 0-2 of the sphere: whole eigenspaces
    assert np.abs(np.abs(np.linalg.svd(c, compute_uv=False)) - 1).max() < 0.05


def test_spatial_with_similarity_alignment_handles_a_moved_copy():
    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(vertices, faces)
    rotation = trimesh.transformations.rotation_matrix(0.2, [0, 1, 1])[:3, :3]
    moved = 2.0 * new_vertices @ rotation.T + [1.0, 0.0, 0.5]
    source, target = Shape(vertices, faces), Shape(moved, new_faces)
    estimate = estimate_map(source, target, 30, 30, "spatial", align="similarity")
    assert np.mean(estimate.p2p == order) > 0.95
    assert abs(estimate.quality["alignment"]["scale"] - 0.5) < 0.01


def test_intrinsic_recovers_a_bent_reindexed_shape():
    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(bend(vertices), faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    estimate = estimate_map(source, target, 40, 40, "intrinsic")
    assert estimate.mode == "intrinsic"
    assert geodesic_error(source, estimate.p2p, order) < 0.08  # a random map: about 0.5
    assert estimate.quality["orientation"] > 0.8
    # the pull-back of the output rules: barycentric points in the triangles around each matched vertex
    pull_back = estimate.pull_back.tocsr()
    assert pull_back.shape == (target.vertex_count, source.vertex_count)
    assert np.allclose(pull_back.sum(axis=1), 1.0) and pull_back.data.min() >= 0
    ring = source.edges
    near = set(map(tuple, ring)) | {(b, a) for a, b in ring}
    matched = estimate.p2p  # no loose vertices here: input and active indices agree
    for y in range(0, target.vertex_count, 37):
        corners = pull_back.indices[pull_back.indptr[y] : pull_back.indptr[y + 1]]
        assert all(c == matched[y] or (c, matched[y]) in near for c in corners)


def test_intrinsic_with_the_patch_search_matches_the_exhaustive_one(monkeypatch):
    vertices, faces = lumpy_sphere(4)  # 2562 vertices: the 1000 jump vertices are a sample
    new_vertices, new_faces, order = permuted(bend(vertices), faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    exhaustive = estimate_map(source, target, 40, 40, "intrinsic")
    monkeypatch.setattr(maps, "PATCH_VERTICES", 120)
    monkeypatch.setattr(maps, "EXHAUSTIVE_PAIRS", 10)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    local = estimate_map(source, target, 40, 40, "intrinsic")
    assert geodesic_error(source, local.p2p, order) < 1.2 * geodesic_error(source, exhaustive.p2p, order) + 0.005


def test_the_source_reflection_is_computed_once_per_shape(monkeypatch):
    from ib_addon import correspondence

    vertices, faces = lumpy_sphere(3, mirror_symmetric=True)
    shape = Shape(vertices, faces)
    oriented = outward_faces(shape.mesh.vertices, shape.mesh.faces)
    calls = []
    original = correspondence.self_symmetry
    monkeypatch.setattr(correspondence, "self_symmetry", lambda *args: calls.append(1) or original(*args))
    first = correspondence.source_reflection(shape, 30, IntrinsicOptions(), oriented)
    again = correspondence.source_reflection(shape, 30, IntrinsicOptions(), oriented)
    assert len(calls) == 1 and again is first
    correspondence.source_reflection(shape, 20, IntrinsicOptions(), oriented)  # another size: computed
    assert len(calls) == 2
    # a reflection: mostly not the identity, and applied twice it comes back near the start
    positions = shape.mesh.vertices
    assert np.mean(first == np.arange(shape.vertex_count)) < 0.2
    assert np.median(np.linalg.norm(positions[first[first]] - positions, axis=1)) < 0.1


def test_descriptor_maps_of_a_shape_onto_itself_reuse_one_side():
    vertices, faces = lumpy_sphere(3, mirror_symmetric=True)
    shape, twin = Shape(vertices, faces), Shape(vertices, faces)
    oriented = outward_faces(shape.mesh.vertices, shape.mesh.faces)
    none = np.zeros((0, 2), dtype=np.int64)
    options = IntrinsicOptions()
    reused = intrinsic_candidates(shape, shape, 30, none, options, oriented, oriented)  # one side computed
    separate = intrinsic_candidates(shape, twin, 30, none, options, oriented, oriented.copy())  # both sides
    for (name, a), (other, b) in zip(reused, separate):
        assert name == other
        assert np.allclose(a, b, rtol=0, atol=1e-9 * np.abs(b).max())
    # every term vanishes at C = I for a self-map: the orientation term is weighed by traces,
    # and the maps are the identity and a reflection (diagonal ±1 on this symmetric sphere)
    preserving, reversing = reused[0][1], reused[1][1]
    assert np.allclose(preserving[:10, :10], np.eye(10), atol=1e-3)
    diagonal = np.diag(reversing)[:10]
    assert np.allclose(np.abs(diagonal), 1.0, atol=0.05) and np.any(diagonal < 0)


def test_intrinsic_keeps_left_and_right_on_a_mirror_symmetric_shape():
    vertices, faces = lumpy_sphere(3, mirror_symmetric=True)
    new_vertices, new_faces, order = permuted(bend(vertices, 4.0), faces, seed=4)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    estimate = estimate_map(source, target, 40, 40, "intrinsic")
    mirror = SurfaceIndex(vertices, faces).closest(vertices * [-1, 1, 1]).nearest_corner(faces)
    assert estimate.quality["orientation_candidate"] == "preserving"
    assert geodesic_error(source, estimate.p2p, order) < 0.5 * geodesic_error(source, estimate.p2p, mirror[order])


def test_landmarks_rule_out_the_flip_without_the_orientation_term():
    vertices, faces = lumpy_sphere(3, mirror_symmetric=True)
    new_vertices, new_faces, order = permuted(bend(vertices, 4.0), faces, seed=5)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    inverse = np.argsort(order)
    picks = [int(np.argmax(vertices[:, 0] + 0.3 * vertices[:, 1])), int(np.argmax(vertices[:, 0] - 0.5 * vertices[:, 2])),
             int(np.argmin(vertices[:, 1]))]
    pairs = np.array([[p, inverse[p]] for p in picks])
    options = IntrinsicOptions(weights=(1e-1, 1e-3, 1.0, 0.0))
    estimate = estimate_map(source, target, 40, 40, "intrinsic", landmarks=pairs, options=options)
    mirror = SurfaceIndex(vertices, faces).closest(vertices * [-1, 1, 1]).nearest_corner(faces)
    assert geodesic_error(source, estimate.p2p, order) < 0.5 * geodesic_error(source, estimate.p2p, mirror[order])
    assert np.array_equal(estimate.p2p[pairs[:, 1]], pairs[:, 0])


def test_auto_picks_identity_spatial_or_intrinsic():
    vertices, faces = lumpy_sphere(3)
    source = Shape(vertices, faces)
    same = Shape(vertices * 1.01, faces)
    assert same_topology(source, same)
    assert estimate_map(source, same, 30, 30, "auto").mode == "identity"
    new_vertices, new_faces, _ = permuted(vertices, faces)
    overlapping = Shape(new_vertices, new_faces)
    assert estimate_map(source, overlapping, 30, 30, "auto").mode == "spatial"
    bent_vertices, bent_faces, _ = permuted(bend(vertices) + [0, 0, 2.0], faces)
    apart = Shape(bent_vertices, bent_faces)
    estimate = estimate_map(source, apart, 30, 30, "auto")
    assert estimate.mode == "intrinsic" and estimate.quality["auto"]["reason"] == "surfaces apart"


def test_unknown_mode_and_bad_landmarks_are_input_errors():
    vertices, faces = lumpy_sphere(2)
    shape = Shape(vertices, faces)
    with pytest.raises(InputError, match="unknown map mode"):
        estimate_map(shape, shape, 10, 10, "magic")
    with pytest.raises(InputError, match="landmark"):
        estimate_map(shape, shape, 10, 10, "intrinsic", landmarks=[[0, len(vertices) + 3]])
    with pytest.raises(InputError, match="alignment"):
        estimate_map(shape, shape, 10, 10, "spatial", align="wobbly")


def test_several_components_get_a_map_for_every_vertex():
    vertices, faces = lumpy_sphere(3)
    island = trimesh.creation.icosphere(1)
    all_vertices = np.concatenate([vertices, island.vertices * 0.05 + [0, 3.0, 0]])
    all_faces = np.concatenate([faces, island.faces + len(vertices)])
    source = Shape(vertices, faces)
    target = Shape(bend(all_vertices), all_faces)
    estimate = estimate_map(source, target, 40, 40, "intrinsic")
    assert estimate.p2p.shape == (len(all_vertices),) and estimate.p2p.min() >= 0
    quality = map_quality(source, target, source.mesh.active_of_input[estimate.p2p])
    assert 0 <= quality["coverage"] <= 1
    # the largest piece is kept with its spectrum: a second map reuses both and gives the same answer
    from ib_addon.correspondence import main_component

    piece, keep = main_component(target)
    assert piece is not target and keep.size == len(vertices) and main_component(target)[0] is piece
    assert main_component(source)[0] is source  # connected: the shape itself
    again = estimate_map(source, target, 40, 40, "intrinsic")
    assert np.array_equal(again.p2p, estimate.p2p)


def test_zoomout_fit_returns_c_not_its_transpose():
    from ib_addon.zoomout import fit_map

    rng = np.random.default_rng(7)
    basis = rng.normal(size=(400, 6))
    c = rng.normal(size=(6, 5))
    assert np.allclose(fit_map(basis, np.ones(400), basis @ c), c)


def test_spatial_refinement_keeps_an_exact_overlap():
    import trimesh

    from ib_addon.correspondence import estimate_map

    mesh = trimesh.creation.icosphere(subdivisions=3)
    v = np.asarray(mesh.vertices) * (1 + 0.1 * np.asarray(mesh.vertices)[:, :1] ** 2)
    order = np.random.default_rng(2).permutation(len(v))
    source, target = Shape(v, mesh.faces), Shape(v[order], np.argsort(order)[mesh.faces])
    estimate = estimate_map(source, target, 20, 20, "spatial", refine=True)
    assert np.mean(estimate.p2p == order) > 0.95
    assert estimate.quality["zoomout_rounds"] >= 1


def test_fit_map_on_many_rows_solves_the_normal_equations_to_the_same_answer():
    from ib_addon import zoomout

    rng = np.random.default_rng(5)
    rows = zoomout.NORMAL_EQUATIONS_ROWS + 500
    basis, weights = rng.normal(size=(rows, 8)), rng.random(rows) + 0.1
    values = basis @ rng.normal(size=(8, 6)) + 0.01 * rng.normal(size=(rows, 6))
    root = np.sqrt(weights)[:, None]
    reference = np.linalg.lstsq(root * basis, root * values, rcond=None)[0]
    assert np.allclose(zoomout.fit_map(basis, weights, values), reference, atol=1e-10)


def test_spatial_refinement_on_thinned_rounds_keeps_an_exact_overlap(monkeypatch):
    mesh = trimesh.creation.icosphere(subdivisions=4)
    v = np.asarray(mesh.vertices) * (1 + 0.1 * np.asarray(mesh.vertices)[:, :1] ** 2)
    order = np.random.default_rng(2).permutation(len(v))
    monkeypatch.setattr(maps, "PATCH_VERTICES", 120)
    monkeypatch.setattr(maps, "EXHAUSTIVE_PAIRS", 10)
    monkeypatch.setattr(maps, "THINNED_VERTICES", 600)
    monkeypatch.setattr(maps, "THINNING_ABOVE_VERTICES", 1200)
    source, target = Shape(v, mesh.faces), Shape(v[order], np.argsort(order)[mesh.faces])
    estimate = estimate_map(source, target, 20, 20, "spatial", refine=True)
    assert ("cells", 600) in target.derived  # the rounds ran on 600 target vertices
    assert np.mean(estimate.p2p == order) > 0.95
