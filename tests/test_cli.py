"""The command-line contract: outputs, report, and error paths (exit 2, one line, no output)."""

import json

import numpy as np
import pytest
import trimesh
from cli_runner import run


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("cli")
    sphere = trimesh.creation.icosphere(subdivisions=3)
    mesh = folder / "sphere.ply"
    sphere.export(mesh)
    # the same sphere with its vertices in another order, as an OBJ
    rng = np.random.default_rng(0)
    order = rng.permutation(len(sphere.vertices))
    shuffled = trimesh.Trimesh(sphere.vertices[order], np.argsort(order)[sphere.faces], process=False)
    other = folder / "shuffled.obj"
    shuffled.export(other)
    np.save(folder / "p2p.npy", order)
    z = sphere.vertices[:, 2]
    np.savez(folder / "groups.npz", top=(z > 0.4).astype(float), band=((z > -0.2) & (z < 0.2)).astype(float))
    np.savez(folder / "short.npz", top=np.ones(5))
    np.savez(folder / "nan.npz", top=np.full(len(z), np.nan))
    (folder / "broken.obj").write_text("this is not a mesh\n")
    return folder


def test_approximate_writes_groups_and_report(files, tmp_path):
    out, report = tmp_path / "out.npz", tmp_path / "r.json"
    result = run("approximate", files / "sphere.ply", "--groups", files / "groups.npz", "--out", out,
                 "--report", report, "--k", 30)
    assert result.returncode == 0, result.stderr
    with np.load(out) as data:
        assert sorted(data.files) == ["band", "top"]
        assert data["top"].shape == (642,)
        assert 0.0 <= data["top"].min() and data["top"].max() <= 1.0
    info = json.loads(report.read_text())
    assert info["parameters"]["k"] == 30 and info["basis_size"] > 0
    assert set(info["groups"]) == {"top", "band"}
    assert all(g["approximation_error"] < 0.5 for g in info["groups"].values())
    assert set(info["seconds"]) >= {"spectrum", "basis", "coefficients"}
    assert info["parameters"]["max_samples"] == 2000


def test_max_samples_limits_the_centres(files, tmp_path):
    report = tmp_path / "r.json"
    result = run("approximate", files / "sphere.ply", "--groups", files / "groups.npz", "--out", tmp_path / "o.npz",
                 "--report", report, "--k", 30, "--sample-ratio", "0.2", "--max-samples", 9)
    assert result.returncode == 0, result.stderr
    info = json.loads(report.read_text())
    assert info["samples"] == 9 and info["basis_size"] == 27


def test_transfer_through_a_point_map_follows_the_vertex_order(files, tmp_path):
    same, moved = tmp_path / "same.npz", tmp_path / "moved.npz"
    assert run("transfer", files / "sphere.ply", files / "sphere.ply", "--groups", files / "groups.npz",
               "--out", same, "--k", 30).returncode == 0
    result = run("transfer", files / "sphere.ply", files / "shuffled.obj", "--groups", files / "groups.npz",
                 "--out", moved, "--k", 30, "--map", "p2p", "--p2p", files / "p2p.npy", "--report", tmp_path / "r.json")
    assert result.returncode == 0, result.stderr
    order = np.load(files / "p2p.npy")
    with np.load(same) as a, np.load(moved) as b:
        assert np.allclose(b["top"], a["top"][order], atol=1e-5)
    assert json.loads((tmp_path / "r.json").read_text())["map"]["mode"] == "p2p"


def test_output_rules_on_the_command_line(files, tmp_path):
    """The default hybrid pulls the groups back through a right map; --output-rule ib is the paper's eq. 13."""
    order = np.load(files / "p2p.npy")
    outputs = {}
    for rule in ("default", "ib", "pointmap"):
        out, report = tmp_path / f"{rule}.npz", tmp_path / f"{rule}.json"
        extra = [] if rule == "default" else ["--output-rule", rule]
        result = run("transfer", files / "sphere.ply", files / "shuffled.obj", "--groups", files / "groups.npz",
                     "--out", out, "--k", 30, "--map", "p2p", "--p2p", files / "p2p.npy", "--report", report, *extra)
        assert result.returncode == 0, result.stderr
        assert json.loads(report.read_text())["output_rule"] == ("hybrid" if rule == "default" else rule)
        with np.load(out) as data:
            outputs[rule] = data["top"]
    with np.load(files / "groups.npz") as groups:
        top = groups["top"][order]
    assert np.array_equal(outputs["default"], top) and np.array_equal(outputs["pointmap"], top)
    assert 0.01 < np.abs(outputs["ib"] - top).max()
    bad = run("transfer", files / "sphere.ply", files / "sphere.ply", "--groups", files / "groups.npz",
              "--out", tmp_path / "x.npz", "--output-rule", "nearest")
    assert bad.returncode == 2 and "invalid choice" in bad.stderr and not (tmp_path / "x.npz").exists()


def test_a_pull_back_through_the_identity_solves_the_source_alone(files, tmp_path):
    """Same topology: the default rule copies the groups and only the source's spectrum is solved (one cache
    file); the paper's rule solves the target's as well."""
    moved = tmp_path / "moved.ply"
    mesh = trimesh.load(files / "sphere.ply", process=False)
    trimesh.Trimesh(mesh.vertices * [1.0, 1.0, 1.6], mesh.faces, process=False).export(moved)
    for extra, files_expected in (([], 1), (["--output-rule", "ib"], 2)):
        cache = tmp_path / f"cache{len(extra)}"
        out = tmp_path / f"out{len(extra)}.npz"
        result = run("transfer", files / "sphere.ply", moved, "--groups", files / "groups.npz", "--out", out,
                     "--k", 30, "--cache-dir", cache, *extra)
        assert result.returncode == 0, result.stderr
        assert len(list(cache.glob("spectrum-*.npz"))) == files_expected, extra
    with np.load(files / "groups.npz") as groups, np.load(tmp_path / "out0.npz") as copied:
        assert np.array_equal(copied["top"], np.clip(groups["top"], 0, 1))


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--gamma", "1.5"], "gamma"),
        (["--sample-ratio", "0"], "sample ratio"),
        (["--max-samples", "-3"], "max samples"),
        (["--k", "1"], "k must"),
        (["--k", "5000"], "smaller than"),
        (["--taus", "0.01", "-2"], "tau"),
        (["--coefficients", "nope"], "invalid choice"),
    ],
)
def test_bad_parameters_exit_2_with_one_line(files, tmp_path, extra, message):
    out = tmp_path / "out.npz"
    result = run("approximate", files / "sphere.ply", "--groups", files / "groups.npz", "--out", out, *extra)
    assert result.returncode == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    "mesh, groups, message",
    [
        ("missing.ply", "groups.npz", "not found"),
        ("broken.obj", "groups.npz", "mesh"),
        ("sphere.ply", "short.npz", "weights"),
        ("sphere.ply", "nan.npz", "non-finite"),
        ("sphere.ply", "missing.npz", "not found"),
    ],
)
def test_bad_files_exit_2_without_output(files, tmp_path, mesh, groups, message):
    out = tmp_path / "out.npz"
    result = run("approximate", files / mesh, "--groups", files / groups, "--out", out, "--k", 20)
    assert result.returncode == 2, result.stderr
    assert message in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists() and not list(tmp_path.iterdir())


def test_wrong_point_map_length_exits_2(files, tmp_path):
    np.save(tmp_path / "bad.npy", np.arange(10))
    out = tmp_path / "out.npz"
    result = run("transfer", files / "sphere.ply", files / "shuffled.obj", "--groups", files / "groups.npz",
                 "--out", out, "--map", "p2p", "--p2p", tmp_path / "bad.npy", "--k", 20)
    assert result.returncode == 2 and "point map" in result.stderr
    assert not out.exists()


def test_identity_between_different_vertex_counts_exits_2(files, tmp_path):
    small = trimesh.creation.icosphere(subdivisions=2)
    small.export(tmp_path / "small.ply")
    result = run("transfer", files / "sphere.ply", tmp_path / "small.ply", "--groups", files / "groups.npz",
                 "--out", tmp_path / "out.npz", "--map", "identity", "--k", 20)
    assert result.returncode == 2 and "same vertex count" in result.stderr


def test_a_missing_dependency_is_named_not_a_traceback(files, tmp_path):
    """Run where trimesh cannot be imported (as from a Python the project was not installed in)."""
    import subprocess
    import sys

    from cli_runner import ROOT

    out = tmp_path / "out.npz"
    code = (
        "import sys; sys.modules['trimesh'] = None; from ib_addon.cli import main; "
        f"sys.exit(main(['approximate', {str(files / 'sphere.ply')!r}, '--groups', {str(files / 'groups.npz')!r}, "
        f"'--out', {str(out)!r}, '--k', '20']))"
    )
    result = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert result.returncode == 2, result.stderr
    assert "the Python module 'trimesh' is missing" in result.stderr and "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not out.exists()


def test_the_benchmarks_run_from_the_repository_and_are_named_as_there(tmp_path):
    """``python -m ib_addon bench`` and ``python -m bench`` reach the repository's bench/ folder; elsewhere the
    command says where the benchmarks are."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    for command in (["-m", "ib_addon", "bench", "nothing_here"], ["-m", "bench", "nothing_here"]):
        done = subprocess.run([sys.executable, *command], cwd=root, capture_output=True, text=True, timeout=120)
        assert done.returncode == 2 and "unknown benchmark 'nothing_here'" in done.stderr
    # the package alone, without the checkout around it: the command says where the benchmarks are
    import shutil

    shutil.copytree(root / "ib_addon", tmp_path / "alone" / "ib_addon", ignore=shutil.ignore_patterns("__pycache__"))
    outside = subprocess.run([sys.executable, "-m", "ib_addon", "bench", "speed"], cwd=tmp_path / "alone",
                             capture_output=True, text=True, timeout=120)
    assert outside.returncode == 2
    assert "the benchmarks live in the repository's bench/ folder" in outside.stderr


@pytest.mark.parametrize("command", ["transfer", "match"])
def test_a_negative_polish_size_is_refused_with_one_line(files, tmp_path, command):
    out = tmp_path / ("out.npz" if command == "transfer" else "p2p.npy")
    extra = ["--groups", files / "groups.npz"] if command == "transfer" else []
    result = run(command, files / "sphere.ply", files / "sphere.ply", *extra, "--out", out, "--map", "intrinsic",
                 "--polish-size", "-4")
    assert result.returncode == 2 and "polish size" in result.stderr, result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not out.exists()
    assert "Traceback" not in result.stderr


def test_the_extrinsic_refinement_is_asked_for_on_the_command_line_and_reported(files, tmp_path):
    """``--extrinsic-refinement on`` reaches the intrinsic map (the report's ``map.extrinsic``); by default
    (``auto``) its figures are there too, with ``off`` they are not; an unknown choice is refused in one line."""
    out, report = tmp_path / "out.npz", tmp_path / "r.json"
    common = ("transfer", files / "sphere.ply", files / "shuffled.obj", "--groups", files / "groups.npz", "--out", out,
              "--map", "intrinsic", "--report", report)
    result = run(*common, "--extrinsic-refinement", "on")
    assert result.returncode == 0, result.stderr
    figures = json.loads(report.read_text())["map"]["extrinsic"]
    assert figures["refined"] is True and figures["rounds"] == 4 and figures["defect"] >= 0
    result = run(*common)
    assert result.returncode == 0, result.stderr
    assert "defect" in json.loads(report.read_text())["map"]["extrinsic"]
    result = run(*common, "--extrinsic-refinement", "off")
    assert result.returncode == 0, result.stderr
    assert "extrinsic" not in json.loads(report.read_text())["map"]
    refused = run(*common, "--extrinsic-refinement", "sometimes")
    assert refused.returncode == 2 and "extrinsic-refinement" in refused.stderr and "Traceback" not in refused.stderr
