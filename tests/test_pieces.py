"""Meshes in several pieces: small pieces left out of the spectrum, their own atoms, and their map."""

import numpy as np
import trimesh

from ib_addon import IndicatorBasis, Shape
from ib_addon.alignment import similarity_transform
from ib_addon.correspondence.other_pieces import map_other_pieces
from ib_addon.settings import Settings
from ib_addon.spectrum import SMALL_PIECE_SHARE, laplacian_spectrum, spectral_vertices
from ib_addon.transfer import approximate_groups, transfer_groups


def body_and_beads(count: int, radius: float = 0.05):
    """A unit icosphere (2562 vertices, first) and ``count`` small icospheres beside it, each far below 1 % of the area."""
    body = trimesh.creation.icosphere(subdivisions=4)
    beads = [
        trimesh.Trimesh(trimesh.creation.icosphere(subdivisions=1).vertices * radius + [1.2 + 0.15 * i, 0.0, 0.0],
                        trimesh.creation.icosphere(subdivisions=1).faces)
        for i in range(count)
    ]
    mesh = trimesh.util.concatenate([body] + beads)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces), len(body.vertices)


def test_small_pieces_are_left_out_and_the_rest_solved_as_alone():
    vertices, faces, n_body = body_and_beads(3)
    shape, alone = Shape(vertices, faces), Shape(vertices[:n_body], faces[: 2 * n_body - 4])
    kept = spectral_vertices(shape.stiffness, shape.mass, 40)
    assert np.array_equal(kept, np.arange(n_body))
    spectrum = laplacian_spectrum(shape.stiffness, shape.mass, 40)
    reference = laplacian_spectrum(alone.stiffness, alone.mass[:n_body], 40)
    # the same pencil up to the unit-area scale: the whole mesh is normalised with the beads' area in it
    scale = shape.mass[:n_body].sum()
    assert np.allclose(spectrum.eigenvalues * scale, reference.eigenvalues, rtol=1e-7, atol=1e-8)
    assert np.array_equal(spectrum.left_out(), np.arange(n_body, vertices.shape[0]))
    assert np.all(spectrum.eigenvectors[n_body:] == 0)
    gram = spectrum.eigenvectors.T @ (shape.mass[:, None] * spectrum.eigenvectors)
    assert np.abs(gram - np.eye(40)).max() < 1e-9


def test_pieces_are_all_kept_when_none_or_all_are_small():
    vertices, faces, _ = body_and_beads(0)
    shape = Shape(vertices, faces)
    assert spectral_vertices(shape.stiffness, shape.mass, 10) is None
    # 120 equal beads: each holds less than 1 % of the area, so none is set apart
    beads = trimesh.util.concatenate([
        trimesh.Trimesh(trimesh.creation.icosphere(subdivisions=1).vertices + [3.0 * i, 0, 0], trimesh.creation.icosphere(subdivisions=1).faces)
        for i in range(120)
    ])
    many = Shape(beads.vertices, beads.faces)
    assert 1.0 / 120 < SMALL_PIECE_SHARE
    assert spectral_vertices(many.stiffness, many.mass, 10) is None


def test_basis_gives_each_small_piece_one_atom_and_centres_only_elsewhere():
    vertices, faces, n_body = body_and_beads(3)
    shape = Shape(vertices, faces)
    basis = IndicatorBasis.build(shape, k=40)
    assert basis.piece_atoms == 3
    assert np.all(basis.samples < n_body)
    pieces = basis.matrix[:, -3:].toarray()
    assert np.array_equal(pieces.sum(axis=0), [42, 42, 42])  # an icosphere of one subdivision has 42 vertices
    assert np.all(pieces[:n_body] == 0) and np.all(pieces.sum(axis=1)[n_body:] == 1)
    assert np.all(basis.coefficients[:, -3:] == 0)
    # on the large piece the basis is the one that piece would have alone, with τ in its own unit area
    share = shape.mass[:n_body].sum()  # the whole mesh has unit area, so the body's eigenvalues are 1/share of its own
    alone = IndicatorBasis.build(Shape(vertices[:n_body], faces[: 2 * n_body - 4]), k=40, taus=[t / share for t in basis.taus])
    assert np.array_equal(basis.samples, alone.samples)
    assert (basis.matrix[:n_body, :-3] != alone.matrix).nnz <= 1e-3 * alone.matrix.nnz  # float32 rounding at γ


def test_many_small_pieces_no_longer_crowd_out_the_eigenfunctions():
    """Before small pieces were set apart, 60 beads took 60 of the 50 eigenpairs as constants."""
    vertices, faces, n_body = body_and_beads(60, radius=0.02)
    smooth = np.zeros(vertices.shape[0])
    smooth[:n_body] = np.clip(vertices[:n_body, 2] * 2.0, 0.0, 1.0)  # a soft cap on the sphere
    on_bead = np.zeros(vertices.shape[0])
    on_bead[n_body + 42 * 7 : n_body + 42 * 8] = 0.6  # one bead's own group
    settings = Settings(k=50)
    whole = approximate_groups(Shape(vertices, faces), {"cap": smooth, "bead": on_bead}, settings)
    alone = approximate_groups(Shape(vertices[:n_body], faces[: 2 * n_body - 4]), {"cap": smooth[:n_body]}, settings)
    assert whole.report["piece_atoms"] == 60
    cap_error = whole.report["groups"]["cap"]["approximation_error"]
    assert cap_error < 1.05 * alone.report["groups"]["cap"]["approximation_error"] + 1e-3
    assert whole.report["groups"]["bead"]["approximation_error"] < 1e-9


def test_a_small_piece_group_crosses_the_identity_with_the_papers_rule():
    vertices, faces, n_body = body_and_beads(3)
    group = np.zeros(vertices.shape[0])
    group[n_body + 42 : n_body + 84] = 1.0  # the second bead
    moved = vertices * 1.5 + [0.0, 2.0, 0.0]
    result = transfer_groups(Shape(vertices, faces), Shape(moved, faces), {"bead": group}, Settings(k=40, output_rule="ib"))
    assert np.allclose(result.weights[:, 0], group, atol=1e-9)
    # through C alone (no point map) a piece atom has nothing to carry it
    source = Shape(vertices, faces)
    basis = IndicatorBasis.build(source, k=40)
    assert basis.transfer(Shape(moved, faces), np.eye(40)).matrix[:, -3:].nnz == 0


def test_similarity_transform_recovers_a_known_one():
    rng = np.random.default_rng(3)
    points = rng.normal(size=(30, 3))
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    rotation *= np.sign(np.linalg.det(rotation))
    scale, found, shift = similarity_transform(points, 2.5 * points @ rotation.T + [1.0, -2.0, 0.5])
    assert np.isclose(scale, 2.5) and np.allclose(found, rotation) and np.allclose(shift, [1.0, -2.0, 0.5])


def test_other_pieces_follow_the_body_onto_their_own_piece():
    vertices, faces, n_body = body_and_beads(2)
    shape = Shape(vertices, faces)
    labels = np.repeat([0, 1, 2], [n_body, 42, 42])
    rotation = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    target_vertices = vertices @ rotation.T + [5.0, 0.0, 0.0]  # meshes meet at unit area: turned and moved, not scaled
    # the target's beads list their vertices in reverse order: a vertex-by-vertex match is needed
    order = np.concatenate([np.arange(n_body), n_body + np.arange(84)[::-1]])
    target_vertices = target_vertices[order]
    target_labels = labels[order]
    keep = np.arange(n_body)
    target_area = shape.mass[order]
    p2p = map_other_pieces(vertices, target_vertices, labels, target_labels, keep, keep, np.arange(n_body), shape.mass, target_area)
    assert np.array_equal(p2p, order)
    # with no piece of the source there, a piece takes the map of its nearest body vertex
    p2p_body = map_other_pieces(vertices[:n_body], target_vertices, labels[:n_body], target_labels, keep, keep, np.arange(n_body),
                                shape.mass[:n_body], target_area)
    nearest = np.argmin(np.linalg.norm(target_vertices[n_body:, None] - target_vertices[None, :n_body], axis=2), axis=1)
    assert np.array_equal(p2p_body[n_body:], nearest)


def test_the_pull_back_in_triangles_is_refined_on_the_largest_pieces():
    from ib_addon.correspondence.intrinsic import triangle_pull_back

    vertices, faces, n_body = body_and_beads(2)
    shape = Shape(vertices, faces)
    pull_back = triangle_pull_back(shape, shape, np.arange(vertices.shape[0]), 30, 30, np.eye(30)).toarray()
    # the beads keep their matched vertex; on the body the identity is refined to itself
    assert np.allclose(pull_back[n_body:], np.eye(vertices.shape[0])[n_body:])
    assert np.allclose(pull_back @ shape.mesh.vertices, shape.mesh.vertices, atol=1e-9)


def test_auto_mode_judges_the_overlap_on_the_largest_pieces():
    """Pieces the other mesh lacks (beads beside a sphere) no longer hide that the bodies lie on each other."""
    from ib_addon.correspondence import estimate_map

    vertices, faces, n_body = body_and_beads(3)
    finer = trimesh.Trimesh(vertices[:n_body], faces[: 2 * n_body - 4]).subdivide()
    source = Shape(vertices, faces)
    for target_vertices in (finer.vertices, finer.vertices * 100.0 + [0.0, 0.0, 250.0]):  # as placed; in other units, moved
        estimate = estimate_map(source, Shape(target_vertices, finer.faces), 20, 20, "auto")
        assert estimate.mode == "spatial", estimate.quality.auto


def test_a_group_only_on_a_piece_the_target_lacks_is_named_in_its_own_warning():
    vertices, faces, n_body = body_and_beads(3)
    groups = {"cap": np.clip(vertices[:, 2], 0.0, 1.0) * (np.arange(vertices.shape[0]) < n_body), "third bead": np.zeros(vertices.shape[0])}
    groups["third bead"][n_body + 84 :] = 1.0
    kept = np.arange(n_body + 84)  # the target: the body and the first two beads, where they are
    target = Shape(vertices[kept], faces[np.all(faces < kept.size, axis=1)])
    result = transfer_groups(Shape(vertices, faces), target, groups, Settings(k=30), map_mode="spatial")
    [warning] = result.report["warnings"]
    assert "'third bead'" in warning and "separate pieces" in warning and "'cap'" not in warning


def test_pieces_only_the_target_has_follow_the_point_map_with_the_papers_rule():
    """Beads the source lacks are left out of the target's spectrum, so C cannot reach them: the atoms follow the point map there."""
    vertices, faces, n_body = body_and_beads(3)
    source = Shape(vertices[:n_body], faces[: 2 * n_body - 4])
    side = (vertices[:n_body, 0] > 0.5).astype(float)  # the beads sit beside this side
    result = transfer_groups(source, Shape(vertices, faces), {"side": side}, Settings(k=30, output_rule="ib"), map_mode="spatial")
    assert np.all(result.weights[n_body:, 0] > 0.5)
    assert np.mean((result.weights[:n_body, 0] > 0.5) == (side > 0.5)) > 0.95


def test_the_spectrum_cache_keeps_the_left_out_pieces(tmp_path):
    from ib_addon.cache import cached_spectrum

    vertices, faces, n_body = body_and_beads(2)
    first, hit = cached_spectrum(Shape(vertices, faces), 20, tmp_path)
    again, hit_again = cached_spectrum(Shape(vertices, faces), 20, tmp_path)
    assert not hit and hit_again
    assert np.array_equal(again.left_out(), np.arange(n_body, vertices.shape[0]))
    assert np.array_equal(again.eigenvectors, first.eigenvectors)


def test_the_pieces_are_labelled_once_and_the_largest_by_area_is_kept():
    from ib_addon.pieces import faces_within, mesh_pieces

    vertices, faces, n_body = body_and_beads(2)
    shape = Shape(vertices, faces)
    pieces = mesh_pieces(shape.mesh.faces, shape.vertex_count)
    assert pieces.count == 3 and np.array_equal(pieces.label, shape.pieces.label)
    assert shape.pieces is shape.pieces  # labelled once
    assert np.array_equal(pieces.largest(shape.mass), np.arange(n_body))
    assert np.isclose(pieces.areas(shape.mass).sum(), shape.mass.sum())
    # the largest piece by area, not by vertex count: weigh the beads up
    heavy = shape.mass.copy()
    heavy[n_body:] *= 1e4
    assert np.all(pieces.largest(heavy) >= n_body)
    kept = faces_within(shape.mesh.faces, np.arange(n_body), shape.vertex_count)
    assert kept.max() < n_body and kept.shape[0] == np.count_nonzero(np.all(shape.mesh.faces < n_body, axis=1))
    piece, keep = shape.main_piece
    assert piece.vertex_count == n_body and np.array_equal(keep, np.arange(n_body)) and shape.main_piece[0] is piece
