"""The left/right check against the meshes' placement, and the swap that undoes a mirror image."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ib_addon.correspondence import scene_axes, side_warnings, symmetry
from bench import makehuman, random_poses
from ib_addon.correspondence import map_from_p2p
from ib_addon.shape import Shape


@pytest.fixture(scope="module")
def body_pair():
    body = makehuman.load_body()
    names, labels, _ = makehuman.body_part_segments(body)
    posed = makehuman.pose_body(body, makehuman.POSES["walking"])
    source, target = Shape(body.vertices, body.faces), Shape(posed, body.faces)
    mirror = cKDTree(body.vertices).query(body.vertices * [-1.0, 1.0, 1.0])[1]
    arm_parts = [names.index(p) for p in names if p.split(".")[0] in ("upper_arm", "forearm", "hand")]
    arms = np.isin(labels, arm_parts)
    return source, target, mirror, arms


def check(source, target, p2p, turn=None):
    points = target.mesh.vertices if turn is None else target.mesh.vertices @ turn.T
    return symmetry.check_sides(source.mesh.vertices, source.mass, points, target.mass, target.mesh.faces, p2p)


def test_right_map_is_not_doubted_as_placed_or_turned(body_pair):
    source, target, _, _ = body_pair
    identity = np.arange(target.vertex_count)
    for angle in (0.0, 90.0, 180.0):
        result = check(source, target, identity, makehuman.rotation_matrix((0, 1, 0), angle))
        assert not result.suspect, angle
    assert check(source, target, identity).shared_axes


def test_whole_mirror_image_is_caught_as_placed_and_turned(body_pair):
    source, target, mirror, _ = body_pair
    for angle in (0.0, 90.0, 180.0):
        result = check(source, target, mirror, makehuman.rotation_matrix((0, 1, 0), angle))
        assert result.whole_mirrored, angle


def test_swapped_arms_are_regions_naming_them(body_pair):
    source, target, mirror, arms = body_pair
    p2p = np.where(arms, mirror, np.arange(target.vertex_count))
    result = check(source, target, p2p)
    assert not result.whole_mirrored and len(result.regions) == 2
    doubted = result.suspect_vertices(target.vertex_count)
    assert arms[doubted].mean() > 0.95 and 0.1 < result.mirrored_share < 0.3
    names = ["arms", "rest"]
    weights = np.stack([arms, ~arms], axis=1).astype(float)
    assert side_warnings.involved_groups(names, weights, doubted) == ["arms"]
    assert "arms" in side_warnings.side_warning(result, ["arms"])


def test_swapped_estimate_undoes_a_mirror_image(body_pair):
    source, target, mirror, _ = body_pair
    estimate = map_from_p2p(source, target, mirror, 20, 20, "intrinsic")
    fixed = side_warnings.swapped_estimate(source, target, estimate, 20, 20)
    assert fixed.quality.sides_swapped == 1.0
    # back on the right side: within a few edge lengths of the true vertex
    gap = np.linalg.norm(source.mesh.vertices[fixed.p2p] - source.mesh.vertices, axis=1)
    assert np.median(gap) < 0.02
    assert not symmetry.estimate_check(source, target, fixed).suspect


def test_reflection_map_pairs_the_sides(body_pair):
    source, _, mirror, _ = body_pair
    reflected = side_warnings.reflection_map(source.mesh.vertices, source.mass)
    assert np.mean(reflected == mirror) > 0.9


def test_transfer_warns_of_a_mirror_image_and_swap_sides_fixes_it(body_pair):
    from ib_addon.settings import Settings
    from ib_addon.transfer import transfer_groups

    source, target, mirror, _ = body_pair
    names, labels, indicator = makehuman.body_part_segments()
    groups = {name: indicator[:, j] for j, name in enumerate(names)}
    settings = Settings(k=20, output_rule="pointmap")
    mirrored = map_from_p2p(source, target, mirror, 20, 20, "intrinsic")
    result = transfer_groups(source, target, groups, settings, map_estimate=mirrored)
    warning = next(w for w in result.report["warnings"] if "mirrored" in w)
    assert "hand." in warning and "--swap-sides" in warning
    assert result.report["sides"]["mirrored"]
    wrong = np.mean(np.argmax(result.weights, axis=1) == labels)
    mirrored = map_from_p2p(source, target, mirror, 20, 20, "intrinsic")
    fixed = transfer_groups(source, target, groups, settings, map_estimate=mirrored, swap_sides=True)
    assert not any("mirrored" in w or "swapped" in w for w in fixed.report["warnings"])
    right = np.mean(np.argmax(fixed.weights, axis=1) == labels)
    assert right > 0.95 > wrong + 0.3


# --------------------------------------------------------------------------
# the automatic map's own swap where the shared axes doubt the sides
# --------------------------------------------------------------------------

from ib_addon.correspondence import placed_sides as placed  # noqa: E402

K = 20


@pytest.fixture(scope="module")
def posed_pairs():
    """The bundled body at rest → itself walking, sitting, arms up and waving (the truth is the identity), and
    each vertex's mirror twin and the arms' vertices."""
    body = makehuman.load_body()
    names, labels, _ = makehuman.body_part_segments(body)
    source = Shape(body.vertices, body.faces)
    mirror = cKDTree(body.vertices).query(body.vertices * [-1.0, 1.0, 1.0])[1]
    arms = np.isin(labels, [names.index(p) for p in names if p.split(".")[0] in ("upper_arm", "forearm", "hand")])
    targets = {pose: Shape(makehuman.pose_body(body, makehuman.POSES[pose]), body.faces)
               for pose in ("walking", "sitting", "arms_up", "waving")}
    return source, targets, mirror, arms


def placed_estimate(source, target, p2p):
    return placed.swap_by_placement(source, target, map_from_p2p(source, target, p2p, K, K, "intrinsic"), K, K)


def right_share(source, estimate) -> float:
    """Share of target vertices matched within 3 % of the body's height of their true vertex (the identity)."""
    gap = np.linalg.norm(source.mesh.vertices[estimate.point_map] - source.mesh.vertices, axis=1)
    return float(np.mean(gap < 0.03 * np.ptp(source.mesh.vertices[:, 1])))


def test_the_placement_never_swaps_a_right_map(posed_pairs):
    source, targets, _, _ = posed_pairs
    for pose, target in targets.items():
        estimate = placed_estimate(source, target, np.arange(target.vertex_count))
        assert estimate.quality.sides_by_placement is None, pose
        assert np.array_equal(estimate.point_map, np.arange(target.vertex_count)), pose


def test_the_placement_swaps_a_whole_mirror_image_back(posed_pairs):
    source, targets, mirror, _ = posed_pairs
    for pose, target in targets.items():
        before = map_from_p2p(source, target, mirror, K, K, "intrinsic")
        estimate = placed_estimate(source, target, mirror)
        decision = estimate.quality.sides_by_placement
        assert decision.swapped and decision.whole, pose
        assert right_share(source, estimate) > 0.85 > right_share(source, before) + 0.5, pose  # refined at k = 20
        assert not symmetry.estimate_check(source, target, estimate).suspect, pose


def test_the_placement_swaps_mirrored_arms_back(posed_pairs):
    source, targets, mirror, arms = posed_pairs
    for pose in ("walking", "arms_up"):
        target = targets[pose]
        estimate = placed_estimate(source, target, np.where(arms, mirror, np.arange(target.vertex_count)))
        decision = estimate.quality.sides_by_placement
        assert decision.swapped and not decision.whole and 0.1 < decision.doubted_share < 0.3, pose
        gap = np.linalg.norm(source.mesh.vertices[estimate.point_map] - source.mesh.vertices, axis=1)
        assert np.median(gap[arms]) < 0.03 * np.ptp(source.mesh.vertices[:, 1]), pose


def test_without_shared_axes_the_map_is_kept_and_warned(posed_pairs):
    source, targets, mirror, arms = posed_pairs
    body = makehuman.load_body()
    turned = Shape(targets["waving"].mesh.vertices @ makehuman.rotation_matrix((0, 1, 0), 90.0).T, body.faces)
    p2p = np.where(arms, mirror, np.arange(turned.vertex_count))
    estimate = placed_estimate(source, turned, p2p)
    assert estimate.quality.sides_by_placement is None
    assert np.array_equal(estimate.point_map, p2p)
    check = symmetry.estimate_check(source, turned, estimate)
    assert not check.shared_axes and check.suspect  # the fallback still doubts them: the warning stays


def test_the_report_says_the_placement_swapped_the_sides(posed_pairs):
    from ib_addon.settings import Settings
    from ib_addon.transfer import transfer_groups

    source, targets, mirror, _ = posed_pairs
    names, labels, indicator = makehuman.body_part_segments()
    groups = {name: indicator[:, j] for j, name in enumerate(names)}
    result = transfer_groups(source, targets["sitting"], groups, Settings(k=K, output_rule="pointmap"),
                             map_estimate=placed_estimate(source, targets["sitting"], mirror))
    assert result.report["sides"]["by_placement"]["swapped"]
    assert any("swapped by the meshes' placement" in w for w in result.report["warnings"])
    assert np.mean(np.argmax(result.weights, axis=1) == labels) > 0.95


def test_a_posed_source_takes_the_scenes_axes_from_a_symmetric_target(posed_pairs):
    """Walking and waving bodies have no plane of symmetry of their own (the one found for waving is the forward
    axis); the body at rest shows the scene's axes for both, so a right map is settled and mirrored parts are
    caught."""
    rest, targets, mirror, arms = posed_pairs
    identity = np.arange(rest.vertex_count)
    for pose in ("walking", "waving"):
        posed = targets[pose]
        assert scene_axes.symmetry_gap(posed.mesh.vertices, posed.mass) > scene_axes.SYMMETRIC_GAP, pose
        right = symmetry.shape_sides(posed, rest, identity)
        assert right.shared_axes and not right.suspect, pose
        swapped = symmetry.shape_sides(posed, rest, np.where(arms, mirror, identity))
        assert swapped.shared_axes and len(swapped.regions) == 2, pose
        assert arms[swapped.suspect_vertices(rest.vertex_count)].mean() > 0.9, pose
        assert symmetry.shape_sides(posed, rest, mirror).whole_mirrored, pose


def test_the_normals_give_the_forward_sign_where_a_pose_moves_the_points(posed_pairs, monkeypatch):
    """Walking onto sitting: the thighs' forward coordinates leave the placement's forward correlation too weak,
    the normals' forward components still face the same way (and the other way with the target turned), and so
    do the torso's points, which the side check reads."""
    _, targets, _, _ = posed_pairs
    walking, sitting = targets["walking"], targets["sitting"]
    identity = np.arange(sitting.vertex_count)
    frame, _ = scene_axes.shared_frame(walking.mesh.vertices, walking.mass, sitting.mesh.vertices, sitting.mass)
    points, images = sitting.mesh.vertices, walking.mesh.vertices
    normals = symmetry.shape_vertex_normals(walking), symmetry.shape_vertex_normals(sitting)
    assert scene_axes.forward_sign(images, points, sitting.mass, frame[2]) == 0.0
    assert scene_axes.forward_sign(images, points, sitting.mass, frame[2], *normals) == 1.0
    half_turn = makehuman.rotation_matrix((0, 1, 0), 180.0)
    turned = (points @ half_turn.T, normals[1] @ half_turn.T)
    assert scene_axes.forward_sign(images, turned[0], sitting.mass, frame[2], normals[0], turned[1]) == -1.0
    assert symmetry.shape_sides(walking, sitting, identity).shared_axes
    monkeypatch.setattr(scene_axes, "SHARED_FORWARD_NORMAL_CORRELATION", 1.01)
    torso = scene_axes.shape_core_rows(sitting)
    assert scene_axes.forward_sign(images, points, sitting.mass, frame[2], rows=torso) == 1.0
    assert symmetry.shape_sides(walking, sitting, identity).shared_axes
    monkeypatch.setattr(scene_axes, "SHARED_FORWARD_CORRELATION", 1.01)
    assert not symmetry.shape_sides(walking, sitting, identity).shared_axes


def test_a_posed_bodys_core_shows_the_scenes_axes(posed_pairs):
    """No posed body is symmetric as a whole, but its torso is: the core gives lateral x, up y and forward z, and
    follows the body when it is turned a quarter about up."""
    rest, targets, _, _ = posed_pairs
    body = makehuman.load_body()
    for pose in ("walking", "waving", "torso_twist", "left_leg_raised"):
        posed = targets.get(pose) or Shape(makehuman.pose_body(body, makehuman.POSES[pose]), body.faces)
        assert scene_axes.symmetry_gap(posed.mesh.vertices, posed.mass) > scene_axes.SYMMETRIC_GAP, pose
        assert np.array_equal(scene_axes.shape_core_frame(posed), np.eye(3)), pose
    turned = Shape(targets["waving"].mesh.vertices @ makehuman.rotation_matrix((0, 1, 0), 90.0).T, body.faces)
    assert np.array_equal(scene_axes.shape_core_frame(turned), np.eye(3)[[2, 1, 0]])


def test_a_twisted_or_turned_core_still_shows_the_scenes_axes():
    """A twisted torso turned a little about up reflects onto itself across neither coordinate plane; its width
    names lateral. And random bodies in random poses (some with the arms spread wider than the body is tall, some
    with the legs out in front) all get their axes right: up from the core's extent, not the whole body's."""
    body = makehuman.load_body()
    for pose, angle in (("torso_twist", 15.0), ("torso_twist", 20.0), ("walking", -15.0)):
        turned = random_poses.turned_about_up(makehuman.pose_body(body, makehuman.POSES[pose]), angle)
        assert np.array_equal(scene_axes.shape_core_frame(Shape(turned, body.faces)), np.eye(3)), (pose, angle)
    for seed in range(7000, 7030):
        shape = Shape(random_poses.random_body(seed, turn=0.0), body.faces)
        assert np.array_equal(scene_axes.shape_core_frame(shape), np.eye(3)), seed


def test_the_torso_says_which_way_a_posed_target_faces():
    """Two random bodies whose limbs reach forward and back unlike each other's (the second pair of ``bench bodies
    --families random``): under the true map the whole bodies' forward coordinates correlate at −0.73 and their
    normals at only 0.43, which turned the target half a revolution and made the true map look mirrored. Their
    torsos' normals (0.62) face the same way, and the map is judged right."""
    faces = makehuman.load_body().faces
    source = Shape(random_poses.random_body(8002, turn=15.0), faces)
    target = Shape(random_poses.random_body(8003, turn=15.0), faces)
    check = symmetry.shape_sides(source, target, np.arange(target.vertex_count))
    assert check.shared_axes and not check.suspect


def test_two_posed_bodies_share_the_axes_of_their_cores(posed_pairs):
    """Walking onto waving, neither symmetric: the cores' axes settle a right map, and catch swapped arms and a
    whole mirror image; with the target turned a quarter the cores disagree and the check falls back."""
    _, targets, mirror, arms = posed_pairs
    walking, waving = targets["walking"], targets["waving"]
    identity = np.arange(waving.vertex_count)
    right = symmetry.shape_sides(walking, waving, identity)
    assert right.shared_axes and not right.suspect
    swapped = symmetry.shape_sides(walking, waving, np.where(arms, mirror, identity))
    assert swapped.shared_axes and len(swapped.regions) == 2
    assert arms[swapped.suspect_vertices(waving.vertex_count)].mean() > 0.9
    assert symmetry.shape_sides(walking, waving, mirror).whole_mirrored
    turned = Shape(waving.mesh.vertices @ makehuman.rotation_matrix((0, 1, 0), 90.0).T, waving.mesh.faces)
    assert not symmetry.shape_sides(walking, turned, identity).shared_axes


# --------------------------------------------------------------------------
# parts matched again on their own side of the plane
# --------------------------------------------------------------------------


def test_doubted_parts_are_matched_again_on_their_own_side(posed_pairs):
    """The rest body onto itself with the arms' images on their twins. Each vertex's embedding row is the
    position of its mirror twin folded onto one side, so the nearest row over the whole source is the twin:
    only the side of the plane can bring an arm back."""
    source, _, mirror, arms = posed_pairs
    identity = np.arange(source.vertex_count)
    p2p = np.where(arms, mirror, identity)
    check = symmetry.shape_sides(source, source, p2p)
    assert check.shared_axes and len(check.regions) == 2
    folded = source.mesh.vertices.copy()
    folded[:, 0] = np.abs(folded[:, 0])
    rematched = placed.rematched_sides(p2p, check, check.regions, folded, folded[mirror])
    gap = np.linalg.norm(source.mesh.vertices[rematched] - source.mesh.vertices, axis=1)
    height = np.ptp(source.mesh.vertices[:, 1])
    assert np.mean(gap[arms] < 0.03 * height) > 0.95
    doubted = np.zeros(source.vertex_count, dtype=bool)
    doubted[np.concatenate(check.regions)] = True
    assert np.array_equal(rematched[~doubted], p2p[~doubted])  # nothing else moves
    whole = symmetry.shape_sides(source, source, mirror)
    assert np.array_equal(placed.rematched_sides(mirror, whole, whole.regions, folded, folded[mirror]), mirror)


def test_a_draft_with_its_hands_swapped_is_mended_and_settled(posed_pairs):
    """Walking onto waving (the truth is the identity) with each hand's images on the other hand, as the draft
    between proxies of the posed 7K pair of bench bodies had them: matched again on their side, the hands
    land in the right hand and the draft is settled, with its tips paired."""
    from ib_addon.correspondence.drafts import DraftMap, checked_draft, side_mended_draft
    from ib_addon.correspondence.options import IntrinsicOptions
    from ib_addon.correspondence.orientation import shape_outward_faces
    from ib_addon.correspondence.quality import map_quality
    from ib_addon.maps import functional_map_from_p2p

    _, targets, mirror, _ = posed_pairs
    body = makehuman.load_body()
    names, labels, _ = makehuman.body_part_segments(body)
    hands = np.isin(labels, [names.index("hand.L"), names.index("hand.R")])
    walking, waving = targets["walking"], targets["waving"]
    size, selection = 60, 50
    p2p = np.where(hands, mirror, np.arange(waving.vertex_count))
    phi_m = walking.spectrum(size).eigenvectors[:, :selection]
    phi_n = waving.spectrum(size).eigenvectors[:, :selection]
    oriented = (shape_outward_faces(walking), shape_outward_faces(waving))
    draft = DraftMap(functional_map_from_p2p(phi_n, waving.mass, phi_m, p2p), p2p,
                     map_quality(walking, waving, p2p, oriented), "preserving", {}, (), None, oriented)
    assert symmetry.shape_sides(walking, waving, p2p).regions
    mended = side_mended_draft(walking, waving, size, IntrinsicOptions(), draft)
    assert np.mean(labels[mended.p2p[hands]] == labels[hands]) > 0.9
    assert 0.005 < mended.sides_rematched < 0.1
    kept, quality, settled, automatic = checked_draft(walking, waving, size, IntrinsicOptions(), draft)
    assert settled and kept.sides_rematched and automatic.shape[0] >= 4


def test_arms_folded_across_the_plane_keep_their_shoulders_sides(posed_pairs):
    """Arms folded in front of the chest put each hand on the other side of the plane. By their points the check
    doubts a right map there, but those regions are not torn from the forearms' images, so nothing would swap
    them; by their limbs' roots (the shoulders) it doubts nothing. Hands mapped onto their twins are doubted,
    torn, and swapped back."""
    from ib_addon.correspondence.drafts import DraftMap, side_mended_draft
    from ib_addon.correspondence.options import IntrinsicOptions

    source, _, mirror, _ = posed_pairs
    body = makehuman.load_body()
    folded = Shape(makehuman.pose_body(body, makehuman.ARMS_FOLDED), body.faces)
    identity = np.arange(folded.vertex_count)
    by_points = check(source, folded, identity)
    assert len(by_points.regions) == 2
    assert symmetry.detached_regions(by_points, identity, source.mesh.vertices, folded.mesh.faces) == []
    right = symmetry.shape_sides(source, folded, identity)
    assert right.shared_axes and not right.suspect
    estimate = placed_estimate(source, folded, identity)
    assert estimate.quality.sides_by_placement is None
    draft = DraftMap(np.eye(K), identity, None, "preserving", {}, (), None, (source.mesh.faces, folded.mesh.faces))
    assert side_mended_draft(source, folded, K, IntrinsicOptions(), draft) is None

    names, labels, _ = makehuman.body_part_segments(body)
    hands = np.isin(labels, [names.index("hand.L"), names.index("hand.R")])
    swapped = np.where(hands, mirror, identity)
    doubted = symmetry.shape_sides(source, folded, swapped)
    assert len(symmetry.detached_regions(doubted, swapped, source.mesh.vertices, folded.mesh.faces)) == 2
    assert hands[doubted.suspect_vertices(folded.vertex_count)].mean() > 0.9
    estimate = placed_estimate(source, folded, swapped)
    assert estimate.quality.sides_by_placement.swapped
    assert np.mean(labels[estimate.point_map[hands]] == labels[hands]) > 0.9


def test_swapped_lower_legs_are_caught_though_their_roots_lie_near_the_plane(posed_pairs):
    """The legs may join the core at the groin, close to the plane: there a vertex keeps its own point's side,
    and shins and feet mapped onto their twins are still two regions, at rest onto sitting or walking, with
    the shapes' own roots and with every leg's root put on the plane."""
    source, targets, mirror, _ = posed_pairs
    body = makehuman.load_body()
    names, labels, _ = makehuman.body_part_segments(body)
    lower = np.isin(labels, [names.index(p) for p in names if p.split(".")[0] in ("shin", "foot", "toes")])
    for pose in ("sitting", "walking"):
        target = targets[pose]
        p2p = np.where(lower, mirror, np.arange(target.vertex_count))
        doubted = symmetry.shape_sides(source, target, p2p)
        assert len(doubted.regions) == 2, pose
        assert lower[doubted.suspect_vertices(target.vertex_count)].all(), pose
        roots = [symmetry.shape_limb_roots(source).copy(), symmetry.shape_limb_roots(target).copy()]
        for points, shape in zip(roots, (source, target)):
            points[lower, 0] = scene_axes.weighted_centre(shape.mesh.vertices, shape.mass)[0]  # on the plane
        on_plane = symmetry.check_sides(source.mesh.vertices, source.mass, target.mesh.vertices, target.mass,
                                        target.mesh.faces, p2p, roots=tuple(roots))
        assert len(on_plane.regions) == 2, pose


def test_tips_paired_across_the_plane_are_paired_again_on_their_side(posed_pairs):
    """A first map with both arms on their twins pairs each hand tip with the other hand's. Under the shared
    axes the crossed pairs take a source tip on their own side (the truth is the identity); a right map's
    pairs stay as they are."""
    from ib_addon.correspondence.landmarks import automatic_landmarks

    source, targets, mirror, arms = posed_pairs
    rest = source.mesh.vertices
    height = np.ptp(rest[:, 1])
    for pose in ("walking", "arms_up"):
        target = targets[pose]
        identity = np.arange(target.vertex_count)
        right = automatic_landmarks(source, target, identity)
        assert np.array_equal(placed.tips_on_their_side(source, target, right, symmetry.shape_sides(source, target, identity)), right)
        p2p = np.where(arms, mirror, identity)
        pairs = automatic_landmarks(source, target, p2p)
        check = symmetry.shape_sides(source, target, p2p)
        crossed = placed.crossed_pairs(check, pairs)
        assert crossed.sum() == 2 and arms[pairs[crossed, 1]].all(), pose  # the two hands
        repaired = placed.tips_on_their_side(source, target, pairs, check)
        assert len(repaired) == len(pairs), pose
        gap = np.linalg.norm(rest[repaired[:, 0]] - rest[repaired[:, 1]], axis=1)
        assert gap.max() < 0.05 * height, (pose, gap)
        assert not placed.crossed_pairs(check, repaired).any(), pose


def test_a_torso_tells_a_right_map_of_posed_bodies_from_its_mirror_image(posed_pairs):
    """Random bodies in other poses, the target turned a quarter about up (no shared axes): the whole bodies'
    handedness of the true map is negative on both pairs (−0.036 and −0.008), the torsos' clearly positive, and
    no part of the right map is doubted; the mirror image is caught as a whole."""
    from bench.body_pairs import RANDOM_TURN

    _, _, mirror, _ = posed_pairs  # each vertex's twin, the same in every body of this connectivity
    body = makehuman.load_body()
    turn = makehuman.rotation_matrix((0, 1, 0), 90.0)
    for seed in (8428, 8432):
        source = Shape(random_poses.random_body(seed, RANDOM_TURN), body.faces)
        target = Shape(random_poses.random_body(seed + 1, RANDOM_TURN) @ turn.T, body.faces)
        identity = np.arange(target.vertex_count)
        assert symmetry.handedness(source.mesh.vertices, target.mesh.vertices, target.mass) < 0, seed
        right = symmetry.shape_sides(source, target, identity)
        assert not right.shared_axes and right.decided and right.handedness > 0.03, seed
        assert not right.suspect, seed
        mirrored = symmetry.shape_sides(source, target, mirror)
        assert mirrored.whole_mirrored and mirrored.handedness < -0.03, seed
