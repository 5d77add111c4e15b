"""The malformed-input matrix through the command line: a sane result, or exit 2
with one line and no output file (never a partial .npz)."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

ROOT = Path(__file__).resolve().parents[1]


def run(*args):
    return subprocess.run(
        [sys.executable, "-m", "ib_addon", *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def write_obj(path, vertices, faces):
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def sphere():
    mesh = trimesh.creation.icosphere(subdivisions=2)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def cases(folder):
    v, f = sphere()
    n = len(v)
    bad_v = v.copy()
    bad_v[3] = np.nan
    two = trimesh.util.concatenate([trimesh.creation.icosphere(2), trimesh.creation.icosphere(2).apply_translation([3, 0, 0])])
    return {
        "non-finite coordinates": (write_obj(folder / "nan.obj", bad_v, f), n, "error"),
        "only degenerate faces": (write_obj(folder / "flat.obj", np.zeros((3, 3)), [[0, 1, 2]]), 3, "error"),
        "empty file": ((folder / "empty.obj"), 0, "error"),
        "loose vertices": (write_obj(folder / "loose.obj", np.vstack([v, [[5, 5, 5]]]), f), n + 1, "ok"),
        "several components": (write_obj(folder / "two.obj", two.vertices, two.faces), len(two.vertices), "ok"),
        "tiny scale": (write_obj(folder / "tiny.obj", v * 1e-5, f), n, "ok"),
        "huge scale": (write_obj(folder / "huge.obj", v * 1e5, f), n, "ok"),
    }


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    folder = tmp_path_factory.mktemp("matrix")
    (folder / "empty.obj").write_text("")
    return folder


@pytest.mark.parametrize(
    "case",
    ["non-finite coordinates", "only degenerate faces", "empty file", "loose vertices", "several components", "tiny scale", "huge scale"],
)
def test_mesh_matrix(folder, tmp_path, case):
    mesh, count, expected = cases(folder)[case]
    groups = tmp_path / "g.npz"
    np.savez(groups, g=(np.arange(max(count, 1)) % 2).astype(float)[:count] if count else np.zeros(0))
    out = tmp_path / "out.npz"
    result = run("approximate", mesh, "--groups", groups, "--out", out, "--k", 8)
    if expected == "ok":
        assert result.returncode == 0, result.stderr
        with np.load(out) as data:
            weights = data["g"]
        assert weights.shape == (count,) and np.all(np.isfinite(weights))
        assert weights.min() >= 0 and weights.max() <= 1
    else:
        assert result.returncode == 2, result.stderr
        assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
        assert not out.exists()


@pytest.mark.parametrize(
    "groups, message",
    [
        ({"g": np.ones(7)}, "weights"),
        ({"g": np.full(162, np.inf)}, "non-finite"),
        ({"g": np.ones((162, 2))}, "1-D"),
        ({}, "no arrays"),
    ],
    ids=["wrong length", "non-finite weights", "2-D array", "no groups"],
)
def test_group_matrix(folder, tmp_path, groups, message):
    v, f = sphere()
    mesh = write_obj(tmp_path / "s.obj", v, f)
    path = tmp_path / "g.npz"
    np.savez(path, **groups)
    out = tmp_path / "out.npz"
    result = run("transfer", mesh, mesh, "--groups", path, "--out", out, "--k", 8)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_failed_run_leaves_an_existing_output_untouched(tmp_path):
    v, f = sphere()
    mesh = write_obj(tmp_path / "s.obj", v, f)
    np.savez(tmp_path / "g.npz", g=np.ones(7))
    out = tmp_path / "out.npz"
    out.write_bytes(b"previous result")
    result = run("approximate", mesh, "--groups", tmp_path / "g.npz", "--out", out, "--k", 8)
    assert result.returncode == 2
    assert out.read_bytes() == b"previous result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g.npz", "out.npz", "s.obj"]


def one_clear_line(result):
    lines = result.stderr.strip().splitlines()
    return result.returncode == 2 and len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in result.stderr


def test_outputs_and_options_that_cannot_work_fail_before_any_work(tmp_path):
    v, f = sphere()
    mesh = write_obj(tmp_path / "s.obj", v, f)
    np.savez(tmp_path / "g.npz", g=(v[:, 2] > 0).astype(float))
    (tmp_path / "folder").mkdir()
    (tmp_path / "a_file").write_text("not a folder")
    common = ("approximate", mesh, "--groups", tmp_path / "g.npz", "--k", 8)
    failures = {
        "out is a folder": run(*common, "--out", tmp_path / "folder"),
        "report is a folder": run(*common, "--out", tmp_path / "o.npz", "--report", tmp_path / "folder"),
        "out is a device": run(*common, "--out", "/dev/null"),
        "out and report the same": run(*common, "--out", tmp_path / "o.npz", "--report", tmp_path / "o.npz"),
        "cache folder is a file": run(*common, "--out", tmp_path / "o.npz", "--cache-dir", tmp_path / "a_file"),
        "negative seed": run(*common, "--out", tmp_path / "o.npz", "--seed", -1),
        "groups saved with numpy.save": run("approximate", mesh, "--groups", tmp_path / "one.npy", "--out", tmp_path / "o.npz")
        if np.save(tmp_path / "one.npy", np.zeros(len(v))) is None else None,
    }
    np.save(tmp_path / "bool.npy", np.ones(len(v), dtype=bool))
    failures["boolean point map"] = run(
        "transfer", mesh, mesh, "--groups", tmp_path / "g.npz", "--out", tmp_path / "o.npz", "--k", 8, "--map", "p2p", "--p2p", tmp_path / "bool.npy"
    )
    for name, result in failures.items():
        assert one_clear_line(result), (name, result.returncode, result.stderr)
    assert not (tmp_path / "o.npz").exists()
    assert (tmp_path / "a_file").read_text() == "not a folder" and (tmp_path / "folder").is_dir()


def test_extreme_units_give_the_same_groups(tmp_path):
    # squared lengths of 1e150-sized coordinates overflow; the mesh is rescaled exactly before its areas are taken
    v, f = sphere()
    v = v * (1 + 0.1 * np.random.default_rng(0).random((len(v), 1)))  # no symmetric ties
    np.savez(tmp_path / "g.npz", g=(v[:, 2] > 0.2).astype(float))
    outputs = []
    for scale in (1.0, 1e150, 1e-150):
        mesh = write_obj(tmp_path / f"s{scale:g}.obj", v * scale, f)
        result = run("approximate", mesh, "--groups", tmp_path / "g.npz", "--out", tmp_path / f"o{scale:g}.npz", "--k", 8)
        assert result.returncode == 0 and result.stderr == "", result.stderr
        outputs.append(np.load(tmp_path / f"o{scale:g}.npz")["g"])
    assert np.allclose(outputs[1], outputs[0], atol=1e-5) and np.allclose(outputs[2], outputs[0], atol=1e-5)


def test_a_collapsed_map_warns_on_stderr(tmp_path):
    v, f = sphere()
    mesh = write_obj(tmp_path / "s.obj", v, f)
    np.savez(tmp_path / "g.npz", g=(v[:, 2] > 0).astype(float))
    np.save(tmp_path / "constant.npy", np.zeros(len(v), dtype=np.int64))
    result = run("transfer", mesh, mesh, "--groups", tmp_path / "g.npz", "--out", tmp_path / "o.npz", "--k", 8,
                 "--map", "p2p", "--p2p", tmp_path / "constant.npy")
    assert result.returncode == 0 and (tmp_path / "o.npz").exists()
    assert result.stderr.startswith("warning: the p2p map reaches only"), result.stderr
