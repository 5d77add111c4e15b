"""Messy garments: loose pieces, non-manifold edges, duplicate vertices, zero-area faces, flipped faces,
open borders, a target far larger or smaller than the source. A sane result, or one clear message."""

import json

import numpy as np
import pytest
import trimesh

from cli_runner import run
from ib_addon import InputError, Shape, transfer_groups
from test_surface_transfer import cap, skin_groups, sphere


def groups_of(vertices):
    w = skin_groups(vertices)
    return {f"g{j}": w[:, j] for j in range(3)}


def truth_at(points):
    return skin_groups(points / np.linalg.norm(points, axis=1, keepdims=True))


def joined(*meshes):
    vertices, faces, offset = [], [], 0
    for v, f in meshes:
        vertices.append(v)
        faces.append(np.asarray(f) + offset)
        offset += len(v)
    return np.vstack(vertices), np.vstack(faces)


@pytest.fixture(scope="module")
def source():
    return sphere(3)


def button(centre, radius=0.03):
    v, f = sphere(1, radius)
    return v + centre, f


def test_a_garment_in_several_loose_pieces_keeps_its_weights(source):
    shirt = cap(*sphere(4, radius=1.04), above=0.0)
    direction = np.array([0.6, 0.0, 0.8])
    buttons = [button(1.06 * d / np.linalg.norm(d)) for d in (direction, direction + [0, 0.2, 0], direction - [0, 0.2, 0])]
    belt_v, belt_f = cap(*sphere(3, radius=1.05), above=-0.1)
    belt_keep = np.all(belt_v[belt_f, 2] < 0.1, axis=1)
    vertices, faces = joined(shirt, *buttons, (belt_v, belt_f[belt_keep]))
    result = transfer_groups(Shape(*source), Shape(vertices, faces), groups_of(source[0]), map_mode="auto")
    assert result.report["map"]["mode"] == "surface" and result.report["surface"]["pieces"] >= 5
    used = np.unique(faces)  # vertices in no face are loose: they get no weight
    assert np.max(np.abs(result.weights[used].sum(axis=1) - 1.0)) < 1e-6
    assert np.abs(result.weights[used] - truth_at(vertices[used])).sum(axis=1).mean() < 0.06


def test_a_piece_far_from_the_body_takes_the_nearest_weights(source):
    shirt = cap(*sphere(4, radius=1.04), above=0.0)
    far = button(np.array([0.0, 0.0, 1.6]), radius=0.05)  # a pompom well off the surface
    vertices, faces = joined(shirt, far)
    result = transfer_groups(Shape(*source), Shape(vertices, faces), groups_of(source[0]), map_mode="surface")
    assert result.report["surface"]["pieces_without_accepted_vertex"] == 1
    assert np.max(np.abs(result.weights.sum(axis=1) - 1.0)) < 1e-6
    pompom = np.arange(len(shirt[0]), len(vertices))
    assert np.all(np.argmax(result.weights[pompom], axis=1) == 2)  # the top group, as at the nearest points


def test_non_manifold_duplicate_degenerate_and_flipped_faces_give_a_partition(source):
    v, f = cap(*sphere(4, radius=1.03), above=0.2)
    rng = np.random.default_rng(0)
    f = f.copy()
    flip = rng.random(len(f)) < 0.2
    f[flip] = f[flip][:, ::-1]  # inconsistent winding
    edge = f[0, :2]
    fin = np.vstack([v, v[edge].mean(axis=0) + [0.0, 0.0, 0.02]])  # a third face on an edge: non-manifold
    faces = np.vstack([f, [[edge[0], edge[1], len(v)]], [[f[5, 0], f[5, 0], f[5, 1]]]])  # and a zero-area face
    duplicated = np.vstack([fin, fin[f[10]]])  # unwelded copies of one triangle's corners
    faces = np.vstack([faces, [[len(fin), len(fin) + 1, len(fin) + 2]]])
    result = transfer_groups(Shape(*source), Shape(duplicated, faces), groups_of(source[0]), map_mode="auto")
    assert result.report["map"]["mode"] == "surface"
    used = np.unique(faces)
    assert np.max(np.abs(result.weights[used].sum(axis=1) - 1.0)) < 1e-6
    assert np.abs(result.weights[used] - truth_at(duplicated[used])).sum(axis=1).mean() < 0.06


def test_a_target_far_larger_is_not_taken_for_a_garment_and_surface_refuses_it(source, tmp_path):
    big = cap(*sphere(3, radius=100.0), above=0.0)
    small = cap(*sphere(3, radius=1.02), above=0.9)  # a tiny patch on the sphere's top: a part
    groups = groups_of(source[0])
    result = transfer_groups(Shape(*source), Shape(*small), groups, map_mode="auto")
    assert result.report["choice"]["mode"] == "surface"
    with pytest.raises(InputError, match=r"the target is \d+ × the source.s size as placed"):
        transfer_groups(Shape(*source), Shape(*big), groups, map_mode="surface")
    trimesh.Trimesh(*source, process=False).export(tmp_path / "source.ply")
    trimesh.Trimesh(*big, process=False).export(tmp_path / "big.ply")
    np.savez(tmp_path / "groups.npz", **groups)
    out = tmp_path / "out.npz"
    completed = run("transfer", tmp_path / "source.ply", tmp_path / "big.ply", "--groups", tmp_path / "groups.npz",
                    "--out", out, "--map", "surface")
    assert completed.returncode == 2 and "place the target on the source" in completed.stderr
    assert not out.exists()


def test_the_cli_reports_auto_s_choice_and_keeps_the_partition(source, tmp_path):
    shirt = cap(*sphere(4, radius=1.04), above=-0.3)
    trimesh.Trimesh(*source, process=False).export(tmp_path / "source.ply")
    trimesh.Trimesh(*shirt, process=False).export(tmp_path / "shirt.ply")
    np.savez(tmp_path / "groups.npz", **groups_of(source[0]))
    out, report = tmp_path / "out.npz", tmp_path / "report.json"
    completed = run("transfer", tmp_path / "source.ply", tmp_path / "shirt.ply", "--groups", tmp_path / "groups.npz",
                    "--out", out, "--report", report, "--limit-total", 2)
    assert completed.returncode == 0, completed.stderr
    assert "map: surface: the target lies within" in completed.stderr
    data = json.loads(report.read_text())
    assert data["choice"]["mode"] == "surface" and data["skin"]["partition_of_unity"]
    with np.load(out) as weights:
        rows = np.stack([weights[f"g{j}"] for j in range(3)], axis=1)
    assert np.max(np.abs(rows.sum(axis=1) - 1.0)) < 1e-6 and np.all(np.count_nonzero(rows, axis=1) <= 2)
