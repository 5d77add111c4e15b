"""The extension package: manifest, Blender's validator, the zip, installation, reload."""

import subprocess
import sys
import tomllib
import zipfile

import pytest

from blender_harness import REPO, build_extension, bundled_version, check_passed, installed_extension, run_scenario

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


PAIRS = [(line, platform) for line in build_extension.PYTHON_LINES for platform in line.platforms]


@pytest.mark.parametrize(("line", "platform"), PAIRS, ids=[f"python{line.python}-{platform}" for line, platform in PAIRS])
def test_every_python_line_and_platform_gets_one_wheel_of_each_dependency(line, platform):
    names = [w.rsplit("/", 1)[-1] for w in MANIFEST["wheels"]]
    chosen = [
        n for n in names
        if platform in build_extension.platforms_of_wheel(n, MANIFEST["platforms"]) and build_extension.wheel_serves_line(n, line)
    ]
    assert sorted(n.split("-")[0] for n in chosen) == ["scipy", "threadpoolctl", "trimesh"]
    scipy_wheel = next(n for n in chosen if n.startswith("scipy-"))
    assert f"-{line.wheel_tag}-{line.wheel_tag}-" in scipy_wheel


def test_python_lines_cover_blender_42_onwards_without_gaps_or_overlaps():
    lines = build_extension.PYTHON_LINES
    assert lines[0].blender_min == MANIFEST["blender_version_min"] == "4.2.0"
    assert [line.python for line in lines] == ["3.11", "3.13"]
    for earlier, later in zip(lines, lines[1:]):
        assert earlier.blender_max == later.blender_min  # max is exclusive in Blender's manifest
    assert lines[0].blender_max == "5.1.0" and lines[-1].blender_max is None
    assert set(lines[0].platforms) == set(MANIFEST["platforms"])
    assert set(lines[1].platforms) == set(MANIFEST["platforms"]) - {"macos-x64"}  # Blender 4.5 LTS: the last for Intel Macs
    assert "blender_version_max" not in MANIFEST
    assert len({line.label for line in lines}) == len(lines)


def without_wheels(tmp_path, dropped: str, extra: str = ""):
    """A copy of the checkout's manifest (and a package around it) with the wheels matching ``dropped`` left out."""
    text = (REPO / "blender_manifest.toml").read_text()
    kept = [line for line in text.splitlines(keepends=True) if dropped not in line]
    if extra:
        at = next(i for i, line in enumerate(kept) if line.startswith("wheels = ["))
        kept.insert(at + 1, f'  "./wheels/{extra}",\n')
    (tmp_path / "blender_manifest.toml").write_text("".join(kept))
    (tmp_path / "__init__.py").write_text("")
    return tmp_path


def test_the_build_stops_naming_a_missing_wheel(tmp_path):
    root = without_wheels(tmp_path, "scipy-1.18.1-cp313-cp313-macosx_12_0_arm64.whl")
    with pytest.raises(SystemExit) as stopped:
        build_extension.build(tmp_path / "dist", ["linux-x64"], root=root, pythons=["3.11"])
    message = str(stopped.value)
    assert "no wheel of scipy for Python 3.13 on macos-arm64" in message
    assert "linux-x64" not in message and "3.11" not in message
    assert not (tmp_path / "dist").exists() or not any((tmp_path / "dist").iterdir())


@pytest.mark.parametrize("wheel", ["scipy-1.15.3-cp312-cp312-win_amd64.whl", "scipy-1.18.1-cp313-cp313-macosx_10_15_x86_64.whl"])
def test_the_build_stops_on_a_wheel_for_no_supported_python_and_platform(tmp_path, wheel):
    root = without_wheels(tmp_path, "no such wheel", extra=wheel)
    with pytest.raises(SystemExit, match=f"{wheel} serves no supported \\(Python, platform\\) pair"):
        build_extension.build(tmp_path / "dist", ["linux-x64"], root=root)


def test_the_build_refuses_a_platform_blender_is_not_released_for(tmp_path):
    with pytest.raises(SystemExit, match="Blender 5.1 and later is not released for macos-x64"):
        build_extension.build(tmp_path / "dist", ["macos-x64"], pythons=["3.13"])


def test_the_build_refuses_an_unsupported_python():
    with pytest.raises(SystemExit, match="no Blender line runs Python 3.12; the supported Pythons are 3.11, 3.13"):
        build_extension.python_line("3.12")


def test_zip_validates_and_holds_only_the_package(installed):
    assert validate(installed.zip_path).returncode == 0
    names = zipfile.ZipFile(installed.zip_path).namelist()
    for required in ("blender_manifest.toml", "__init__.py", "operators/transfer.py", "panels/sidebar.py", "ib_addon/transfer.py"):
        assert required in names
    wheels = [n for n in names if n.startswith("wheels/")]
    assert len(wheels) == 3 and any("manylinux" in w for w in wheels)
    assert any("trimesh" in w for w in wheels) and any("threadpoolctl" in w for w in wheels)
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
    wheels = {f"{name}-{bundled_version(name)}.dist-info" for name in ("scipy", "threadpoolctl", "trimesh")}
    assert wheels <= set(install["site_packages"]), install["site_packages"]
    assert "__init__.py" in install["files"] and not any(f.startswith("tests/") for f in install["files"])


@pytest.mark.parametrize("check", ["disable_enable_and_reload_register_cleanly", "a_transfer_runs_after_the_reload"])
def test_reload(installed, check):
    check_passed(scenario_result(installed, "reload"), check)


@pytest.mark.parametrize("check", [
    "sidebar_draws_only_known_properties_and_operators", "the_spread_list_adds_removes_and_resets",
    "the_group_list_loads_the_sources_groups_keeping_choices",
])
def test_sidebar(installed, check):
    check_passed(scenario_result(installed, "panels"), check)


RESULTS: dict = {}


def scenario_result(installed, name: str) -> dict:
    """The result of a scenario, run once for this module's tests."""
    if name not in RESULTS:
        RESULTS[name] = run_scenario(installed.resources, name)
    return RESULTS[name]
