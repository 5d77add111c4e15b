"""The zip of the running Python's line, built, installed and used by the Blender of that line.

The suite runs this module under ``bpy`` 5.0.1 (Python 3.11, the zip for
Blender 4.2 to 5.0) and, through ``test_python_lines.py``, under ``bpy``
5.2.3 (Python 3.13, the zip for Blender 5.1 and later).
"""

import tomllib
import zipfile

import pytest

from blender_harness import PYTHON_LINE_RUNNER, build_extension, bundled_version, installed_extension, run_scenario, this_python

LINE = build_extension.python_line(this_python())
MANIFEST = tomllib.loads((build_extension.ROOT / "blender_manifest.toml").read_text())


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    return installed_extension(tmp_path_factory.getbasetemp())


@pytest.fixture(scope="module")
def environment(installed):
    return run_scenario(installed.resources, "environment", runner=PYTHON_LINE_RUNNER)


def in_range(version: tuple[int, ...], low: str, high: str | None) -> bool:
    as_tuple = lambda text: tuple(int(part) for part in text.split("."))  # noqa: E731
    return as_tuple(low) <= version and (high is None or version < as_tuple(high))


def test_the_zip_is_this_lines_and_declares_its_blender_range(installed, environment):
    assert installed.zip_path.name == build_extension.zip_name(MANIFEST, LINE, "linux-x64")
    archive = zipfile.ZipFile(installed.zip_path)
    packed = tomllib.loads(archive.read("blender_manifest.toml").decode())
    assert packed["blender_version_min"] == LINE.blender_min
    assert packed.get("blender_version_max") == LINE.blender_max
    wheels = [n for n in archive.namelist() if n.endswith(".whl")]
    compiled = [w for w in wheels if "-none-any" not in w]
    assert compiled and all(f"-{LINE.wheel_tag}-" in w for w in compiled), wheels
    assert in_range(tuple(environment["blender"]), LINE.blender_min, LINE.blender_max), environment["blender"]
    assert environment["python"] == [int(p) for p in LINE.python.split(".")]


def test_the_extension_runs_on_its_own_wheels_and_blenders_numpy(installed, environment):
    assert environment["enabled"]
    site = environment["site_packages"]
    assert site and site.startswith(str(installed.resources.resolve()))
    for distribution in ("scipy", "trimesh", "threadpoolctl"):
        version, path = environment[distribution]
        assert version == bundled_version(distribution), distribution
        assert path.startswith(site), (distribution, path)
    assert f"scipy-{bundled_version('scipy')}.dist-info" in environment["installed_wheels"]
    numpy_major = int(environment["numpy"][0].split(".")[0])
    assert numpy_major == (1 if LINE.python == "3.11" else 2), environment["numpy"]


def test_transfer_reaches_a_posed_human_through_the_estimated_map(installed):
    out = run_scenario(installed.resources, "posed_transfer", runner=PYTHON_LINE_RUNNER)
    assert out["result"] == ["FINISHED"], out
    assert out["map_mode"] == "intrinsic"
    assert out["landmarks"] >= 3
    assert out["accuracy"] > 0.95, out  # k = 30 on 13380 vertices, 19 parts
    assert out["covered"] > 0.99
