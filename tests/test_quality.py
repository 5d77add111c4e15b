"""Figures of a point map without ground truth (ib_addon/correspondence/quality.py) and the warnings they give."""

import numpy as np
import pytest
import trimesh

from ib_addon.correspondence import TORN_WARNING, map_from_p2p, torn_share
from ib_addon.correspondence.quality import COLLAPSED_COVERAGE, coverage, map_warning
from ib_addon.shape import Shape


@pytest.fixture(scope="module")
def fine_and_coarse(fine_sphere):
    vertices, faces = fine_sphere
    coarse = trimesh.creation.icosphere(subdivisions=2)
    return Shape(vertices, faces), Shape(coarse.vertices, coarse.faces)


def nearest(source: Shape, target: Shape) -> np.ndarray:
    """Each target vertex's nearest source vertex (brute force)."""
    return np.argmin(np.linalg.norm(target.mesh.vertices[:, None] - source.mesh.vertices[None], axis=2), axis=1)


def test_a_finer_or_coarser_target_tears_nothing(fine_and_coarse):
    source, target = fine_and_coarse
    for a, b in ((source, target), (target, source)):
        assert torn_share(a, b, nearest(a, b)) == 0.0
        assert torn_share(a, b, np.random.default_rng(0).integers(a.vertex_count, size=b.vertex_count)) > TORN_WARNING


def test_coverage_is_one_for_a_bijection_and_about_half_for_a_fold(fine_and_coarse):
    shape, _ = fine_and_coarse
    x = shape.mesh.vertices
    assert coverage(np.arange(shape.vertex_count), shape.mass) == pytest.approx(1.0)
    # every vertex of the lower half sent to its mirror image in the upper half
    mirror = np.argmin(np.linalg.norm((x * [1.0, 1.0, -1.0])[:, None] - x[None], axis=2), axis=1)
    folded = np.where(x[:, 2] < 0, mirror, np.arange(shape.vertex_count))
    assert 0.45 < coverage(folded, shape.mass) < 0.56


def test_a_coarser_target_reaching_few_source_vertices_is_not_called_collapsed(fine_and_coarse):
    """The coverage is judged against what the target's vertex count can reach, ``min(1, n_N / n_M)``."""
    source, target = fine_and_coarse
    estimate = map_from_p2p(source, target, nearest(source, target), 10, 10, "p2p")
    reached = coverage(nearest(source, target), source.mass)
    assert reached < COLLAPSED_COVERAGE  # below the bare threshold …
    assert map_warning(estimate, source, target) is None  # … but all a 162-vertex target can reach
    five = np.argsort(np.linalg.norm(source.mesh.vertices - source.mesh.vertices[0], axis=1))[:5]
    collapsed = map_from_p2p(source, target, np.random.default_rng(0).choice(five, target.vertex_count), 10, 10, "p2p")
    assert "the p2p map reaches only" in map_warning(collapsed, source, target)
