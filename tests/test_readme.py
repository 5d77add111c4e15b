"""The README's Python examples run as written: the core one in this process, the Blender one in a fresh
process with the installed extension, on a scene with the objects it names."""

import contextlib
import io
import re
from pathlib import Path


README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks() -> tuple[list[str], list[str]]:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    core = [block for block in blocks if "import bpy" not in block]
    blender = [block for block in blocks if "import bpy" in block]
    assert core and blender, "the README shows the core API and a Blender script"
    return core, blender


def test_the_core_example_prints_a_good_approximation_and_the_transfers_shape():
    core, _ = python_blocks()
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        for block in core:
            exec(compile(block, str(README), "exec"), {})
    out = printed.getvalue()
    error = re.search(r"approximation error \(eq\. 14\): \[?([\d.e-]+)", out)
    assert error and 0.0 < float(error.group(1)) < 0.2, out  # a cap on a sphere at k = 30
    assert re.search(r"\['cap'\] \(2562, 1\) \{'spectrum': ", out), out


def test_the_blender_example_transfers_the_groups(tmp_path_factory):
    from blender_harness import check_passed, installed_extension, run_scenario

    _, blender = python_blocks()
    script = tmp_path_factory.mktemp("readme") / "example.py"
    script.write_text(blender[0])
    installed = installed_extension(tmp_path_factory.getbasetemp())
    out = run_scenario(installed.resources, "readme", str(script))
    check_passed(out, "the_blender_example_transfers_the_groups")
