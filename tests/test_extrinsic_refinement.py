"""The extrinsic refinement of the final point map (ib_addon.correspondence.extrinsic_refinement)."""

from dataclasses import replace

import numpy as np
import pytest

from ib_addon.correspondence import IntrinsicOptions, estimate_map
from ib_addon.correspondence.extrinsic_refinement import (
    ISOMETRIC_DEFECT, commutativity_defect, extrinsic_refined_map, fitted_deformation, similarity_fit,
)
from ib_addon.errors import InputError
from ib_addon.shape import Shape

from map_shapes import bend, lumpy_sphere, permuted

NONE = np.zeros((0, 2), dtype=np.int64)


def test_similarity_fit_recovers_a_proper_similarity_and_never_a_mirror():
    rng = np.random.default_rng(0)
    points = rng.normal(size=(200, 3))
    angle = 0.7
    rotation = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]])
    moved = 1.7 * points @ rotation.T + np.array([0.3, -2.0, 1.0])
    scale, fitted, shift = similarity_fit(points, moved, rng.uniform(0.5, 1.5, 200))
    assert scale == pytest.approx(1.7) and np.allclose(fitted, rotation) and np.allclose(shift, [0.3, -2.0, 1.0])
    mirrored = points * np.array([-1.0, 1.0, 1.0])
    _, fitted, _ = similarity_fit(points, mirrored, np.ones(200))
    assert np.linalg.det(fitted) == pytest.approx(1.0)


def test_fitted_deformation_recovers_a_displacement_in_its_basis():
    """With a vanishing penalty the least squares give back a displacement Φ τ that the basis holds, with the
    point-to-plane term or without; a strong penalty holds the high frequencies back more than the low ones."""
    vertices, faces = lumpy_sphere(3)
    shape = Shape(vertices, faces)
    spectrum = shape.spectrum(20)
    basis = spectrum.eigenvectors
    tau = np.random.default_rng(1).normal(scale=0.02, size=(20, 3))
    points = shape.mesh.vertices
    target = points + basis @ tau
    identity = np.arange(shape.vertex_count)
    normals = np.random.default_rng(2).normal(size=points.shape)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    for plane in (0.0, 10.0):
        fitted = fitted_deformation(points, basis, spectrum.eigenvalues, identity, target, shape.mass, 1e-12, normals, plane)
        assert np.allclose(fitted, tau, atol=1e-6)
    held = fitted_deformation(points, basis, spectrum.eigenvalues, identity, target, shape.mass, 10.0)
    ratio = np.linalg.norm(held, axis=1) / np.linalg.norm(tau, axis=1)
    assert ratio[1:4].mean() > ratio[-4:].mean()


def test_the_refinement_moves_boundaries_to_the_truth_between_bodies_of_other_proportions():
    """The bundled body at rest → a heavy boy walking (another subject, its vertices shuffled): the intrinsic map
    shifts the part boundaries; deforming the source onto the target and matching again in spectral and 3-D
    coordinates brings more target vertices into their true part and closer to their true source vertex."""
    from bench.body_pairs import make_pair

    pair = make_pair("subject", ("base", None), ("boy_heavy", "walking"), seed=1)
    source, target = Shape(pair.source_vertices, pair.source_faces), Shape(pair.target_vertices, pair.target_faces)
    estimate = estimate_map(source, target, 100, 100, "intrinsic", options=IntrinsicOptions(extrinsic_refinement="off"))
    assert estimate.quality.extrinsic is None
    p2p = estimate.point_map
    assert estimate_map(source, target, 100, 100, "intrinsic").quality.extrinsic.refined  # auto, the default

    def figures(p2p):
        error = np.linalg.norm(source.mesh.vertices[p2p] - source.mesh.vertices[pair.truth], axis=1)
        return float(np.mean(pair.source_labels[p2p] == pair.target_labels)), float(np.median(error))

    refined, record, result = extrinsic_refined_map(source, target, p2p, 100, NONE, replace(IntrinsicOptions(), extrinsic_refinement="auto"))
    assert record.refined and record.defect >= ISOMETRIC_DEFECT and record.rounds == 4 and result.p2p is refined
    assert record.residual_deformed < 0.2 * record.residual_aligned
    (before, error_before), (after, error_after) = figures(p2p), figures(refined)
    assert after > before + 0.005, (before, after)
    assert error_after < error_before, (error_before, error_after)


def test_auto_leaves_a_body_in_two_poses_and_off_leaves_everything():
    """One subject at rest and walking is near an isometry (its map's commutativity defect is small): ``auto``
    keeps the map, ``on`` refines it, ``off`` does nothing and reports nothing, nor does ``auto`` on meshes
    above ``extrinsic_refinement_vertices``."""
    from bench.body_pairs import make_pair

    pair = make_pair("pose", ("girl_thin", None), ("girl_thin", "walking"), seed=0)
    source, target = Shape(pair.source_vertices, pair.source_faces), Shape(pair.target_vertices, pair.target_faces)
    truth = pair.truth
    assert commutativity_defect(source, target, truth, 100) < ISOMETRIC_DEFECT
    kept, record, result = extrinsic_refined_map(source, target, truth, 100, NONE, IntrinsicOptions(extrinsic_refinement="auto"))
    assert kept is truth and not record.refined and result is None and record.defect < ISOMETRIC_DEFECT
    refined, record, _ = extrinsic_refined_map(source, target, truth, 100, NONE, IntrinsicOptions(extrinsic_refinement="on"))
    assert record.refined and record.moved_share > 0
    same, record, result = extrinsic_refined_map(source, target, truth, 100, NONE, IntrinsicOptions(extrinsic_refinement="off"))
    assert same is truth and record is None and result is None
    large = IntrinsicOptions(extrinsic_refinement="auto", extrinsic_refinement_vertices=target.vertex_count - 1)
    same, record, result = extrinsic_refined_map(source, target, truth, 100, NONE, large)  # auto: not above the size
    assert same is truth and record is None and result is None


def test_the_intrinsic_map_reports_the_refinement_and_refuses_an_unknown_choice():
    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(bend(vertices), faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    from ib_addon.correspondence import intrinsic_map

    estimate = intrinsic_map(source, target, 30, 30, options=IntrinsicOptions(extrinsic_refinement="on"))
    assert estimate.quality.extrinsic.refined and estimate.pull_back is not None
    assert estimate.pull_back.shape == (target.vertex_count, source.vertex_count)
    assert np.allclose(np.asarray(estimate.pull_back.sum(axis=1)).ravel(), 1.0)
    with pytest.raises(InputError, match="extrinsic refinement"):
        intrinsic_map(source, target, 30, 30, options=IntrinsicOptions(extrinsic_refinement="sometimes"))


def test_one_source_eigensolve_serves_the_map_and_the_refinement(monkeypatch):
    """Where the refinement may run, the source's spectrum is computed once with the refinement's pairs (in the
    map, and by the command line before it); switched off, or for a same-topology pair under ``auto``, the basis's
    k alone."""
    import argparse

    from ib_addon import cli, shape as shape_module
    from ib_addon.correspondence import intrinsic_map
    from ib_addon.correspondence.extrinsic_refinement import ExtrinsicSettings, refinement_spectrum_size

    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, _ = permuted(bend(vertices), faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    largest = max(ExtrinsicSettings().deformation_sizes)
    assert refinement_spectrum_size(source, target, IntrinsicOptions()) == largest
    assert refinement_spectrum_size(source, target, IntrinsicOptions(extrinsic_refinement="off")) == 0
    solves = []
    original = shape_module.laplacian_spectrum
    monkeypatch.setattr(shape_module, "laplacian_spectrum", lambda *a, **k: solves.append(a[2]) or original(*a, **k))
    intrinsic_map(source, target, 30, 30)
    assert solves[0] == largest and solves.count(largest) == 1 and source.spectrum_k == largest

    def asked(map_mode, refinement, second=target):
        args = argparse.Namespace(map=map_mode, extrinsic_refinement=refinement, auto_landmarks="auto",
                                  both_directions="auto", proxy="auto", polish_size=0)
        return cli.source_spectrum_size(args, Shape(vertices, faces), second, 30)

    assert asked("auto", "auto") == largest and asked("intrinsic", "on") == largest
    assert asked("auto", "off") == 30 and asked("spatial", "auto") == 30
    assert asked("auto", "auto", second=Shape(vertices, faces)) == 30  # the same topology: the identity
