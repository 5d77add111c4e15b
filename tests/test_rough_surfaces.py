"""A rough scan smoothed before the intrinsic estimate (ib_addon.correspondence.rough_surfaces)."""

import numpy as np
import pytest

from bench import makehuman
from bench.body_pairs import make_pair, scan_noise
from ib_addon.correspondence import estimate_map
from ib_addon.correspondence.rough_surfaces import ROUGH_DROP, roughness, smoothed_sides, taubin_smoothed
from ib_addon.shape import Shape


def test_scan_noise_is_found_rough_and_smoothed_back():
    body = makehuman.load_body()
    faces = np.array(body.faces)
    clean = Shape(body.vertices, faces)
    noisy = Shape(scan_noise(np.array(body.vertices), faces, seed=1), faces)
    clean_roughness = roughness(clean.mesh.vertices, faces)
    noisy_roughness = roughness(noisy.mesh.vertices, faces)
    assert 4 < clean_roughness < 12 and noisy_roughness > 2 * clean_roughness
    # smoothing takes the noise away, and little of a clean body's angles (its curvature)
    assert roughness(taubin_smoothed(noisy.mesh.vertices, faces), faces) < ROUGH_DROP * noisy_roughness
    assert roughness(taubin_smoothed(clean.mesh.vertices, faces), faces) > 0.8 * clean_roughness
    assert smoothed_sides(clean, clean) == (None, None)
    source_side, target_side = smoothed_sides(clean, noisy)
    assert source_side is None and target_side.vertex_count == noisy.vertex_count
    assert np.array_equal(target_side.mesh.faces, noisy.mesh.faces)
    assert roughness(target_side.mesh.vertices, faces) < 1.3 * clean_roughness
    # the smoothing moves the noisy body's vertices by about the noise (2 mm along the normal on a 1.7 m body)
    points = np.array(noisy.mesh.vertices)
    moved = np.linalg.norm(taubin_smoothed(points, faces) - points, axis=1)
    assert np.median(moved) < 0.003 * np.ptp(points[:, 1])
    clean_points = np.array(body.vertices)
    noisy_points = scan_noise(clean_points, faces, seed=1)
    gap = lambda points: np.median(np.linalg.norm(points - clean_points, axis=1))
    assert gap(taubin_smoothed(noisy_points, faces)) < 0.75 * gap(noisy_points)  # nearer the body the scan samples
    source_side, target_side = smoothed_sides(noisy, clean)
    assert target_side is None and source_side is not None


def test_a_coarse_clean_mesh_is_not_taken_for_noise():
    import trimesh

    for subdivisions in (1, 2, 4):  # 42 to 2562 vertices: the angles grow as the mesh coarsens, and are no noise
        sphere = trimesh.creation.icosphere(subdivisions=subdivisions)
        assert smoothed_sides(Shape(sphere.vertices, sphere.faces), Shape(sphere.vertices, sphere.faces)) == (None, None)


@pytest.fixture(scope="module")
def noisy_pair():
    """``bench bodies``' noisy partial pair: the bundled body → a tall thin woman in a torso twist with scan noise."""
    return make_pair("partial", ("base", None), ("woman_thin_tall", "torso_twist"), "noise", seed=13)


def test_a_noisy_scan_is_mapped_as_well_as_a_clean_one(noisy_pair):
    pair = noisy_pair
    source, target = Shape(pair.source_vertices, pair.source_faces), Shape(pair.target_vertices, pair.target_faces)
    estimate = estimate_map(source, target, 100, 100, "auto")
    accuracy = np.mean(pair.source_labels[estimate.p2p] == pair.target_labels)
    assert accuracy > 0.955, accuracy  # 0.947 without the smoothing, 0.971 on the same body without noise
    assert estimate.mode == "intrinsic" and estimate.quality.scan.smoothed == "target"
