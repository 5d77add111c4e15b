"""The command line when things go wrong after the input was accepted, and across processes.

A write that fails partway (the file-size limit of the process, as a full
disk would) leaves the old output as it was and no temporary file; an
unexpected error is one ``internal error:`` line with exit 1; Ctrl-C is one
``error: interrupted`` line with exit 130 and no output; two processes given
the same input write the same bytes.
"""

import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import trimesh

from cli_runner import ROOT, run
from shapes import bent_reindexed


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A lumpy sphere, a bent and re-indexed copy of it, two groups."""
    folder = tmp_path_factory.mktemp("failures")
    sphere = trimesh.creation.icosphere(subdivisions=3)
    x, y, z = sphere.vertices.T
    vertices = sphere.vertices * (1 + 0.3 * y + 0.2 * z**2 + 0.15 * x)[:, None]
    target_vertices, target_faces, _ = bent_reindexed(vertices, sphere.faces)
    trimesh.Trimesh(vertices, sphere.faces, process=False).export(folder / "source.obj")
    trimesh.Trimesh(target_vertices, target_faces, process=False).export(folder / "target.obj")
    np.savez(folder / "groups.npz", top=(vertices[:, 2] > 0.2).astype(float), side=(vertices[:, 0] > 0.3).astype(float))
    return folder


def leftovers(folder: Path) -> list[str]:
    """Temporary files of an atomic write (``.NAME.*.part``) left in ``folder``."""
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


def limit_file_size(limit: int):
    """For the child process: files may grow to ``limit`` bytes; past that a write fails with EFBIG (no signal)."""

    def apply():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return apply


def test_a_write_that_fails_partway_keeps_the_old_output_and_leaves_no_temporary_file(files, tmp_path):
    out = tmp_path / "out.npz"
    first = run("approximate", files / "source.obj", "--groups", files / "groups.npz", "--out", out, "--k", 20)
    assert first.returncode == 0, first.stderr
    old = out.read_bytes()
    assert len(old) > 4096
    env = {key: value for key, value in os.environ.items() if key != "IB_ADDON_CACHE_DIR"}
    failed = subprocess.run(
        [sys.executable, "-m", "ib_addon", "approximate", str(files / "source.obj"), "--groups", str(files / "groups.npz"),
         "--out", str(out), "--k", "20", "--rho", "0.5"],
        cwd=ROOT, capture_output=True, text=True, timeout=300, env=env, preexec_fn=limit_file_size(4096),
    )
    lines = failed.stderr.strip().splitlines()
    assert failed.returncode == 1 and len(lines) == 1, failed.stderr  # an error of the system, not of the input
    assert lines[0].startswith("internal error: OSError") and "File too large" in lines[0], lines
    assert "Traceback" not in failed.stderr
    assert out.read_bytes() == old  # the old output, whole
    assert leftovers(tmp_path) == []


def test_ctrl_c_is_one_line_with_exit_130_and_writes_nothing(tmp_path):
    mesh = trimesh.creation.icosphere(subdivisions=6)  # 40962 vertices: seconds of eigensolve to interrupt
    trimesh.Trimesh(mesh.vertices, mesh.faces, process=False).export(tmp_path / "big.obj")
    np.savez(tmp_path / "groups.npz", top=(mesh.vertices[:, 2] > 0.2).astype(float))
    out = tmp_path / "out.npz"
    process = subprocess.Popen(
        [sys.executable, "-m", "ib_addon", "approximate", str(tmp_path / "big.obj"), "--groups", str(tmp_path / "groups.npz"),
         "--out", str(out), "--k", "100", "--progress"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        # a shell starts background jobs with SIGINT ignored, and Python keeps an ignored SIGINT ignored
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    seen = b""
    deadline = time.monotonic() + 240
    while b"eigensolve" not in seen and time.monotonic() < deadline:  # the progress bar: main() is computing
        chunk = os.read(process.stderr.fileno(), 64)
        if not chunk:
            break
        seen += chunk
    assert b"eigensolve" in seen, seen
    process.send_signal(signal.SIGINT)
    _, rest = process.communicate(timeout=120)
    text = (seen + rest).decode().replace("\r", "\n")
    lines = [line for line in text.splitlines() if line.strip() and not line.startswith("[")]
    assert process.returncode == 130, text
    assert lines == ["error: interrupted"], repr(text)  # on a line of its own, not after the bar
    assert "Traceback" not in text
    assert not out.exists() and leftovers(tmp_path) == []


def test_two_processes_write_the_same_bytes(files, tmp_path):
    """The paper's rule through an intrinsic map onto the bent, re-indexed copy, in two fresh processes."""
    outputs = []
    for run_number in range(2):
        folder = tmp_path / f"run{run_number}"
        folder.mkdir()
        result = run("transfer", files / "source.obj", files / "target.obj", "--groups", files / "groups.npz",
                     "--out", folder / "out.npz", "--p2p-out", folder / "p2p.npy", "--k", 20, "--map", "intrinsic",
                     "--output-rule", "ib")
        assert result.returncode == 0, result.stderr
        with np.load(folder / "out.npz") as data:
            outputs.append(({name: data[name].tobytes() for name in data.files}, (folder / "p2p.npy").read_bytes()))
    assert set(outputs[0][0]) == {"top", "side"}
    assert outputs[0] == outputs[1]
