"""The map estimated both ways: inverting a point map, geodesic distortion, and the choice between the two."""

import numpy as np
import pytest
import trimesh
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from ib_addon import InputError, Shape, estimate_map
from ib_addon.correspondence import IntrinsicOptions
from ib_addon.correspondence.directions import DIRECTION_MARGIN, better_direction, geodesic_distortion, inverted_map
from shapes import star


def sphere(subdivisions: int = 3) -> Shape:
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    return Shape(np.asarray(mesh.vertices), np.asarray(mesh.faces))


def test_the_inverse_of_a_permutation_is_its_inverse_permutation():
    shape = sphere()
    images = np.random.default_rng(0).permutation(shape.vertex_count)
    assert np.array_equal(inverted_map(shape, images), np.argsort(images))


def test_each_target_vertex_takes_the_preimage_of_the_image_nearest_along_the_edges():
    shape = sphere()
    rng = np.random.default_rng(1)
    images = rng.choice(shape.vertex_count, size=60, replace=False)  # 60 source vertices reach 60 target vertices
    inverse = inverted_map(shape, images)
    distances = dijkstra(shape.graph, directed=False, indices=images)  # 60 × n
    nearest = distances.min(axis=0)
    assert np.allclose(distances[inverse, np.arange(shape.vertex_count)], nearest)


def test_of_several_source_vertices_with_one_image_the_lowest_index_is_taken():
    shape = sphere(1)
    images = np.zeros(5, dtype=np.int64)  # five source vertices, all sent to target vertex 0
    assert np.all(inverted_map(shape, images) == 0)
    images = np.array([7, 3, 7, 3])
    inverse = inverted_map(shape, images)
    assert inverse[7] == 0 and inverse[3] == 1 and set(inverse) <= {0, 1}


def test_distortion_is_zero_for_a_map_that_follows_an_isometry_at_any_scale():
    vertices, faces = star()
    source, target = Shape(vertices, faces), Shape(1000.0 * vertices, faces)
    identity = np.arange(source.vertex_count)
    assert geodesic_distortion(source, target, identity) < 1e-9
    shuffled = np.random.default_rng(2).permutation(source.vertex_count)
    assert geodesic_distortion(source, target, shuffled) > 0.1


def swapped_arms(vertices: np.ndarray) -> np.ndarray:
    """The identity, except that the +x and -x arms go to the mirror image of their points (the other arm)."""
    p2p = np.arange(len(vertices))
    arms = np.flatnonzero(np.abs(vertices[:, 0]) > 1.1)
    mirrored = vertices[arms] * np.array([-1.0, 1.0, 1.0])
    p2p[arms] = cKDTree(vertices).query(mirrored, k=1)[1]
    return p2p


def test_a_map_that_swaps_two_arms_distorts_more_and_loses_to_the_inverse_of_a_good_one():
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)  # vertex i is vertex i: the identity is right
    identity, swapped = np.arange(source.vertex_count), swapped_arms(vertices)
    assert geodesic_distortion(source, target, swapped) > 1.5 * geodesic_distortion(source, target, identity)
    chosen, figures = better_direction(source, target, swapped, identity)
    assert figures.chosen == "reverse" and np.array_equal(chosen, identity)
    assert figures.distortion["reverse"] < figures.distortion["forward"]
    # a good forward map stays, whatever the reverse one
    chosen, figures = better_direction(source, target, identity, swapped)
    assert figures.chosen == "forward" and np.array_equal(chosen, identity)


def test_near_ties_keep_the_forward_map_and_landmarks_hold_in_the_inverse():
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)
    identity = np.arange(source.vertex_count)
    shifted = identity.copy()
    shifted[:5] = shifted[5:10]  # a few vertices off: a distortion within the margin of the identity's
    chosen, figures = better_direction(source, target, shifted, identity)
    assert figures.chosen == "forward" and np.array_equal(chosen, shifted)
    pins = (np.array([0, 1]), np.array([40, 41]))  # target vertices 0 and 1 pinned to source 40 and 41
    chosen, figures = better_direction(source, target, swapped_arms(vertices), identity, fixed=pins)
    assert figures.chosen == "reverse" and chosen[0] == 40 and chosen[1] == 41


def test_the_intrinsic_map_reports_both_directions_and_can_skip_them():
    vertices, faces = star()
    curled, _ = star(bend=0.1)
    source, target = Shape(vertices, faces), Shape(curled, faces)
    default = estimate_map(source, target, 30, 30, "intrinsic", options=IntrinsicOptions(both_directions="on"))
    direction = default.quality.direction
    assert set(direction.distortion) == {"forward", "reverse"}
    clearly_better = direction.distortion["reverse"] < (1 - DIRECTION_MARGIN) * direction.distortion["forward"]
    assert direction.chosen == ("reverse" if clearly_better else "forward")
    auto = estimate_map(source, target, 30, 30, "intrinsic").quality.direction  # both ways unless settled
    assert (auto.chosen, auto.skipped) == ("forward", "the placement settles the forward map") or set(auto.distortion) == {
        "forward", "reverse"
    }
    assert np.mean(np.linalg.norm(vertices[default.p2p] - vertices, axis=1) < 0.3) > 0.95
    # new shapes, so that both estimates start from spectra solved alike (a shape keeps its largest spectrum)
    fresh = Shape(vertices, faces), Shape(curled, faces)
    off = estimate_map(*fresh, 30, 30, "intrinsic", options=IntrinsicOptions(both_directions="off"))
    assert off.quality.direction is None
    if direction.chosen == "forward":
        assert np.array_equal(off.p2p, default.p2p)
    small = IntrinsicOptions(both_directions_vertices=1000)  # the star has 2562 vertices
    assert estimate_map(source, target, 30, 30, "intrinsic", options=small).quality.direction is None
    on = estimate_map(source, target, 30, 30, "intrinsic", options=IntrinsicOptions(both_directions="on"))
    assert on.quality.direction is not None
    with pytest.raises(InputError, match="both directions must be one of auto, on, off"):
        estimate_map(source, target, 30, 30, "intrinsic", options=IntrinsicOptions(both_directions="sometimes"))
