"""The spatial map: closest points, alignment and refinement (ib_addon.correspondence.spatial)."""

import numpy as np
import trimesh

from ib_addon import maps
from ib_addon.alignment import SurfaceIndex
from ib_addon.correspondence import estimate_map
from ib_addon.shape import Shape

from map_shapes import lumpy_sphere, permuted


def test_spatial_recovers_a_vertex_permutation_that_identity_gets_wrong():
    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(vertices, faces)
    source, target = Shape(vertices, faces), Shape(new_vertices, new_faces)
    identity = estimate_map(source, target, 30, 30, "identity")
    assert np.mean(identity.p2p == order) < 0.01
    spatial = estimate_map(source, target, 30, 30, "spatial")
    assert np.array_equal(spatial.p2p, order)
    assert spatial.quality.mean_gap == 0.0

def test_spatial_on_another_connectivity_of_the_same_surface():
    coarse, fine = trimesh.creation.icosphere(3), trimesh.creation.icosphere(4)
    source, target = Shape(coarse.vertices, coarse.faces), Shape(fine.vertices, fine.faces)
    estimate = estimate_map(source, target, 30, 30, "spatial")
    truth = SurfaceIndex(coarse.vertices, coarse.faces).closest(fine.vertices).nearest_corner(coarse.faces)
    # same corner up to ties (fine vertices on coarse edge midpoints)
    gap = np.linalg.norm(coarse.vertices[estimate.p2p] - fine.vertices, axis=1)
    assert np.all(gap <= np.linalg.norm(coarse.vertices[truth] - fine.vertices, axis=1) + 1e-9)
    assert estimate.quality.max_gap < 0.01
    # C of the barycentric map is close to orthonormal in the low frequencies
    c = estimate.functional_map[:9, :9]  # degrees 0-2 of the sphere: whole eigenspaces
    assert np.abs(np.abs(np.linalg.svd(c, compute_uv=False)) - 1).max() < 0.05

def test_spatial_with_similarity_alignment_handles_a_moved_copy():
    vertices, faces = lumpy_sphere(3)
    new_vertices, new_faces, order = permuted(vertices, faces)
    rotation = trimesh.transformations.rotation_matrix(0.2, [0, 1, 1])[:3, :3]
    moved = 2.0 * new_vertices @ rotation.T + [1.0, 0.0, 0.5]
    source, target = Shape(vertices, faces), Shape(moved, new_faces)
    estimate = estimate_map(source, target, 30, 30, "spatial", align="similarity")
    assert np.mean(estimate.p2p == order) > 0.95
    assert abs(estimate.quality.alignment.scale - 0.5) < 0.01

def test_spatial_refinement_keeps_an_exact_overlap():
    import trimesh

    from ib_addon.correspondence import estimate_map

    mesh = trimesh.creation.icosphere(subdivisions=3)
    v = np.asarray(mesh.vertices) * (1 + 0.1 * np.asarray(mesh.vertices)[:, :1] ** 2)
    order = np.random.default_rng(2).permutation(len(v))
    source, target = Shape(v, mesh.faces), Shape(v[order], np.argsort(order)[mesh.faces])
    estimate = estimate_map(source, target, 20, 20, "spatial", refine=True)
    assert np.mean(estimate.p2p == order) > 0.95
    assert estimate.quality.zoomout_rounds >= 1

def test_spatial_refinement_on_thinned_rounds_keeps_an_exact_overlap(monkeypatch):
    mesh = trimesh.creation.icosphere(subdivisions=4)
    v = np.asarray(mesh.vertices) * (1 + 0.1 * np.asarray(mesh.vertices)[:, :1] ** 2)
    order = np.random.default_rng(2).permutation(len(v))
    monkeypatch.setattr(maps, "PATCH_VERTICES", 120)
    monkeypatch.setattr(maps, "EXHAUSTIVE_PAIRS", 10)
    monkeypatch.setattr(maps, "THINNED_VERTICES", 600)
    monkeypatch.setattr(maps, "THINNING_ABOVE_VERTICES", 1200)
    source, target = Shape(v, mesh.faces), Shape(v[order], np.argsort(order)[mesh.faces])
    estimate = estimate_map(source, target, 20, 20, "spatial", refine=True)
    assert 600 in target.cells_by_count  # the rounds ran on 600 target vertices
    assert np.mean(estimate.p2p == order) > 0.95
