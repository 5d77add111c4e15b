"""The surface transfer: inpainting against a dense solve, acceptance, auto's choice, skin-weight finishing."""

import numpy as np
import pytest
import trimesh

from ib_addon import InputError, Shape, transfer_groups
from ib_addon.map_choice import around_figures
from ib_addon.skin_weights import SkinOptions, finish_skin_weights, is_partition_of_unity, limit_total, normalize_rows
from ib_addon.surface_transfer import SurfaceOptions, inpaint, match_surfaces, smoothness_energy


def sphere(subdivisions=3, radius=1.0):
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=radius)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def skin_groups(vertices):
    """Three smooth groups forming a partition of unity (softmax of the height)."""
    logits = np.stack([-4 * vertices[:, 2], np.zeros(len(vertices)), 4 * vertices[:, 2]], axis=1)
    w = np.exp(logits)
    return w / w.sum(axis=1, keepdims=True)


def cap(vertices, faces, above):
    keep = np.all(vertices[faces, 2] > above, axis=1)
    used = np.unique(faces[keep])
    remap = -np.ones(len(vertices), dtype=np.int64)
    remap[used] = np.arange(used.size)
    return vertices[used], remap[faces[keep]]


def test_inpainting_matches_a_dense_solve_and_keeps_row_sums():
    v, f = sphere(2)
    q = smoothness_energy(v, f)
    assert np.allclose(q @ np.ones(len(v)), 0.0, atol=1e-9)  # constants in the null space
    values = skin_groups(v)
    known = v[:, 0] < 0.3
    labels = np.zeros(len(v), dtype=np.int64)
    out = inpaint(q, known, values, labels)
    dense = q.toarray()
    u, k = np.flatnonzero(~known), np.flatnonzero(known)
    expected = np.linalg.solve(dense[np.ix_(u, u)], -dense[np.ix_(u, k)] @ values[k])
    assert np.allclose(out[u], expected, atol=1e-8)
    assert np.array_equal(out[k], values[k])
    assert np.allclose(out.sum(axis=1), 1.0, atol=1e-8)


def test_a_piece_without_accepted_vertices_keeps_the_closest_values():
    v, f = sphere(1)
    second = v + [5.0, 0.0, 0.0]
    vertices, faces = np.vstack([v, second]), np.vstack([f, f + len(v)])
    values = np.random.default_rng(0).random((len(vertices), 2))
    known = np.zeros(len(vertices), dtype=bool)
    known[: len(v) // 2] = True
    labels = np.repeat([0, 1], len(v))
    out = inpaint(smoothness_energy(vertices, faces), known, values, labels)
    assert np.array_equal(out[len(v):], values[len(v):])
    assert not np.allclose(out[len(v) // 2: len(v)], values[len(v) // 2: len(v)])


def test_a_piece_wound_the_other_way_is_accepted_and_the_angle_test_rejects():
    v, f = sphere(3)
    source = Shape(v, f)
    shell_v, shell_f = cap(*sphere(3, radius=1.05), above=0.0)
    match = match_surfaces(source, Shape(shell_v, shell_f[:, ::-1]), SurfaceOptions())
    assert match.accepted.mean() > 0.95  # wound the other way, turned back
    moved = Shape(shell_v + [0.3, 0.0, 0.0], shell_f)  # off centre: normals apart by up to some 17 degrees
    assert match_surfaces(source, moved, SurfaceOptions(distance=0.5)).accepted.mean() > 0.95
    assert match_surfaces(source, moved, SurfaceOptions(distance=0.5, angle=5.0)).accepted.mean() < 0.9


def test_auto_takes_the_surface_transfer_for_a_cap_around_the_sphere_and_keeps_the_partition():
    v, f = sphere(3)
    groups = skin_groups(v)
    shell_v, shell_f = cap(*sphere(4, radius=1.04), above=-0.2)
    source, target = Shape(v, f), Shape(shell_v, shell_f)
    figures = around_figures(source, target)
    assert figures.lies_around and figures.share > 0.99
    result = transfer_groups(source, target, {f"g{j}": groups[:, j] for j in range(3)}, map_mode="auto")
    assert result.report["map"]["mode"] == "surface"
    assert result.report["choice"]["mode"] == "surface" and "within" in result.report["choice"]["reason"]
    assert np.max(np.abs(result.weights.sum(axis=1) - 1.0)) < 1e-6
    truth = skin_groups(shell_v / np.linalg.norm(shell_v, axis=1, keepdims=True))
    assert np.abs(result.weights - truth).sum(axis=1).mean() < 0.05


def test_whole_sphere_pairs_do_not_take_the_surface_transfer():
    v, f = sphere(3)
    other = v * [1.0, 1.0, 1.6]  # stretched: outside at the poles, covering all of the source
    figures = around_figures(Shape(v, f), Shape(other, f))
    assert not figures.lies_around


def test_a_target_far_from_the_source_is_refused_with_a_message():
    v, f = sphere(2)
    far_v, far_f = cap(*sphere(2, radius=40.0), above=0.0)
    with pytest.raises(InputError, match="place the target on the source"):
        transfer_groups(Shape(v, f), Shape(far_v, far_f), {"a": skin_groups(v)[:, 0], "b": skin_groups(v)[:, 1]},
                        map_mode="surface")


def test_skin_finishing_keeps_the_partition_limits_and_cleans():
    rng = np.random.default_rng(1)
    w = rng.random((50, 6)) * (rng.random((50, 6)) > 0.3)
    w[:, 0] += 0.01
    source = w / w.sum(axis=1, keepdims=True)
    assert is_partition_of_unity(source) and not is_partition_of_unity(source * 0.9)
    noisy = source * rng.uniform(0.5, 1.8, size=(50, 1)) - 0.05
    out, figures = finish_skin_weights(noisy, SkinOptions(limit_total=4, clean=0.02), True)
    assert figures["partition_error"] < 1e-6 and np.max(np.abs(out.sum(axis=1) - 1)) < 1e-6
    assert np.all(np.count_nonzero(out, axis=1) <= 4) and np.all((out == 0) | (out >= 0.02 - 1e-12))
    untouched, figures = finish_skin_weights(noisy, SkinOptions(partition="off"), True)
    assert not figures["partition_of_unity"] and np.max(np.abs(untouched.sum(axis=1) - 1)) > 0.1


def test_normalize_leaves_locked_groups_alone():
    w = np.array([[0.2, 0.2, 0.2], [0.7, 0.6, 0.1]])
    locked = np.array([True, False, False])
    out = normalize_rows(w, np.ones(2), locked)
    assert np.allclose(out[:, 0], w[:, 0]) and np.allclose(out.sum(axis=1), 1.0)
    assert np.allclose(out[0, 1:], [0.4, 0.4])
    assert np.array_equal(limit_total(np.array([[0.1, 0.5, 0.4]]), 1, locked)[0], [0.1, 0.0, 0.0])
