"""The automatic mode recognises the same surface in other units, moved, or with another up axis."""

import numpy as np
import trimesh

from ib_addon import Shape
from ib_addon.correspondence import common_placement, estimate_map
from ib_addon.correspondence.placement import axis_rotations
from shapes import star

Y_UP = np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]])  # z up → y up: a proper axis rotation


def test_the_axis_rotations_are_the_24_proper_rotations_of_the_cube():
    rotations = axis_rotations()
    assert rotations.shape == (24, 3, 3) and np.array_equal(rotations[0], np.eye(3))
    assert np.allclose(np.linalg.det(rotations), 1.0)
    assert np.allclose(np.einsum("rij,rkj->rik", rotations, rotations), np.eye(3))
    assert len({r.tobytes() for r in rotations}) == 24


def remeshed_copy(vertices, faces):
    """The same surface with other connectivity: each triangle split at its edge midpoints (the old vertices first)."""
    fine_vertices, fine_faces = trimesh.remesh.subdivide(vertices, faces)
    return np.asarray(fine_vertices), np.asarray(fine_faces)


def test_a_remeshed_copy_in_other_units_moved_and_turned_is_mapped_spatially(bumpy):
    vertices, faces = bumpy
    fine, fine_faces = remeshed_copy(vertices, faces)
    moved = 100.0 * fine @ Y_UP.T + np.array([250.0, -40.0, 12.0])  # centimetres, elsewhere, y up
    source, target = Shape(vertices, faces), Shape(moved, fine_faces)
    estimate = estimate_map(source, target, 20, 20, "auto")
    assert estimate.mode == "spatial"
    auto = estimate.quality.auto
    assert auto.reason == "surfaces overlap at unit area about their centroids"
    assert np.array_equal(np.array(auto.rotation), Y_UP.T.astype(int)) and auto.gaps.mean_gap < 1e-3  # turned back
    assert auto.as_placed.mean_gap > 0.1
    n = len(vertices)
    assert np.mean(estimate.p2p[:n] == np.arange(n)) > 0.99  # the old vertices find themselves


def test_a_mirror_image_or_another_pose_is_not_the_same_surface(bumpy):
    """A chiral star's mirror image is no rotation of it (the bumpy sphere's would be: it has a mirror plane)."""
    points, star_faces = star(lengths=[2.5, 0.4, 1.2, 0.2, 1.8, 0.8])
    mirrored = Shape(points * np.array([-1.0, 1.0, 1.0]) * 3.0, star_faces[:, ::-1])
    rotation, figures = common_placement(Shape(points, star_faces), mirrored)
    assert rotation is None and figures.sampled_mean_gap > 0.01
    assert estimate_map(Shape(points, star_faces), mirrored, 20, 20, "auto").mode == "intrinsic"
    vertices, faces = bumpy
    source = Shape(vertices, faces)
    bent = vertices.copy()
    bent[:, 0] += 0.4 * vertices[:, 2] ** 2  # a bend: no rigid placement lays it on the source
    rotation, _ = common_placement(source, Shape(bent * 2.0, faces))
    assert rotation is None


def test_gap_figures_with_a_limit_stop_early_only_where_all_samples_would_reach_it(monkeypatch):
    """``max_gap_limit``: a first subset decides only when its largest gap reaches the limit (then so does the full set's)."""
    from ib_addon.correspondence import placement

    monkeypatch.setattr(placement, "FIRST_GAP_SAMPLES", 50)
    sphere = trimesh.creation.icosphere(4)
    vertices, faces = np.asarray(sphere.vertices), np.asarray(sphere.faces)
    mass = (2.0 + vertices[:, 0]) / np.sum(2.0 + vertices[:, 0])  # uneven, so the rows and masses must stay paired
    near = vertices * (1.001 + 0.002 * vertices[:, 2:3])  # uneven gaps
    apart = vertices + np.array([3.0, 0.0, 0.0])
    for other, limit in ((near, 0.1), (apart, 0.1), (apart, 10.0)):
        full = placement.gap_figures(vertices, faces, mass, other, faces, mass, 1.0)
        limited = placement.gap_figures(vertices, faces, mass, other, faces, mass, 1.0, limit)
        if limited.rows_measured is not None:
            assert limited.rows_measured == 50 and limit <= limited.max_gap <= full.max_gap
        else:
            assert limited == full
        assert (full.max_gap < limit) == (limited.max_gap < limit)
    assert placement.gap_figures(vertices, faces, mass, apart, faces, mass, 1.0, 0.1).rows_measured is not None
    small = trimesh.creation.icosphere(1)  # 42 vertices: the first subset is all of them, nothing left to join
    few, few_faces = np.asarray(small.vertices), np.asarray(small.faces)
    few_mass = np.full(len(few), 1.0 / len(few))
    assert placement.gap_figures(few, few_faces, few_mass, few * 1.01, few_faces, few_mass, 1.0, 0.1) == \
        placement.gap_figures(few, few_faces, few_mass, few * 1.01, few_faces, few_mass, 1.0)
    assert placement.gap_figures(vertices, faces, mass, near, faces, mass, 1.0, 0.1).rows_measured is None
