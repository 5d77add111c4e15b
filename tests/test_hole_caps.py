"""Holes closed before the intrinsic estimate (ib_addon.correspondence.hole_caps)."""

import numpy as np
import pytest
import trimesh

from bench import makehuman
from bench.body_pairs import kept_submesh, make_pair
from ib_addon.correspondence import estimate_map, hole_caps
from ib_addon.correspondence.orientation import winding_is_consistent
from ib_addon.mesh import triangle_areas
from ib_addon.shape import Shape


def holed_sphere():
    """An icosphere with a cap of its vertices (z > 0.7) cut out: one boundary loop."""
    sphere = trimesh.creation.icosphere(subdivisions=3)
    vertices, faces = np.array(sphere.vertices), np.array(sphere.faces)
    kept_vertices, kept_faces, _ = kept_submesh(vertices, faces, vertices[:, 2] < 0.7)
    return Shape(vertices, faces), Shape(kept_vertices, kept_faces)


def edge_uses(faces):
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    return np.unique(edges, axis=0, return_counts=True)[1]


def test_a_holed_sphere_is_closed_with_its_vertices_kept():
    sphere, holed = holed_sphere()
    loops = hole_caps.boundary_loops(holed.mesh.faces)
    assert len(loops) == 1 and loops[0].size >= 10
    assert hole_caps.boundary_loops(sphere.mesh.faces) == []
    closed = hole_caps.capped(holed)
    faces = closed.shape.mesh.faces
    assert np.all(edge_uses(faces) == 2)  # every edge between two triangles: no boundary left
    assert winding_is_consistent(faces, closed.shape.vertex_count)
    assert closed.original_count == holed.vertex_count and closed.cap_count > 0
    # the original vertices first, where they were (both shapes are scaled to unit area)
    original = closed.shape.mesh.vertices[: holed.vertex_count]
    original = original - original.mean(axis=0)
    reference = holed.mesh.vertices - holed.mesh.vertices.mean(axis=0)
    scale = np.linalg.norm(original) / np.linalg.norm(reference)
    assert np.allclose(original, reference * scale, atol=1e-9)
    assert np.array_equal(closed.nearest_original[: holed.vertex_count], np.arange(holed.vertex_count))
    assert closed.nearest_original[holed.vertex_count:].max() < holed.vertex_count
    # the cap spans the hole like a disc (the cut-off part of the unit sphere, z > 0.7, is 15 % of it; the flat
    # disc over the loop about 13 % of the closed shape), with triangles of like size, none degenerate
    areas = triangle_areas(closed.shape.mesh.vertices, faces)
    cap = areas[len(holed.mesh.faces):]
    assert 0.08 < cap.sum() / areas.sum() < 0.16
    assert cap.min() > 0.05 * np.median(cap) and cap.max() < 10 * np.median(cap)


def test_caps_are_needed_only_when_one_side_is_closed():
    sphere, holed = holed_sphere()
    assert hole_caps.caps_needed(sphere, sphere) == (None, None)
    assert hole_caps.caps_needed(holed, holed) == (None, None)
    source_capped, target_capped = hole_caps.caps_needed(sphere, holed)
    assert source_capped is None and target_capped.loops == 1
    source_capped, target_capped = hole_caps.caps_needed(holed, sphere)
    assert source_capped.loops == 1 and target_capped is None


@pytest.fixture(scope="module")
def holed_body():
    """The bundled body at rest, and a strong girl with her arms up and a hole in the back (about 360
    vertices; ``bench bodies``' partial pair, its vertex order shuffled): without the cap, the first point map
    sends her right hand onto a foot, and the map here has 0.78 of the parts right."""
    pair = make_pair("partial", ("base", None), ("girl_strong", "arms_up"), "hole", seed=3)
    source = Shape(pair.source_vertices, pair.source_faces)
    return source, Shape(pair.target_vertices, pair.target_faces), pair.source_labels, pair.target_labels


def test_a_holed_posed_body_keeps_its_parts_and_sides(holed_body):
    source, target, source_labels, target_labels = holed_body
    estimate = estimate_map(source, target, 60, 60, "auto")
    assert estimate.mode == "intrinsic"
    predicted = source_labels[estimate.p2p]
    names = makehuman.part_names()
    other_side = {i: names.index(n[:-2] + (".R" if n.endswith(".L") else ".L")) for i, n in enumerate(names)
                  if n[-2:] in (".L", ".R")}
    sided = np.isin(target_labels, list(other_side))
    mirrored = np.mean([predicted[v] == other_side[target_labels[v]] for v in np.flatnonzero(sided)])
    assert np.mean(predicted == target_labels) > 0.93, np.mean(predicted == target_labels)
    assert mirrored < 0.02, mirrored
    assert estimate.quality.scan.target_loops == 1 and estimate.quality.scan.source_loops == 0
    assert estimate.quality.scan.smoothed is None


def test_the_end_of_a_cut_off_forearm_is_no_landmark_tip():
    from ib_addon.correspondence.landmarks import shape_extremities, tips_off_rims

    body = makehuman.load_body()
    faces = np.array(body.faces)
    names, labels, _ = makehuman.body_part_segments(body)
    vertices, kept_faces, kept = kept_submesh(np.array(body.vertices), faces, labels != names.index("hand.L"))
    closed = hole_caps.capped(Shape(vertices, kept_faces))
    assert closed.loops == 1
    shape = closed.shape
    tips, radius = shape_extremities(shape)
    kept_tips = tips_off_rims(shape, tips, radius)
    dropped = np.setdiff1d(tips, kept_tips)
    tip_parts = lambda chosen: sorted(names[labels[kept[closed.nearest_original[v]]]] for v in chosen)
    # the forearm's cut end (its cap) is an extremity of the closed body, and the only one dropped
    assert tip_parts(dropped) == ["forearm.L"] and dropped.size == 1
    assert {"head", "hand.R", "toes.L", "toes.R"} <= set(tip_parts(kept_tips))
    # a shape that was not closed here keeps all its extremities
    whole = Shape(body.vertices, faces)
    whole_tips, whole_radius = shape_extremities(whole)
    assert np.array_equal(tips_off_rims(whole, whole_tips, whole_radius), whole_tips)


def test_landmarks_on_a_holed_target_reach_the_closed_copy_and_loose_ones_are_refused():
    from ib_addon.correspondence.scan_shapes import prepared_intrinsic_map
    from ib_addon.errors import InputError

    sphere, holed = holed_sphere()
    # the holed sphere as the source, its vertices moved a little (another shape), the sphere's nearest vertices
    # to three of them as the target's landmarks
    from scipy.spatial import cKDTree

    chosen = np.array([0, 40, 200])
    nearest = cKDTree(sphere.mesh.vertices).query(holed.mesh.vertices[chosen])[1]
    pairs = np.stack([chosen, nearest], axis=1)
    estimate = prepared_intrinsic_map(holed, sphere, 20, 20, pairs)
    assert estimate.quality.scan.source_loops == 1 and estimate.quality.landmarks == 3
    assert estimate.point_map.shape == (sphere.vertex_count,) and estimate.point_map.max() < holed.vertex_count
    assert np.array_equal(estimate.point_map[nearest], chosen)  # the landmarks hold on the map read back
    loose = Shape(np.vstack([holed.mesh.vertices, [[5.0, 5.0, 5.0]]]), holed.mesh.faces)
    with pytest.raises(InputError, match="not on the mesh's largest connected piece"):
        prepared_intrinsic_map(loose, sphere, 20, 20, np.array([[loose.input_vertex_count - 1, 0]]))
