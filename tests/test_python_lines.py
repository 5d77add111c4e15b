"""The other Python line's Blender and numpy, from this suite: its interpreter runs a part of the suite.

Blender 4.2 LTS to 5.0 run Python 3.11 with numpy 1.26, Blender 5.1 and
later Python 3.13 with numpy 2.x. The suite runs on one of them (``.venv``,
bpy 5.0.1); this test runs, under each other line's environment
(``.venv313``: bpy 5.2.3, numpy 2.x, scipy 1.18), the Blender checks of that
line's zip (build, install into an isolated user folder, Transfer on a posed
pair, the panel and the rigging scenarios) and a fast part of the core
library's tests. ``make test`` sets the
environments up and passes their interpreters as ``IB_PYTHON<tag>``
(``IB_PYTHON313``). Without one the test is skipped with the reason, and
fails under CI.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from blender_harness import REPO, build_extension, this_python

OTHER_LINES = [line for line in build_extension.PYTHON_LINES if line.python != this_python()]

#: Run under each other line: its Blender checks (whose Transfer reaches the
#: spectrum solver, the intrinsic map and the basis on 13K vertices), the
#: artist's panel (presets, redo, menus, Weight Paint, the trust preview,
#: batches, mix and mask, locked groups) and the rigging of garments from an
#: armature-deformed body, then the core tests of the numerical layers that
#: take seconds.
LINE_TESTS = [
    "tests/test_blender_python_line.py",
    "tests/test_blender_panel.py",
    "tests/test_blender_rigging.py",
    "tests/test_laplacian.py",
    "tests/test_sampling.py",
    "tests/test_basis.py",
    "tests/test_coding.py",
    "tests/test_mesh.py",
    "tests/test_io.py",
    "tests/test_weights.py",
    "tests/test_colors.py",
    "tests/test_cache.py",
    "tests/test_readme.py",
]


def line_interpreter(line: build_extension.PythonLine) -> Path:
    """``$IB_PYTHON<tag>``, else the checkout's ``.venv<tag>`` (``.venv`` for 3.11, where the suite starts)."""
    tag = line.wheel_tag[2:]
    default = REPO / (".venv" if line.python == "3.11" else f".venv{tag}") / "bin" / "python"
    return Path(os.environ.get(f"IB_PYTHON{tag}") or default)


def summary_line(output: str) -> str:
    lines = [line for line in output.strip().splitlines() if line.strip()]
    return lines[-1] if lines else ""


@pytest.mark.parametrize("line", OTHER_LINES, ids=[f"python{line.python}" for line in OTHER_LINES])
def test_the_other_python_lines_blender_and_core_pass(line, tmp_path):
    python = line_interpreter(line)
    if not python.is_file():
        message = (
            f"the Python {line.python} line (Blender {line.releases}) is NOT tested: "
            f"no environment at {python}; `make setup313` makes one from a Python {line.python} "
            f"(`pyenv install {line.python}`, `uv python install {line.python}`, or PYTHON313=/path)"
        )
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    version = subprocess.run([str(python), "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
                             capture_output=True, text=True, check=True).stdout.strip()
    assert version == line.python, f"{python} runs Python {version}, not {line.python}"
    completed = subprocess.run(
        [str(python), "-m", "pytest", "-q", "-p", "no:cacheprovider", "--basetemp", str(tmp_path / "run"), *LINE_TESTS],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=3600,
    )
    summary = summary_line(completed.stdout)
    assert completed.returncode == 0, completed.stdout[-6000:] + completed.stderr[-3000:]
    assert " passed" in summary and "skipped" not in summary and "failed" not in summary, summary
