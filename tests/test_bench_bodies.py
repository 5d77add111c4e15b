"""The many-bodies benchmark: subjects from the macro targets, the pairs and their truth, the scores."""

import numpy as np
import pytest

from bench import bodies, body_pairs, makehuman, subjects


def test_slider_weights_follow_the_blending_rules():
    assert subjects.slider_weights("age", 0.5) == pytest.approx({"young": 1.0, "old": 0.0}, abs=1e-4)
    assert subjects.slider_weights("age", 0.75) == pytest.approx({"young": 0.51, "old": 0.49}, abs=0.01)
    assert subjects.slider_weights("age", 0.3) == pytest.approx({"child": 0.64, "young": 0.36}, abs=0.01)
    assert subjects.slider_weights("weight", 0.0) == pytest.approx({"minweight": 1.0, "averageweight": 0.0}, abs=0.03)
    assert not any(subjects.slider_weights("height", 0.5).values())  # the neutral body: no target weight
    with pytest.raises(ValueError):
        subjects.slider_weights("gender", 1.5)


def test_every_subject_target_is_bundled_and_weights_are_products():
    for subject in subjects.SUBJECTS:
        weights = subjects.target_weights(subject)
        for path in weights:
            assert (subjects.TARGETS_DIR / path).is_file(), path
        universal = sum(w for p, w in weights.items() if p.startswith("universal-"))
        assert universal == pytest.approx(1.0, abs=1e-6)  # products of weights that each sum to one


def test_subjects_span_child_to_old_and_thin_to_heavy():
    height = {s.name: np.ptp(subjects.subject_body(s).vertices[:, 1]) for s in subjects.SUBJECTS}
    assert len(height) >= 20
    assert height["girl_thin"] < 0.85 * height["man"]  # a child is clearly smaller
    heavy = subjects.subject_body(subjects.subject_named("man_heavy")).vertices
    thin = subjects.subject_body(subjects.subject_named("man_thin_short")).vertices
    assert np.ptp(heavy[:, 2]) > 1.1 * np.ptp(thin[:, 2])  # deeper belly


def test_subject_joints_follow_the_body():
    body = subjects.subject_body(subjects.subject_named("girl_thin"))
    base = makehuman.load_body()
    # the child's shoulder joint is lower than the adult's, and still inside the body's span
    shoulder = body.bone_index("upperarm01.L")
    assert body.bone_heads[shoulder, 1] < base.bone_heads[shoulder, 1] - 0.1
    assert body.vertices[:, 1].min() < body.bone_heads[shoulder, 1] < body.vertices[:, 1].max()


def test_pairs_are_shuffled_and_their_truth_holds():
    pair = body_pairs.make_pair("pose", ("old_man", None), ("old_man", "walking"), None, seed=3)
    posed = body_pairs.posed("old_man", "walking")
    assert not np.array_equal(pair.truth, np.arange(pair.truth.size))
    np.testing.assert_allclose(pair.target_vertices, posed[pair.truth])
    labels = makehuman.body_part_segments()[1]
    np.testing.assert_array_equal(pair.target_labels, labels[pair.truth])
    # the landmark pairs are the same body points
    np.testing.assert_array_equal(pair.truth[pair.landmarks[:, 1]], pair.landmarks[:, 0])


def test_partial_targets_lose_what_they_should():
    hand = body_pairs.make_pair("partial", ("base", None), ("man", "sitting"), "hand")
    names = makehuman.part_names()
    assert names.index("hand.L") not in set(hand.target_labels)
    hole = body_pairs.make_pair("partial", ("base", None), ("man", "sitting"), "hole")
    assert 200 < makehuman.N_BODY_VERTICES - hole.target_vertices.shape[0] < 2000
    # a hole, not a cut: on a smaller body the disc shrinks until the rest stays in one piece
    small = body_pairs.make_pair("partial", ("base", None), ("girl_strong", "arms_up"), "hole")
    assert body_pairs.piece_count(len(small.target_vertices), small.target_faces) == 1
    assert makehuman.N_BODY_VERTICES - small.target_vertices.shape[0] > 200


def test_mirror_figures_count_swapped_sides():
    names = makehuman.part_names()
    truth = np.array([names.index("hand.L")] * 10 + [names.index("head")] * 10)
    swapped = truth.copy()
    swapped[:6] = names.index("hand.R")
    share, parts = bodies.mirror_figures(swapped, truth)
    assert share == pytest.approx(0.6) and parts == ["hand.L"]
    assert bodies.mirror_figures(truth, truth) == (0.0, [])


def test_point_map_figures_measure_the_map_against_the_truth():
    pair = body_pairs.make_pair("subject", ("base", None), ("boy_teen", "arms_up"), None, seed=6)
    right = bodies.point_map_figures(pair, pair.truth, pair.target_labels)
    assert (right.accuracy, right.error_median_mm, right.error_p90_mm) == (1.0, 0.0, 0.0)
    # every match moved to a neighbour of the true vertex: a shift of a few mm at every part boundary
    faces = pair.source_faces
    neighbour = np.empty(len(pair.source_vertices), dtype=np.int64)
    for corner in range(3):
        neighbour[faces[:, corner]] = faces[:, (corner + 1) % 3]
    shifted = neighbour[pair.truth]
    labels = pair.source_labels[shifted]
    figures = bodies.point_map_figures(pair, shifted, labels)
    assert 0.9 < figures.accuracy < 1.0
    assert 1.0 < figures.error_median_mm < 20.0
    assert figures.wrong_near_boundary > 0.95  # the wrong vertices sit at the boundaries
    # a whole region sent elsewhere: the head onto a foot; its wrong vertices are mostly far from a boundary
    names = makehuman.part_names()
    moved = pair.truth.copy()
    head = pair.target_labels == names.index("head")
    moved[head] = int(np.flatnonzero(pair.source_labels == names.index("foot.L"))[0])
    far = bodies.point_map_figures(pair, moved, pair.source_labels[moved])
    assert far.wrong_near_boundary < 0.2 and far.error_p90_mm > 1000.0


def test_the_speed_summary_takes_the_ratio_run_by_run():
    def result(vertices, ours, pyfm=None, name=None):
        runs = {"ours": bodies.Run("ours", 0.9, ours, 0.0, [])}
        if pyfm is not None:
            runs["pyFM"] = bodies.Run("pyFM", 0.9, pyfm, 0.0, [])
        return bodies.PairResult("speed", name or f"{vertices} v", vertices, vertices, runs)

    # the machine slows down threefold in the third run; the ratio of the medians would be 3.2 / 8.0 = 0.4
    results = [result(7001, 3.0, 6.0), result(7001, 3.2, 8.0), result(7001, 9.0, 18.0), result(13380, 6.0),
               result(7001, 5.0, 10.0, "7001 v: posed -> posed"),
               bodies.PairResult("pose", "a pose pair", 13380, 13380, {"ours": bodies.Run("ours", 0.99, 50.0, 0.0, [])})]
    figures = bodies.speed_summary(results)
    assert list(figures) == ["7001 v", "7001 v: posed -> posed", "13380 v"]  # two pairs of one size kept apart
    seven = figures["7001 v"]
    assert seven["runs"] == 3 and seven["target_vertices"] == 7001
    assert seven["ours"] == {"median_seconds": 3.2, "min_seconds": 3.0, "max_seconds": 9.0}
    assert seven["pyFM"]["median_seconds"] == 8.0
    assert seven["ours_over_pyfm"] == {"median": 0.5, "min": 0.4, "max": 0.5}
    assert figures["7001 v: posed -> posed"]["ours_over_pyfm"]["median"] == 0.5
    assert figures["13380 v"] == {"runs": 1, "target_vertices": 13380,
                                  "ours": {"median_seconds": 6.0, "min_seconds": 6.0, "max_seconds": 6.0}}


def test_two_speed_pairs_share_the_7k_size():
    sizes = [size for size, _, _ in bodies.SPEED_PAIRS]
    assert sizes[:3] == [7000, 13380, 50000] and sizes.count(7000) == 2  # the first three keep their seeds
    posed = [source for size, source, _ in bodies.SPEED_PAIRS if size == 7000 and source[1] is not None]
    assert posed == [("boy_teen", "walking")]


def test_the_asymmetric_family_pairs_two_posed_bodies_only_when_asked():
    """Twelve pairs of two subjects in two poses, neither symmetric as placed; never in the default plans."""
    plan = body_pairs.pair_plan(False, 12, ("asymmetric",))
    assert len(plan) == 12
    for family, (first, first_pose), (second, second_pose), change in plan:
        assert family == "asymmetric" and change is None and first != second
        assert first_pose != second_pose and {first_pose, second_pose} <= set(body_pairs.ASYMMETRIC_POSES)
    for per_family in (4, 10):
        assert all(p[0] in body_pairs.FAMILIES for p in body_pairs.pair_plan(False, per_family))
    assert len(body_pairs.pair_plan(False, 4)) == 20 and len(body_pairs.pair_plan(False, 10)) == 33


def test_the_folded_family_folds_the_arms_on_one_side_only_when_asked():
    """Eight pairs with a subject's arms folded across the chest on one side, either way round; never in the
    default plans; the pose is built like the others."""
    plan = body_pairs.pair_plan(False, 8, ("folded",))
    assert len(plan) == 8 and all(p[0] == "folded" and p[3] is None for p in plan)
    assert [(source[1], target[1]).count("arms_folded") for _, source, target, _ in plan] == [1] * 8
    assert {source[1] == "arms_folded" for _, source, _, _ in plan} == {True, False}
    assert not any("arms_folded" in (p[1][1], p[2][1]) for p in body_pairs.pair_plan(False, 10))
    assert "arms_folded" not in makehuman.POSES  # the paper's poses stay as they were
    folded = body_pairs.posed("base", "arms_folded")
    assert folded.shape == makehuman.load_body().vertices.shape


def test_the_random_family_draws_new_bodies_only_when_asked():
    """Twelve pairs onto random bodies, each seed its own body (the same every time), from the bundled body at
    rest or another random body, one target in four remeshed; never in the default plans."""
    plan = body_pairs.pair_plan(False, 12, ("random",))
    assert len(plan) == 12 and all(p[0] == "random" and p[2][0] == "random" for p in plan)
    assert [p[3] for p in plan if p[3]] == ["decimate", "voxel", "isotropic"]
    assert {p[1][0] for p in plan} == {"base", "random"}
    assert not any("random" in (p[1][0], p[2][0]) for p in body_pairs.pair_plan(False, 10))
    first, again, other = (body_pairs.posed("random", seed) for seed in ("8001", "8001", "8003"))
    assert np.array_equal(first, again) and not np.allclose(first, other)
    assert first.shape == makehuman.load_body().vertices.shape


def test_the_scene_axes_bench_counts_the_right_frames():
    """A walking body is not symmetric as placed; its core gives the right frame, and so does the body at rest."""
    from bench import scene_axes as bench_axes

    faces = np.asarray(makehuman.load_body().faces)
    walking = bench_axes.pose_figures(["old_man"], "walking", faces)
    assert walking["symmetric"] == 0 and walking["right_by_core"] == 1 and walking["gap_min"] > 0.03
    rest = bench_axes.pose_figures(["old_man"], None, faces)
    assert rest["symmetric"] == rest["right_by_plane"] == rest["right_by_core"] == 1
    assert bench_axes.random_figures(2, 0.0, faces) == {"right": 2, "none": 0, "wrong": 0}
