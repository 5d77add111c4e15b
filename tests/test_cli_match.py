"""Command line: match, transfer --map/--landmarks/--p2p-out, bench dispatch."""

import json

import numpy as np
import pytest
import trimesh
from cli_runner import run


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A lumpy sphere, a re-indexed copy in place, its order and two groups."""
    folder = tmp_path_factory.mktemp("match")
    sphere = trimesh.creation.icosphere(subdivisions=3)
    x, y, z = sphere.vertices.T
    vertices = sphere.vertices * (1 + 0.3 * y + 0.2 * z**2 + 0.15 * x)[:, None]
    order = np.random.default_rng(0).permutation(len(vertices))
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    trimesh.Trimesh(vertices, sphere.faces, process=False).export(folder / "source.obj")
    trimesh.Trimesh(vertices[order], inverse[sphere.faces], process=False).export(folder / "target.obj")
    np.save(folder / "order.npy", order)
    np.savez(folder / "groups.npz", top=(vertices[:, 2] > 0.2).astype(float), side=(vertices[:, 0] > 0.3).astype(float))
    (folder / "landmarks.txt").write_text(f"{order[0]} 0\n{order[10]} 10\n{order[100]} 100\n")
    return folder


def test_match_auto_recovers_a_reindexed_copy(files, tmp_path):
    out = tmp_path / "p2p.npy"
    result = run("match", files / "source.obj", files / "target.obj", "--out", out, "--k", 20, "--report", tmp_path / "r.json")
    assert result.returncode == 0, result.stderr
    assert np.array_equal(np.load(out), np.load(files / "order.npy"))
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["map"]["mode"] == "spatial" and "auto" in report["map"]


def test_match_intrinsic_with_landmarks_keeps_the_pairs(files, tmp_path):
    out = tmp_path / "p2p.npy"
    result = run("match", files / "source.obj", files / "target.obj", "--out", out, "--k", 30,
                 "--map", "intrinsic", "--landmarks", files / "landmarks.txt")
    assert result.returncode == 0, result.stderr
    p2p, order = np.load(out), np.load(files / "order.npy")
    assert p2p[[0, 10, 100]].tolist() == order[[0, 10, 100]].tolist()
    assert np.mean(p2p == order) > 0.3


def test_transfer_writes_the_point_map_it_used(files, tmp_path):
    out, p2p_out = tmp_path / "moved.npz", tmp_path / "used.npy"
    result = run("transfer", files / "source.obj", files / "target.obj", "--groups", files / "groups.npz",
                 "--out", out, "--k", 20, "--map", "spatial", "--p2p-out", p2p_out, "--report", tmp_path / "r.json")
    assert result.returncode == 0, result.stderr
    order = np.load(files / "order.npy")
    assert np.array_equal(np.load(p2p_out), order)
    with np.load(files / "groups.npz") as groups, np.load(out) as moved:
        assert np.mean((moved["top"] > 0.5) == (groups["top"][order] > 0.5)) > 0.9
    assert json.loads((tmp_path / "r.json").read_text())["map"]["mode"] == "spatial"


@pytest.mark.parametrize("content, message", [("0 1 2\n", "line 1"), ("0 999999\n", "out of range"), ("x y\n", "integers")])
def test_bad_landmark_file_exits_2_with_one_line(files, tmp_path, content, message):
    landmarks = tmp_path / "bad.txt"
    landmarks.write_text(content)
    result = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / "p.npy", "--k", 20,
                 "--map", "intrinsic", "--landmarks", landmarks)
    assert result.returncode == 2
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "p.npy").exists()


def test_landmarks_with_identity_and_unknown_mode_exit_2(files, tmp_path):
    result = run("transfer", files / "source.obj", files / "target.obj", "--groups", files / "groups.npz",
                 "--out", tmp_path / "o.npz", "--map", "identity", "--landmarks", files / "landmarks.txt", "--k", 20)
    assert result.returncode == 2 and "--landmarks" in result.stderr
    result = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / "p.npy", "--map", "p2p")
    assert result.returncode == 2 and "invalid choice" in result.stderr


def test_missing_landmark_file_and_output_folder_exit_2(files, tmp_path):
    result = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / "p.npy",
                 "--map", "intrinsic", "--landmarks", tmp_path / "none.txt", "--k", 20)
    assert result.returncode == 2 and "not found" in result.stderr
    result = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / "no" / "p.npy")
    assert result.returncode == 2 and "output folder" in result.stderr


def test_bench_dispatch_rejects_unknown_names():
    result = run("bench", "no_such_benchmark")
    assert result.returncode == 2 and "unknown benchmark" in result.stderr
    result = run("bench", "../etc")
    assert result.returncode == 2


@pytest.fixture(scope="module")
def star_files(tmp_path_factory):
    """A star with six arms of unequal length and a curled, re-indexed copy: the arm tips are its extremities."""
    from shapes import star

    folder = tmp_path_factory.mktemp("star")
    points, faces = star()
    curled, _ = star(bend=0.1)
    order = np.random.default_rng(2).permutation(len(curled))
    trimesh.Trimesh(points, faces, process=False).export(folder / "source.obj")
    trimesh.Trimesh(curled[order], np.argsort(order)[faces], process=False).export(folder / "target.obj")
    tips = np.argsort(order)  # source vertex -> target vertex
    (folder / "landmarks.txt").write_text("".join(f"{v} {tips[v]}\n" for v in (0, 10, 100)))
    return folder


def test_automatic_landmarks_on_the_command_line(star_files, tmp_path):
    """auto by default: the six arm tips of a star (the report gives their number), off on request, none with
    --landmarks; a bad choice exits 2."""
    from shapes import ARMS

    files = star_files
    reports = {}
    for name, extra in (("default", []), ("off", ["--auto-landmarks", "off"]),
                        ("given", ["--auto-landmarks", "on", "--landmarks", files / "landmarks.txt"])):
        report = tmp_path / f"{name}.json"
        result = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / f"{name}.npy",
                     "--k", 30, "--map", "intrinsic", "--report", report, *extra)
        assert result.returncode == 0, result.stderr
        reports[name] = json.loads(report.read_text())["map"]
    assert reports["default"]["automatic_landmarks"] == len(ARMS)
    assert reports["off"]["automatic_landmarks"] == 0
    assert reports["given"]["automatic_landmarks"] == 0 and reports["given"]["landmarks"] == 3
    bad = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / "x.npy", "--auto-landmarks", "always")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr and not (tmp_path / "x.npy").exists()


def test_both_directions_on_the_command_line(files, tmp_path):
    """Estimated both ways by default (the report says which map was used), one way with off; a bad choice exits 2."""
    reports = {}
    for name, extra in (("default", []), ("on", ["--both-directions", "on"]), ("off", ["--both-directions", "off"])):
        report = tmp_path / f"{name}.json"
        result = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / f"{name}.npy",
                     "--k", 30, "--map", "intrinsic", "--report", report, *extra)
        assert result.returncode == 0, result.stderr
        reports[name] = json.loads(report.read_text())["map"]
    from ib_addon.correspondence.directions import DIRECTION_MARGIN

    direction = reports["on"]["direction"]  # on: always both ways, the inverse kept only when clearly better
    assert set(direction["distortion"]) == {"forward", "reverse"}
    clearly_better = direction["distortion"]["reverse"] < (1 - DIRECTION_MARGIN) * direction["distortion"]["forward"]
    assert direction["chosen"] == ("reverse" if clearly_better else "forward")
    default = reports["default"]["direction"]  # auto: both ways, unless the placement settles the forward map
    if "reverse" in default:
        assert default == {"chosen": "forward", "reverse": "skipped: the placement settles the forward map"}
    else:
        assert set(default["distortion"]) == {"forward", "reverse"}
    assert "direction" not in reports["off"]
    bad = run("match", files / "source.obj", files / "target.obj", "--out", tmp_path / "x.npy", "--both-directions", "twice")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr and not (tmp_path / "x.npy").exists()
