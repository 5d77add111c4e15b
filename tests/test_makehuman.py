"""Tests of the MakeHuman test/benchmark data module (bench.makehuman)."""

import subprocess
import sys

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from bench import makehuman as mh


@pytest.fixture(scope="module")
def body():
    return mh.load_body()


@pytest.fixture(scope="module")
def segments(body):
    return mh.body_part_segments(body)


def unique_edges(faces):
    return np.unique(np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1), axis=0)


def edge_lengths(vertices, edges):
    return np.linalg.norm(vertices[edges[:, 0]] - vertices[edges[:, 1]], axis=1)


def is_closed_manifold(faces):
    """Every undirected edge in exactly two faces, every directed edge in one."""
    directed = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    _, undirected_counts = np.unique(np.sort(directed, axis=1), axis=0, return_counts=True)
    _, directed_counts = np.unique(directed, axis=0, return_counts=True)
    return bool((undirected_counts == 2).all() and (directed_counts == 1).all())


def n_components(n_vertices, faces):
    edges = unique_edges(faces)
    graph = coo_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), (n_vertices,) * 2)
    labels = connected_components(graph, directed=False)[1]
    return len(np.unique(labels[np.unique(faces)]))


# ---------------------------------------------------------------- the body


def test_body_mesh(body):
    assert body.vertices.shape == (13380, 3)
    assert body.faces.shape == (26756, 3)
    assert np.array_equal(np.unique(body.faces), np.arange(13380))
    height = np.ptp(body.vertices[:, 1])
    assert 1.5 < height < 1.8  # metres, Y up


def test_body_keeps_obj_vertex_order(body):
    all_vertices, _ = mh.read_obj(mh.DATA_DIR / "base.obj")
    assert np.array_equal(body.vertices, all_vertices[:13380] * 0.1)


def test_body_is_closed_manifold_single_component(body):
    assert is_closed_manifold(body.faces)
    assert n_components(len(body.vertices), body.faces) == 1


def test_weights(body):
    assert body.bone_weights.shape == (13380, 163)
    assert len(body.bone_names) == 163
    assert (body.bone_weights >= 0).all()
    np.testing.assert_allclose(body.bone_weights.sum(axis=1), 1.0, atol=1e-9)


def test_rig(body):
    assert (body.bone_parents == -1).sum() == 1
    assert body.bone_names[np.flatnonzero(body.bone_parents == -1)[0]] == "root"
    shoulder = body.bone_heads[body.bone_index("upperarm01.L")]
    np.testing.assert_allclose(shoulder, [0.17, 0.53, 0.015], atol=0.01)
    parent = body.bone_index("lowerarm01.L")
    assert body.bone_parents[body.bone_index("lowerarm02.L")] == parent


def test_obj_round_trip(tmp_path, body):
    path = tmp_path / "rest.obj"
    mh.write_obj(path, body.vertices, body.faces)
    vertices, faces = mh.read_obj(path)
    np.testing.assert_allclose(vertices, body.vertices, atol=1e-6)
    assert np.array_equal(faces, body.faces)


# ---------------------------------------------------------------- posing


def test_zero_rotations_are_identity(body):
    np.testing.assert_allclose(mh.pose_body(body, {}), body.vertices, atol=1e-12)
    zeros = {name: ((0.0, 0.0, 1.0), 0.0) for name in body.bone_names}
    np.testing.assert_allclose(mh.pose_body(body, zeros), body.vertices, atol=1e-12)


def test_rotation_forms_agree(body):
    matrix = mh.rotation_matrix((0, 0, 1), -30.0)
    by_pair = mh.pose_body(body, {"upperarm01.L": ((0, 0, 1), -30.0)})
    by_matrix = mh.pose_body(body, {"upperarm01.L": matrix})
    np.testing.assert_allclose(by_pair, by_matrix, atol=1e-12)


def test_unknown_bone_is_rejected(body):
    with pytest.raises(KeyError):
        mh.pose_body(body, {"tail.L": ((0, 0, 1), 10.0)})


def test_arm_rotation_moves_the_hand_rigidly(body):
    tip = mh.landmarks(body)["hand_tip.L"]
    other_tip = mh.landmarks(body)["hand_tip.R"]
    shoulder = body.bone_heads[body.bone_index("upperarm01.L")]
    posed = mh.pose_body(body, {"upperarm01.L": ((0, 0, 1), -35.0)})
    assert np.linalg.norm(posed[tip] - body.vertices[tip]) > 0.2
    assert posed[tip, 0] < body.vertices[tip, 0] - 0.1  # towards the body
    np.testing.assert_allclose(
        np.linalg.norm(posed[tip] - shoulder), np.linalg.norm(body.vertices[tip] - shoulder)
    )
    np.testing.assert_allclose(posed[other_tip], body.vertices[other_tip], atol=1e-12)


def subtree(body, name):
    """Indices of bone ``name`` and all its descendants."""
    members = {body.bone_index(name)}
    for _ in range(len(body.bone_names)):
        members |= {b for b, p in enumerate(body.bone_parents) if p in members}
    return sorted(members)


def test_children_follow_parents(body):
    """Bending the elbow, then rotating the shoulder, moves the forearm rigidly."""
    shoulder = body.bone_heads[body.bone_index("upperarm01.L")]
    turn = mh.rotation_matrix((0, 0, 1), -35.0)
    bent = mh.pose_body(body, {"lowerarm01.L": (mh.ELBOW_HINGE_L, 40.0)})
    both = mh.pose_body(body, {"lowerarm01.L": (mh.ELBOW_HINGE_L, 40.0), "upperarm01.L": turn})
    forearm = body.bone_weights[:, subtree(body, "lowerarm01.L")].sum(axis=1) > 1 - 1e-9
    assert forearm.sum() > 1000
    assert np.abs(bent[forearm] - body.vertices[forearm]).max() > 0.05
    expected = (bent[forearm] - shoulder) @ turn.T + shoulder
    np.testing.assert_allclose(both[forearm], expected, atol=1e-12)


def test_pose_library(body):
    assert len(mh.POSES) >= 10
    big = 0
    for rotations in mh.POSES.values():
        angles = [np.degrees(np.arccos((np.trace(m) - 1) / 2)) for m in rotations.values()]
        big += max(angles) >= 45.0
    assert big >= 5
    collection = mh.posed_collection(body)
    assert [name for name, _ in collection] == list(mh.POSES)


@pytest.mark.parametrize("name", list(mh.POSES))
def test_pose_keeps_the_mesh_sound(body, name):
    edges = unique_edges(body.faces)
    rest = edge_lengths(body.vertices, edges)
    posed = mh.pose_body(body, mh.POSES[name])
    ratio = edge_lengths(posed, edges) / rest
    assert np.abs(posed - body.vertices).max() > 0.05
    # edges whose two ends follow one bone only are moved rigidly
    weights = body.bone_weights
    single = weights.max(axis=1) > 1 - 1e-9
    rigid = single[edges].all(axis=1) & (
        weights[edges[:, 0]].argmax(axis=1) == weights[edges[:, 1]].argmax(axis=1)
    )
    np.testing.assert_allclose(ratio[rigid], 1.0, atol=1e-9)
    # and the rest only stretches locally (linear blend skinning at joints)
    assert np.median(np.abs(ratio - 1)) < 0.01
    assert 0.75 < np.percentile(ratio, 1) and np.percentile(ratio, 99) < 1.35


# ---------------------------------------------------------------- segments


def test_every_bone_in_one_part(body):
    parts = {mh.part_of_bone(name) for name in body.bone_names}
    assert parts == set(mh.part_names())


def test_segments_cover_the_body(body, segments):
    names, labels, indicator = segments
    assert 16 <= len(names) <= 24
    assert labels.shape == (13380,)
    assert indicator.shape == (13380, len(names))
    np.testing.assert_array_equal(indicator.sum(axis=1), 1.0)
    np.testing.assert_array_equal(indicator.argmax(axis=1), labels)
    assert (np.bincount(labels, minlength=len(names)) > 0).all()


def test_segments_are_contiguous(body, segments):
    names, labels, _ = segments
    for part in range(len(names)):
        faces = body.faces[(labels[body.faces] == part).all(axis=1)]
        assert n_components(len(body.vertices), faces) == 1, names[part]


def test_segments_are_mirror_symmetric(segments):
    names, labels, _ = segments
    sizes = dict(zip(names, np.bincount(labels, minlength=len(names))))
    for name in names:
        if name.endswith(".L"):
            left, right = sizes[name], sizes[name[:-2] + ".R"]
            assert abs(left - right) <= 0.1 * max(left, right), name


# ---------------------------------------------------------------- landmarks


def test_landmarks(body, segments):
    names, labels, _ = segments
    marks = mh.landmarks(body)
    assert len(marks) >= 5
    assert set(marks) == set(mh.LANDMARK_PARTS)
    for landmark, vertex in marks.items():
        assert names[labels[vertex]] == mh.LANDMARK_PARTS[landmark], landmark
    y = body.vertices[:, 1]
    assert y[marks["head_top"]] == y.max()
    assert y[marks["foot_tip.L"]] < y[marks["crotch"]] < y[marks["shoulder_top.L"]]


def test_landmarks_are_mirror_images(body):
    marks = mh.landmarks(body)
    for landmark in marks:
        if landmark.endswith(".L"):
            left = body.vertices[marks[landmark]]
            right = body.vertices[marks[landmark[:-2] + ".R"]]
            np.testing.assert_allclose(left * [-1, 1, 1], right, atol=1e-6)


# ---------------------------------------------------------------- other connectivities


def test_closest_surface_points_match_brute_force(body):
    rng = np.random.default_rng(0)
    points = body.vertices[rng.integers(0, 13380, 40)] + rng.normal(scale=0.02, size=(40, 3))
    _, _, distance = mh.closest_surface_points(points, body.vertices, body.faces)
    triangles = body.vertices[body.faces]
    for point, found in zip(points, distance):
        closest = mh._closest_on_triangles(
            np.broadcast_to(point, (len(triangles), 3)), *triangles.transpose(1, 0, 2)
        )
        assert found == pytest.approx(np.linalg.norm(closest - point, axis=1).min(), abs=1e-12)


def test_notoes_alignment(body):
    vertices, faces = mh.load_notoes()
    assert vertices.shape == (12272, 3)
    assert faces.shape == (24540, 3)
    assert is_closed_manifold(faces)
    p2p, residual = mh.ground_truth_p2p_to_body(vertices, body)
    assert residual.max() < 1e-6
    np.testing.assert_allclose(body.vertices[p2p], vertices, atol=1e-6)
    np.testing.assert_allclose(vertices.min(axis=0), body.vertices.min(axis=0), atol=1e-3)


# ---------------------------------------------------------------- Blender


def test_remeshed_copies():
    pytest.importorskip("bpy")
    from bench import remesh

    body = mh.load_body()
    posed = mh.pose_body(body, mh.POSES["sitting"])
    vertices, faces, p2p = remesh.remeshed_copy(posed, body.faces, mode="voxel")
    assert 5000 <= len(vertices) <= 15000
    assert n_components(len(vertices), faces) == 1
    assert remesh.component_count(len(vertices), faces) == 1
    assert remesh.genus(len(vertices), faces) == 0  # no limbs fused together
    assert is_closed_manifold(faces)
    assert p2p.shape == (len(vertices),)
    _, residual = mh.closest_vertex_map(vertices, posed, body.faces)
    assert np.percentile(residual, 99) < 0.01 and residual.max() < 0.02
    assert np.linalg.norm(posed[p2p] - vertices, axis=1).max() < 0.05

    vertices, faces, p2p = remesh.remeshed_copy(body.vertices, body.faces, "decimate", ratio=0.4)
    assert abs(len(vertices) - 0.4 * 13380) < 500
    assert n_components(len(vertices), faces) == 1
    assert np.linalg.norm(body.vertices[p2p] - vertices, axis=1).max() < 0.03


def test_collection_on_disk(tmp_path):
    pytest.importorskip("bpy")
    summary = mh.write_collection(tmp_path)
    assert summary["remeshed_components"] == 1
    rest, faces = mh.read_obj(tmp_path / "rest.obj")
    np.testing.assert_allclose(rest, mh.load_body().vertices, atol=1e-6)
    for name in mh.POSES:
        posed, posed_faces = mh.read_obj(tmp_path / f"pose_{name}.obj")
        assert posed.shape == rest.shape and np.array_equal(posed_faces, faces)
    for mesh in ("notoes", "posed_remeshed"):
        vertices, _ = mh.read_obj(tmp_path / f"{mesh}.obj")
        p2p = np.load(tmp_path / f"{mesh}_p2p.npy")
        assert p2p.shape == (len(vertices),) and 0 <= p2p.min() and p2p.max() < len(rest)
    with np.load(tmp_path / "segments.npz") as segments:
        assert set(segments.files) == set(mh.part_names())
        np.testing.assert_array_equal(sum(segments[k] for k in segments.files), 1.0)
    with np.load(tmp_path / "skin_weights.npz") as weights:
        np.testing.assert_allclose(sum(weights[k] for k in weights.files), 1.0, atol=1e-9)
    pairs = np.loadtxt(tmp_path / "landmarks.txt", dtype=np.int64)
    assert pairs.shape == (len(mh.LANDMARK_PARTS), 2)
    assert np.array_equal(pairs[:, 0], pairs[:, 1])
    assert "sitting" in (tmp_path / "README.txt").read_text()


def test_importing_does_not_need_blender():
    code = (
        "import sys, bench.makehuman, bench.remesh; "
        "sys.exit('bpy' in sys.modules)"
    )
    subprocess.run([sys.executable, "-c", code], check=True, cwd=mh.DATA_DIR.parents[1])
