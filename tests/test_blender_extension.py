"""The extension package: manifest, Blender's validator, the zip, installation, reload."""

import subprocess
import sys
import tomllib
import zipfile

import pytest

from blender_harness import REPO, build_extension, installed_extension, run_scenario

MANIFEST = tomllib.loads((REPO / "blender_manifest.toml").read_text())


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    return installed_extension(tmp_path_factory.getbasetemp())


def validate(path) -> subprocess.CompletedProcess:
    script = build_extension.blender_ext_script()
    tags = build_extension.valid_tags_file(script)
    return subprocess.run(
        [sys.executable, str(script), "validate", "--valid-tags", str(tags), str(path)],
        capture_output=True,
        text=True,
    )


def test_source_manifest_passes_blenders_validator():
    result = validate(REPO)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "Success" in result.stdout


def test_manifest_declares_what_blender_and_artists_need():
    assert MANIFEST["schema_version"] == "1.0.0"
    assert MANIFEST["type"] == "add-on"
    assert MANIFEST["blender_version_min"] == "4.2.0"
    assert MANIFEST["license"] == ["SPDX:GPL-3.0-or-later"]
    assert "network" not in MANIFEST.get("permissions", {})
    assert set(MANIFEST["platforms"]) == {"windows-x64", "macos-arm64", "macos-x64", "linux-x64"}
    excluded = MANIFEST["build"]["paths_exclude_pattern"]
    for path in ("/tests/", "/tools/", "/docs/", "/data/", "/ib_addon/bench/", "/wheels/"):
        assert path in excluded


@pytest.mark.parametrize("platform", ["windows-x64", "macos-arm64", "macos-x64", "linux-x64"])
def test_every_platform_gets_one_scipy_and_trimesh_for_python_311(platform):
    names = [w.rsplit("/", 1)[-1] for w in MANIFEST["wheels"]]
    chosen = [n for n in names if platform in build_extension.platforms_of_wheel(n, MANIFEST["platforms"])]
    assert sorted(n.split("-")[0] for n in chosen) == ["scipy", "trimesh"]
    scipy_wheel = next(n for n in chosen if n.startswith("scipy-"))
    assert "-cp311-cp311-" in scipy_wheel


def test_zip_validates_and_holds_only_the_package(installed):
    assert validate(installed.zip_path).returncode == 0
    names = zipfile.ZipFile(installed.zip_path).namelist()
    for required in ("blender_manifest.toml", "__init__.py", "operators/transfer.py", "panels/sidebar.py", "ib_addon/transfer.py"):
        assert required in names
    wheels = [n for n in names if n.startswith("wheels/")]
    assert len(wheels) == 2 and any("manylinux" in w for w in wheels) and any("trimesh" in w for w in wheels)
    for prefix in ("tests/", "tools/", "docs/", "data/", "ib_addon/bench/", "dist/"):
        assert not any(n.startswith(prefix) for n in names), prefix
    for name in ("Makefile", "pyproject.toml"):
        assert name not in names
    assert not any("__pycache__" in n or n.endswith(".pyc") for n in names)


def test_zip_installs_and_enables_with_its_wheels(installed):
    install = installed.install
    assert install["result"] == ["FINISHED"]
    assert install["enabled"]
    assert all(install["operators"])
    assert {"scipy-1.15.3.dist-info", "trimesh-5.2.4.dist-info"} <= set(install["site_packages"])
    assert "__init__.py" in install["files"] and not any(f.startswith("tests/") for f in install["files"])


def test_disable_enable_and_reload_register_cleanly(installed):
    out = run_scenario(installed.resources, "reload")
    on = {"scene_property": True, "operators": [True, True], "panel": True, "load_handlers": 1}
    off = {"scene_property": False, "operators": [False, False], "panel": False, "load_handlers": 0}
    assert out["enabled"] == on
    assert out["disabled"] == off
    assert out["enabled_again"] == on
    assert out["reloaded"] == on
    assert out["new_classes"]
    assert out["transfer_after_reload"]["result"] == ["FINISHED"]


def test_sidebar_draws_only_known_properties_and_operators(installed):
    out = run_scenario(installed.resources, "panels")
    assert out["panels"] == [True, True, True, True]
    assert out["unknown"] == []
    for name in ("object.ib_transfer_groups", "object.ib_approximate_groups", "object.ib_compute_basis",
                 "object.ib_clear_cache", "taus", "gamma", "k_source", "k_target", "map_mode", "weight_mode",
                 "group_filter", "group_list", "output_suffix", "replace_existing", "use_color_attribute", "mesh_source",
                 "object.ib_mark_landmark", "object.ib_mark_landmark.landmark_name", "landmark_name"):
        assert name in out["drawn"], name
    lists = out["lists"]
    assert lists["add_to_empty"] == [0.001, 0.005, 0.01]
    assert lists["add"] == [0.001, 0.005, 0.01, 0.02]
    assert lists["remove_first"] == [0.005, 0.01, 0.02]
    assert lists["reset"] == [0.001, 0.005, 0.01]
    names = [name for name, _ in lists["group_list"]]
    assert names == ["top", "bottom", "side", "band", "landmark_north", "landmark_south"]
    assert dict(lists["group_list"])["top"] is False and dict(lists["group_list"])["bottom"] is True
