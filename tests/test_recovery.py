"""A failed intrinsic estimate restarted from the meshes' placement (ib_addon.correspondence.recovery)."""

import numpy as np
import pytest

from bench import makehuman
from ib_addon.correspondence import recovery
from ib_addon.correspondence.estimate import MapQuality, PointMapFigures
from ib_addon.correspondence.intrinsic import intrinsic_active_map
from ib_addon.correspondence.options import IntrinsicOptions
from ib_addon.correspondence.quality import map_quality
from ib_addon.shape import Shape

SIZE = 40


@pytest.fixture(scope="module")
def sitting_pair():
    """The bundled body at rest → itself sitting, the target's vertex order shuffled; the truth and part labels."""
    body = makehuman.load_body()
    _, labels, _ = makehuman.body_part_segments(body)
    order = np.random.default_rng(3).permutation(len(body.vertices))
    inverse = np.argsort(order)
    posed = makehuman.pose_body(body, makehuman.POSES["sitting"])[order]
    source = Shape(body.vertices, body.faces).main_piece[0]
    target = Shape(posed, inverse[body.faces]).main_piece[0]
    return source, target, order, labels


def part_accuracy(p2p, truth, labels) -> float:
    return float(np.mean(labels[p2p] == labels[truth]))


def test_the_figures_tell_a_failed_map_from_a_sound_one():
    assert recovery.estimate_failed(PointMapFigures(0.39, 0.64, 3.98))
    assert recovery.estimate_failed(PointMapFigures(0.8, 0.95, 1.9))
    assert not recovery.estimate_failed(PointMapFigures(0.64, 0.89, 0.73))
    assert recovery.figures_rank(PointMapFigures(0.7, 0.93, 0.58)) > recovery.figures_rank(PointMapFigures(0.4, 0.64, 4.0))


def test_the_placement_point_map_puts_most_of_the_body_on_its_part(sitting_pair):
    source, target, truth, labels = sitting_pair
    p2p = recovery.placement_point_map(source, target)
    # the legs are bent and sit elsewhere; the torso, head and arms overlap
    assert part_accuracy(p2p, truth, labels) > 0.5


def test_a_sound_map_is_returned_without_a_new_estimate(sitting_pair):
    source, target, truth, _ = sitting_pair
    quality = MapQuality.of(map_quality(source, target, truth))

    def no_estimate(starts):
        raise AssertionError("a sound map must not be estimated again")

    p2p, kept = recovery.recovered_map(source, target, SIZE, 20, truth, quality, no_estimate)
    assert p2p is truth and kept is quality


def test_a_map_that_failed_at_the_start_is_recovered_from_the_placement(sitting_pair):
    source, target, truth, labels = sitting_pair
    failed = np.random.default_rng(0).integers(0, source.vertex_count, target.vertex_count)
    quality = MapQuality.of(map_quality(source, target, failed))
    assert recovery.estimate_failed(PointMapFigures(quality.coverage, quality.orientation, quality.stretch))
    options = IntrinsicOptions(initial_size=20, selection_size=SIZE)
    none = np.zeros((0, 2), dtype=np.int64)
    p2p, recovered = recovery.recovered_map(source, target, SIZE, options.initial_size, failed, quality, lambda starts: (
        intrinsic_active_map(source, target, SIZE, none, options, None, starts)))
    assert recovered.recovery.kept and recovered.recovery.start == "placement"
    assert recovered.orientation > 0.9
    assert part_accuracy(p2p, truth, labels) > 0.9
