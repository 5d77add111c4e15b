"""The intrinsic map (ib_addon.correspondence.intrinsic): bent and re-indexed shapes, symmetry, several pieces."""

import numpy as np
import pytest
import trimesh

from ib_addon import maps
from ib_addon.alignment import SurfaceIndex
from ib_addon.errors import InputError
from ib_addon.correspondence import IntrinsicOptions, estimate_map, map_quality
from ib_addon.maps import SurfacePatches
from ib_addon.shape import Shape

from map_shapes import bend, geodesic_error, lumpy_sphere, permuted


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
    assert calls and 600 in target.cells_by_count
    assert geodesic_error(source, thinned.p2p, order) < 1.2 * geodesic_error(source, full.p2p, order) + 0.005

def test_intrinsic_recovers_a_bent_reindexed_shape():
    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(bend(vertices), faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    estimate = estimate_map(source, target, 40, 40, "intrinsic")
    assert estimate.mode == "intrinsic"
    assert geodesic_error(source, estimate.p2p, order) < 0.08  # a random map: about 0.5
    assert estimate.quality.orientation > 0.8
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

def test_intrinsic_keeps_left_and_right_on_a_mirror_symmetric_shape():
    vertices, faces = lumpy_sphere(3, mirror_symmetric=True)
    new_vertices, new_faces, order = permuted(bend(vertices, 4.0), faces, seed=4)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    estimate = estimate_map(source, target, 40, 40, "intrinsic")
    mirror = SurfaceIndex(vertices, faces).closest(vertices * [-1, 1, 1]).nearest_corner(faces)
    assert estimate.quality.orientation_candidate == "preserving"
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
    assert 0 <= quality.coverage <= 1
    # the largest piece is kept with its spectrum: a second map reuses both and gives the same answer
    piece, keep = target.main_piece
    assert piece is not target and keep.size == len(vertices) and target.main_piece[0] is piece
    assert source.main_piece[0] is source  # connected: the shape itself
    again = estimate_map(source, target, 40, 40, "intrinsic")
    assert np.array_equal(again.p2p, estimate.p2p)


def test_a_body_symmetric_as_placed_is_its_own_reflection_and_a_walking_one_is_not():
    from scipy.spatial import cKDTree

    from bench import makehuman
    from ib_addon.correspondence.reflections import placed_reflection

    body = makehuman.load_body()
    twin = cKDTree(body.vertices).query(body.vertices * [-1.0, 1.0, 1.0])[1]
    reflection = placed_reflection(Shape(body.vertices, body.faces))
    assert reflection is not None and np.mean(reflection == twin) > 0.95
    walking = Shape(makehuman.pose_body(body, makehuman.POSES["walking"]), body.faces)
    assert placed_reflection(walking) is None  # its limbs are not each other's mirror image: the estimate is used


def test_the_pinned_tips_keep_the_tips_where_the_landmarks_put_them():
    from bench import makehuman
    from ib_addon.correspondence.pinned_tips import PINNED_ROUNDS, pinned_tips_map
    from ib_addon.correspondence.estimate import MapQuality

    body = makehuman.load_body()
    source = Shape(body.vertices, body.faces).main_piece[0]
    target = Shape(makehuman.pose_body(body, makehuman.POSES["sitting"]), body.faces).main_piece[0]
    for shape in (source, target):
        shape.spectrum(30)
    n = target.vertex_count
    rng = np.random.default_rng(0)
    first = np.arange(n)
    first[rng.choice(n, size=n // 5, replace=False)] = rng.integers(0, n, size=n // 5)  # a fifth scattered
    tips = np.array([[v, v] for v in rng.choice(n, size=5, replace=False)])
    p2p, quality = pinned_tips_map(source, target, 30, tips, first, MapQuality(orientation_candidate="preserving"),
                                   IntrinsicOptions())
    assert np.array_equal(p2p[tips[:, 1]], tips[:, 0])
    assert quality.second_estimate == "pinned tips" and quality.orientation_candidate == "preserving"
    assert 1 <= quality.refine_rounds <= PINNED_ROUNDS  # from the first map's matches: fewer rounds than a new start
    gap = np.linalg.norm(source.mesh.vertices[p2p] - source.mesh.vertices, axis=1)
    first_gap = np.linalg.norm(source.mesh.vertices[first] - source.mesh.vertices, axis=1)
    height = np.ptp(source.mesh.vertices[:, 1])
    assert np.mean(gap < 0.03 * height) > 0.9 > np.mean(first_gap < 0.03 * height)



def test_polish_at_a_larger_size_sharpens_the_map():
    """Rounds at a size K above the map's (correspondence/polish.py) resolve what size k cannot: the true map
    of a bent, re-indexed shape with every match moved two random steps along the edges comes back."""
    from dataclasses import replace

    from ib_addon.correspondence.polish import polish_point_map

    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(bend(vertices), faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    neighbours = [[] for _ in range(source.vertex_count)]
    for a, b in source.edges:
        neighbours[a].append(b)
        neighbours[b].append(a)
    rng = np.random.default_rng(0)
    noisy = order.copy()
    for _ in range(2):
        noisy = np.array([rng.choice(neighbours[x]) for x in noisy])
    assert geodesic_error(source, noisy, order, 400) > 0.04
    none = np.zeros((0, 2), dtype=np.int64)
    errors = {}
    for size in (13, 60):
        polished, figures = polish_point_map(source, target, noisy, 12, none, replace(IntrinsicOptions(), polish_size=size))
        assert figures.size == size and figures.moved_share > 0.5
        errors[size] = geodesic_error(source, polished, order, 400)
    assert errors[60] < 0.01 < 0.04 < errors[13]  # a size just above the map's does not; 60 does
    # at or below the map's size there is nothing to polish
    same, figures = polish_point_map(source, target, noisy, 12, none, replace(IntrinsicOptions(), polish_size=12))
    assert figures is None and same is noisy
    with pytest.raises(InputError, match="polish size"):
        IntrinsicOptions(polish_size=-1)


def test_polish_ends_the_intrinsic_map_when_asked_and_is_off_by_default():
    from dataclasses import replace

    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(bend(vertices), faces)
    plain = estimate_map(Shape(vertices, faces), Shape(new_vertices, new_faces), 12, 12, "intrinsic")
    assert plain.quality.polish is None and "polish" not in plain.quality.as_dict()
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    polished = estimate_map(source, target, 12, 12, "intrinsic", options=replace(IntrinsicOptions(), polish_size=40))
    assert polished.quality.as_dict()["polish"]["size"] == 40
    assert geodesic_error(source, polished.p2p, order) <= geodesic_error(source, plain.p2p, order)
    assert polished.functional_map.shape == (12, 12)  # the transfer's C stays at its own size
    # the pull-back in triangles, found at the polish's size: every corner lies by the matched vertex
    pull_back = polished.pull_back.tocsr()
    assert np.allclose(pull_back.sum(axis=1), 1.0)
    near = {tuple(e) for e in source.edges} | {(b, a) for a, b in source.edges}
    for y in range(0, target.vertex_count, 29):
        corners = pull_back.indices[pull_back.indptr[y] : pull_back.indptr[y + 1]]
        assert all(c == polished.p2p[y] or (c, polished.p2p[y]) in near for c in corners)


def test_the_draft_stops_at_the_selection_size_and_its_rounds_pair_every_arm_tip():
    """The automatic landmarks come from a draft at the selection size (here the whole size, 30): without its
    full-resolution rounds, one of the curled star's six arm tips is not paired."""
    from ib_addon.correspondence.drafts import DRAFT_ROUNDS, draft_active_map
    from ib_addon.correspondence.landmarks import automatic_landmarks
    from shapes import star

    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)
    options = IntrinsicOptions()
    none = np.zeros((0, 2), dtype=np.int64)
    draft = draft_active_map(source, target, 30, none, options, draft_rounds=DRAFT_ROUNDS)  # selection: all 30
    assert DRAFT_ROUNDS > 0 and draft.functional_map.shape == (30, 30)
    assert draft.candidate == "preserving" and draft.figures.orientation > 0.9
    assert automatic_landmarks(source, target, draft.p2p).shape[0] == 6


def test_the_point_map_after_sampled_zoomout_matches_the_exhaustive_search():
    """Every vertex searched about the match of its nearest ZoomOut row (and the jump vertices) finds the
    exhaustive nearest neighbour, on a sphere large enough for the local search (10K vertices)."""
    from ib_addon.correspondence.refinement import sample_point_map, zoomout_rows
    from ib_addon.maps import nearest_neighbours

    vertices, faces = lumpy_sphere(5)
    shape = Shape(vertices, faces)
    assert shape.vertex_count ** 2 > maps.EXHAUSTIVE_PAIRS
    none = np.zeros((0, 2), dtype=np.int64)
    samples = zoomout_rows(shape, shape, none, IntrinsicOptions())
    rows, source_rows = samples[0], samples[3]
    assert rows.size < shape.vertex_count
    phi = shape.spectrum(30).eigenvectors
    queries = phi + np.random.default_rng(1).normal(scale=0.05 * np.abs(phi).mean(), size=phi.shape)
    sample_p2p = source_rows[nearest_neighbours(phi[source_rows], queries[rows])]
    found = sample_point_map(phi, queries, shape, shape, samples, sample_p2p)
    assert np.mean(found == nearest_neighbours(phi, queries)) > 0.99


def test_the_proxies_of_the_draft_carry_the_shapes_own_eigenfunctions():
    """A draft proxy's eigenfunctions are the shape's, averaged over each proxy vertex's cell: orthonormal on the
    proxy to within its discretisation (averaging over cells of four vertices damps the 30th by 6 %), the first
    ten close to the shape's own at the cells' vertices."""
    from ib_addon.correspondence.draft_proxy import draft_proxy

    vertices, faces = lumpy_sphere(4)
    shape = Shape(vertices, faces)
    proxy, cluster, _ = draft_proxy(shape, 30, IntrinsicOptions(draft_proxy_vertices=600))
    assert 500 < proxy.vertex_count < 700 and cluster.max() == proxy.vertex_count - 1
    phi = proxy.spectrum(30).eigenvectors
    gram = phi.T @ (proxy.mass[:, None] * phi)
    assert np.abs(gram - np.eye(30)).max() < 0.1
    full = shape.spectrum(30).eigenvectors
    assert np.sqrt(shape.mass @ (phi[cluster, :10] - full[:, :10]) ** 2).max() < 0.2


def test_the_draft_on_proxies_pairs_every_arm_tip_as_the_draft_on_the_shapes_does():
    """On shapes of more than twice ``draft_proxy_vertices`` the automatic landmarks' draft runs between proxies
    and is lifted: it keeps orientation and pairs the curled star's six arm tips, as the draft on the shapes."""
    from ib_addon.correspondence.drafts import landmark_draft
    from shapes import ARMS, star

    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)
    arm = np.argmax(vertices @ ARMS.T, axis=1)
    for proxy_vertices, proxies in ((600, True), (0, False)):
        options = IntrinsicOptions(draft_proxy_vertices=proxy_vertices)
        draft, quality, settled, automatic = landmark_draft(source, target, 30, options)
        assert (draft.proxy_vertices is not None) == proxies and (quality.draft_proxy is not None) == proxies
        assert draft.p2p.shape == (target.vertex_count,) and draft.functional_map.shape == (30, 30)
        assert settled and draft.candidate == "preserving" and draft.figures.orientation > 0.9
        assert automatic.shape[0] == 6  # every arm tip, each with the same arm's tip (one connectivity)
        assert np.array_equal(arm[automatic[:, 0]], arm[automatic[:, 1]]) and set(arm[automatic[:, 0]]) == set(range(6))


def test_a_new_start_replaces_a_pinned_map_that_keeps_the_hands_on_the_forearms():
    """Two random bodies in random poses (random:8434 → random:8435, the target's vertices shuffled): the draft
    is settled, and refined with its tips pinned it kept both hands on their forearms (0.716 of the target in
    the right part). The whole second estimate from a new start covers more of the source, and is taken."""
    from bench import makehuman
    from bench.body_pairs import make_pair

    pair = make_pair("random", ("random", "8434"), ("random", "8435"), None, seed=17)
    source, target = Shape(pair.source_vertices, pair.source_faces), Shape(pair.target_vertices, pair.target_faces)
    estimate = estimate_map(source, target, 100, 100, "intrinsic")
    quality = estimate.quality
    assert quality.automatic_landmarks >= 3 and quality.second_estimate.startswith("full: it covers more")
    right = pair.source_labels[estimate.p2p] == pair.target_labels
    names = makehuman.part_names()
    hands = np.isin(pair.target_labels, [names.index("hand.L"), names.index("hand.R")])
    assert np.mean(right[hands]) > 0.9 and np.mean(right) > 0.95


def test_a_hand_mapped_onto_its_forearm_leaves_its_tip_uncovered():
    from scipy.spatial import cKDTree

    from bench import makehuman
    from ib_addon.correspondence.intrinsic import SPARSE_TIP_COVERAGE, least_tip_coverage

    body = makehuman.load_body()
    names, labels, _ = makehuman.body_part_segments(body)
    shape = Shape(body.vertices, body.faces)
    identity = np.arange(shape.vertex_count)
    assert least_tip_coverage(shape, identity) > 0.95
    hand = labels == names.index("hand.L")
    forearm = np.flatnonzero(labels == names.index("forearm.L"))
    slid = identity.copy()
    slid[hand] = forearm[cKDTree(body.vertices[forearm]).query(body.vertices[hand])[1]]
    assert least_tip_coverage(shape, slid) < SPARSE_TIP_COVERAGE
