"""The transfer report's seconds per stage add up to the command's time, the map's estimate included."""

import json

import numpy as np
import trimesh
from cli_runner import run

from ib_addon.stage_seconds import StageSeconds


def test_stage_seconds_add_up_to_the_total():
    import time

    clock = StageSeconds()
    with clock.stage("a"):
        time.sleep(0.05)
    begin = time.perf_counter()
    time.sleep(0.05)  # an inner job timing its own stage "b"
    inner = {"b": time.perf_counter() - begin}
    time.sleep(0.02)  # time no stage covers
    merged = clock.merged(inner)
    parts = sum(value for name, value in merged.items() if name != "total")
    assert abs(parts - merged["total"]) < 1e-3
    assert merged["a"] >= 0.05 and merged["b"] >= 0.05 and merged["other"] >= 0.015


def test_transfer_report_counts_the_map_and_spectra(tmp_path):
    sphere = trimesh.creation.icosphere(subdivisions=3)
    bent = sphere.vertices * [1.0, 1.0, 1.6]
    order = np.random.default_rng(1).permutation(len(bent))
    sphere.export(tmp_path / "source.ply")
    trimesh.Trimesh(bent[order], np.argsort(order)[sphere.faces], process=False).export(tmp_path / "target.obj")
    z = sphere.vertices[:, 2]
    np.savez(tmp_path / "groups.npz", top=(z > 0.4).astype(float), bottom=(z < -0.4).astype(float))
    report = tmp_path / "report.json"
    result = run("transfer", tmp_path / "source.ply", tmp_path / "target.obj", "--groups", tmp_path / "groups.npz",
                 "--out", tmp_path / "out.npz", "--report", report, "--k", 30, "--map", "intrinsic")
    assert result.returncode == 0, result.stderr
    seconds = json.loads(report.read_text())["seconds"]
    assert seconds["map"] > 0.05 and seconds["spectrum"] > 0.01  # measured where the command runs them
    stages = sum(value for name, value in seconds.items() if name != "total")
    assert abs(stages - seconds["total"]) < 0.01
    assert {"load", "write", "basis", "transfer"} <= set(seconds)


def test_the_total_counts_from_the_process_start(tmp_path):
    """The report's total is the command's time as its caller measures it, the interpreter's start included."""
    import subprocess
    import sys
    import time

    sphere = trimesh.creation.icosphere(subdivisions=2)
    sphere.export(tmp_path / "mesh.obj")
    np.savez(tmp_path / "groups.npz", top=(sphere.vertices[:, 2] > 0).astype(float))
    report = tmp_path / "report.json"
    begin = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "ib_addon", "transfer", tmp_path / "mesh.obj", tmp_path / "mesh.obj",
                           "--groups", tmp_path / "groups.npz", "--out", tmp_path / "out.npz", "--report", report,
                           "--k", "20"], capture_output=True, text=True)
    wall = time.perf_counter() - begin
    assert done.returncode == 0, done.stderr
    seconds = json.loads(report.read_text())["seconds"]
    assert seconds["start"] > 0.05  # the interpreter and the imports before the clock
    assert 0.8 * wall - 0.1 < seconds["total"] <= wall + 0.02
    assert abs(sum(v for k, v in seconds.items() if k != "total") - seconds["total"]) < 0.01
