"""Extremities (local maxima of the average geodesic distance), their pairing, and the automatic landmarks."""

import numpy as np

import pytest

from ib_addon import InputError, Shape
from ib_addon.correspondence import IntrinsicOptions, estimate_map
from ib_addon.correspondence.extremities import average_geodesic_distance, extremities, paired_extremities
from shapes import ARMS, arm_tips, star

def test_the_tips_of_a_star_are_its_extremities():
    vertices, faces = star()
    shape = Shape(vertices, faces)
    found, radius = extremities(shape.graph)
    assert found.size == 6 and radius > 0
    # each found vertex is a tip: near (along the edges) the farthest vertex of one arm, one per arm
    from scipy.sparse.csgraph import dijkstra

    distance = dijkstra(shape.graph, indices=arm_tips(vertices))[:, found]
    assert sorted(np.argmin(distance, axis=0).tolist()) == list(range(6))
    assert distance.min(axis=0).max() < 0.1 * radius


def test_a_sphere_has_no_extremity(fine_sphere):
    found, _ = extremities(Shape(*fine_sphere).graph)
    assert found.size == 0


def test_the_average_geodesic_distance_is_deterministic_and_largest_at_the_tips():
    vertices, faces = star()
    shape = Shape(vertices, faces)
    agd, diameter = average_geodesic_distance(shape.graph)
    again, _ = average_geodesic_distance(shape.graph)
    assert np.array_equal(agd, again)
    assert diameter > agd.max()
    unit = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    for arm, tip in zip(ARMS, arm_tips(vertices)):
        along = unit @ arm > 0.9  # the arm
        assert agd[tip] >= 0.99 * agd[along].max() and agd[tip] > 1.2 * np.median(agd)


def test_extremities_pair_through_a_right_map_and_not_through_a_wrong_one():
    vertices, faces = star()
    shape = Shape(vertices, faces)
    tips, radius = extremities(shape.graph)
    identity = np.arange(shape.vertex_count)
    pairs = paired_extremities(shape.graph, tips, tips, identity, radius)
    assert np.array_equal(pairs, np.stack([tips, tips], axis=1))
    # a map sending one tip onto another: neither of the two is paired; one sending it nowhere near a tip
    wrong = identity.copy()
    wrong[tips[0]] = tips[1]
    pairs = paired_extremities(shape.graph, tips, tips, wrong, radius)
    assert np.array_equal(pairs, np.stack([tips[2:], tips[2:]], axis=1))
    far = identity.copy()
    unit = vertices / np.linalg.norm(vertices, axis=1, keepdims=True)
    far[tips[0]] = int(np.argmax(unit @ np.ones(3)))  # the body between three arms, far from every tip
    pairs = paired_extremities(shape.graph, tips, tips, far, radius)
    assert tips[0] not in pairs[:, 1] and pairs.shape[0] == 5
    assert paired_extremities(shape.graph, tips[:0], tips, identity, radius).shape == (0, 2)


def test_the_intrinsic_map_pins_the_extremities_it_finds():
    """A re-indexed, curled star: the second estimate uses the six tips paired by the first one, and its map
    is better at the tips (the extrinsic refinement left out, which would bring the tips of both to the same
    place)."""
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    order = np.random.default_rng(1).permutation(len(curled))
    source, target = Shape(vertices, faces), Shape(curled[order], np.argsort(order)[faces])
    tips = np.argsort(order)[arm_tips(vertices)]  # the arm tips among the target's vertices
    errors = {}
    for choice in ("on", "off"):
        options = IntrinsicOptions(automatic_landmarks=choice, extrinsic_refinement="off")
        estimate = estimate_map(source, target, 30, 30, "intrinsic", options=options)
        assert estimate.quality.automatic_landmarks == (6 if choice == "on" else 0)
        errors[choice] = np.linalg.norm(vertices[estimate.p2p] - vertices[order], axis=1)  # target i is source order[i]
        assert np.mean(errors[choice] < 0.3) > 0.95
    assert errors["on"][tips].sum() < errors["off"][tips].sum()
    default = estimate_map(source, target, 30, 30, "intrinsic")  # "auto": on at this size
    assert default.quality.automatic_landmarks == 6 and np.array_equal(default.p2p, estimate_map(
        source, target, 30, 30, "intrinsic", options=IntrinsicOptions(automatic_landmarks="on")).p2p)


def test_automatic_landmarks_wait_above_the_size_limit_unless_asked_for():
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)
    small = IntrinsicOptions(automatic_landmark_vertices=1000)  # the star has 2562 vertices
    assert estimate_map(source, target, 30, 30, "intrinsic", options=small).quality.automatic_landmarks == 0
    on = estimate_map(source, target, 30, 30, "intrinsic", options=IntrinsicOptions(automatic_landmarks="on"))
    assert on.quality.automatic_landmarks == 6


def test_given_landmarks_turn_the_automatic_ones_off():
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)
    tips = arm_tips(vertices)
    given = np.stack([tips[:3], tips[:3]], axis=1)
    estimate = estimate_map(source, target, 30, 30, "intrinsic", landmarks=given, options=IntrinsicOptions(automatic_landmarks="on"))
    assert estimate.quality.landmarks == 3 and estimate.quality.automatic_landmarks == 0
    with pytest.raises(InputError, match="automatic landmarks must be one of auto, on, off"):
        estimate_map(source, target, 30, 30, "intrinsic", options=IntrinsicOptions(automatic_landmarks="always"))
