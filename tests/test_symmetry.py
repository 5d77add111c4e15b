"""The left/right check against the meshes' placement, and the swap that undoes a mirror image."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ib_addon.correspondence import symmetry
from bench import makehuman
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
    assert symmetry.involved_groups(names, weights, doubted) == ["arms"]
    assert "arms" in symmetry.side_warning(result, ["arms"])


def test_swapped_estimate_undoes_a_mirror_image(body_pair):
    source, target, mirror, _ = body_pair
    estimate = map_from_p2p(source, target, mirror, 20, 20, "intrinsic")
    fixed = symmetry.swapped_estimate(source, target, estimate, 20, 20)
    assert fixed.quality.sides_swapped == 1.0
    # back on the right side: within a few edge lengths of the true vertex
    gap = np.linalg.norm(source.mesh.vertices[fixed.p2p] - source.mesh.vertices, axis=1)
    assert np.median(gap) < 0.02
    assert not symmetry.estimate_check(source, target, fixed).suspect


def test_reflection_map_pairs_the_sides(body_pair):
    source, _, mirror, _ = body_pair
    reflected = symmetry.reflection_map(source.mesh.vertices, source.mass)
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
