from pathlib import Path

import numpy as np
import pytest
import trimesh

from ib_addon import InputError
from ib_addon.io import check_output_path, load_groups, load_mesh, load_p2p, read_obj, save_groups

ROOT = Path(__file__).resolve().parents[1]


def obj_vertices(path):
    rows = [line.split()[1:4] for line in path.read_text().splitlines() if line.startswith("v ")]
    return np.array(rows, dtype=float)


def test_obj_with_texture_coordinates_keeps_the_files_vertex_order():
    path = ROOT / "data" / "makehuman" / "base.obj"
    vertices, faces = load_mesh(path)
    assert np.allclose(vertices, obj_vertices(path))
    assert faces.max() < len(vertices)


def test_group_files_round_trip(tmp_path):
    groups = {"upperarm01.L": np.linspace(0, 1, 7), "head": np.zeros(7)}
    save_groups(tmp_path / "g.npz", groups)
    loaded = load_groups(tmp_path / "g.npz")
    assert list(loaded) == list(groups)
    assert np.allclose(loaded["upperarm01.L"], groups["upperarm01.L"], atol=1e-7)
    assert [p.name for p in tmp_path.iterdir()] == ["g.npz"]


def test_group_files_must_hold_vectors(tmp_path):
    np.savez(tmp_path / "bad.npz", table=np.zeros((3, 3)))
    with pytest.raises(InputError, match="1-D"):
        load_groups(tmp_path / "bad.npz")
    (tmp_path / "junk.npz").write_bytes(b"junk")
    with pytest.raises(InputError, match="could not read"):
        load_groups(tmp_path / "junk.npz")


def test_obj_with_several_materials_keeps_one_vertex_per_v_line(tmp_path):
    # trimesh's reader copies the vertex list once per material; ours reads the v lines once
    mesh = trimesh.creation.icosphere(subdivisions=2)
    lines = [f"v {float(x)!r} {float(y)!r} {float(z)!r}" for x, y, z in mesh.vertices]
    for i, face in enumerate(mesh.faces):
        if i % 100 == 0:
            lines.append(f"usemtl material{(i // 100) % 3}")
        lines.append("f " + " ".join(f"{j + 1}/{j + 1}" for j in face))
    path = tmp_path / "materials.obj"
    path.write_text("mtllib none.mtl\n" + "\n".join(lines) + "\n")
    vertices, faces = load_mesh(path)
    assert np.array_equal(vertices, np.asarray(mesh.vertices))
    assert np.array_equal(faces, np.asarray(mesh.faces))


def test_obj_reader_gives_trimeshs_arrays_for_one_material():
    # the same triangulation and order as trimesh (quads, mixed triangles and quads): results do not move
    for name in ("base.obj", "notoes.obj"):
        path = ROOT / "data" / "makehuman" / name
        reference = trimesh.load(str(path), process=False, maintain_order=True, force="mesh")
        vertices, faces = read_obj(path)
        assert np.array_equal(vertices, np.asarray(reference.vertices))
        assert np.array_equal(faces, np.asarray(reference.faces))


def test_obj_reader_statements(tmp_path):
    path = tmp_path / "odd.obj"
    path.write_text(
        "# comment\n"
        "o first\nv 0 0 0 # trailing comment\nv 1 0 0\n  v 0 1 0 1.0\nv 0 0 \\\n 1\n"
        "vt 0 0\nvn 0 0 1\ng part\ns off\n"
        "f 1 2 3\nf -4/1 -2/1 -1/1\nf 1//1 2//1 3//1 4//1\nl 1 2\n"
    )
    vertices, faces = read_obj(path)
    assert np.array_equal(vertices, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    assert faces.tolist() == [[0, 1, 2], [0, 2, 3], [0, 1, 2], [2, 3, 0]]  # a quad as (0, 1, 2), (2, 3, 0)
    for text, message in (
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n", "names no vertex"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "names no vertex"),
        ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "three coordinates"),
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", "three corners"),
        ("v 0 0 0\nv 1 0 x\nv 0 1 0\nf 1 2 3\n", "could not read"),
    ):
        path.write_text(text)
        with pytest.raises(InputError, match=message):
            read_obj(path)


def test_a_folder_or_a_single_array_is_not_a_groups_file(tmp_path):
    with pytest.raises(InputError, match="folder"):
        load_groups(tmp_path)
    with pytest.raises(InputError, match="folder"):
        load_mesh(tmp_path)
    np.save(tmp_path / "one.npy", np.zeros(5))
    with pytest.raises(InputError, match="single array"):
        load_groups(tmp_path / "one.npy")
    np.savez(tmp_path / "map.npz", p2p=np.zeros(5, dtype=int))
    with pytest.raises(InputError, match="npz"):
        load_p2p(tmp_path / "map.npz")


def test_outputs_never_replace_folders_or_special_files(tmp_path):
    with pytest.raises(InputError, match="is a folder"):
        save_groups(tmp_path, {"a": np.zeros(3)})
    with pytest.raises(InputError, match="not a regular file"):
        check_output_path("/dev/null")
    check_output_path(tmp_path / "new.npz")  # a new file in an existing folder is fine
