"""Build the installable extension zips, one per Python line and platform, with the wheels bundled.

    python tools/build_extension.py [--output-dir dist] [--platform linux-x64 ...] [--python 3.13 ...]

Blender's Python changes between releases (3.11 in 4.2 LTS to 5.0, 3.13 from
5.1), and compiled wheels serve one Python each, so every Python line
(``PYTHON_LINES``) gets its own zips, holding only its own wheels and
declaring its own Blender range (``blender_version_min``/``max``). The build
stops before packing anything when the manifest lacks a wheel for a
supported (Python, platform) pair.

The wheels named in ``blender_manifest.toml`` are taken from a cache folder
(``$IB_WHEEL_CACHE``, default ``~/.cache/ib-addon-wheels``) and downloaded
into it with ``pip download`` when missing. The package is assembled in a
temporary staging folder, so the checkout is left as it is; Blender's own
``extension build --split-platforms`` (from the ``bpy`` module, or from
``--blender PATH``) writes ``{id}-{version}-{line label}-{platform}.zip``.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MANIFEST = "blender_manifest.toml"
#: Never copied to the staging folder (the manifest's [build] section filters the rest).
STAGING_IGNORE = (".git", ".venv*", "data", "dist", "build", "out", "wheels", "__pycache__", "*.zip", ".pytest_cache", ".hypothesis")


@dataclass(frozen=True)
class PythonLine:
    """The Blender releases that run one Python (``blender_max`` excluded; None: no known end),
    and the platforms Blender is released for in that range."""

    python: str
    blender_min: str
    blender_max: str | None
    label: str
    platforms: tuple[str, ...]

    @property
    def releases(self) -> str:
        """The Blender releases in words, e.g. ``5.1 and later``."""
        return self.label.removeprefix("blender_").replace("_", " ")

    @property
    def wheel_tag(self) -> str:
        """The CPython wheel tag of this Python, e.g. ``cp311``."""
        return "cp" + self.python.replace(".", "")


ALL_PLATFORMS = ("windows-x64", "macos-arm64", "macos-x64", "linux-x64")

#: Blender 4.2 LTS, 4.5 LTS and 5.0 ship Python 3.11 with numpy 1.26; 5.1 and
#: 5.2 LTS ship Python 3.13 with numpy 2.x. A Blender with another Python
#: refuses both lines' wheels, so the 3.13 line has no known end yet
#: (`make blender-releases` lists the releases the tests do not cover).
#: Blender 4.5 LTS is the last release for Intel Macs (no bpy module for
#: macOS x86_64 from 5.0 on), so the 3.13 line has no macos-x64 zip.
PYTHON_LINES = (
    PythonLine("3.11", "4.2.0", "5.1.0", "blender_4.2_to_5.0", ALL_PLATFORMS),
    PythonLine("3.13", "5.1.0", None, "blender_5.1_and_later", ("windows-x64", "macos-arm64", "linux-x64")),
)


def python_line(python: str) -> PythonLine:
    """The supported line of a Python version such as ``"3.13"``."""
    for line in PYTHON_LINES:
        if line.python == python:
            return line
    known = ", ".join(line.python for line in PYTHON_LINES)
    raise SystemExit(f"no Blender line runs Python {python}; the supported Pythons are {known}")


def wheel_cache() -> Path:
    return Path(os.environ.get("IB_WHEEL_CACHE", Path.home() / ".cache" / "ib-addon-wheels"))


def read_manifest(root: Path) -> dict:
    with open(root / MANIFEST, "rb") as handle:
        return tomllib.load(handle)


def wheel_tags(filename: str) -> tuple[str, str, str, str]:
    """(distribution, version, python tag, last platform tag) of a wheel filename."""
    parts = filename[: -len(".whl")].split("-")
    return parts[0], parts[1], parts[-3], parts[-1].split(".")[-1]


def wheel_serves_line(filename: str, line: PythonLine) -> bool:
    """True for a pure wheel (``py3``) and for one built for this line's CPython."""
    python_tag = wheel_tags(filename)[2]
    return any(tag in ("py3", line.wheel_tag) for tag in python_tag.split("."))


def missing_wheels(wheels: list[str], platforms: list[str], lines=PYTHON_LINES) -> list[str]:
    """Every (distribution, Python, platform) that a compiled distribution of the manifest leaves without a wheel.

    A distribution with any compiled wheel must have one for each supported
    Python line on each platform, or that zip would install without it.
    """
    names = [Path(w).name for w in wheels]
    compiled = sorted({wheel_tags(n)[0] for n in names if wheel_tags(n)[3] != "any"})
    gaps = []
    for distribution in compiled:
        own = [n for n in names if wheel_tags(n)[0] == distribution]
        for line in lines:
            for platform in (p for p in platforms if p in line.platforms):
                if not any(wheel_serves_line(n, line) and platforms_of_wheel(n, [platform]) for n in own):
                    gaps.append(f"{distribution} for Python {line.python} on {platform}")
    return gaps


def stray_wheels(wheels: list[str], platforms: list[str], lines=PYTHON_LINES) -> list[str]:
    """Wheels that serve no supported (Python, platform) pair (they would never be packed)."""
    return [
        w for w in wheels
        if not any(
            wheel_serves_line(Path(w).name, line) and platforms_of_wheel(Path(w).name, [p for p in platforms if p in line.platforms])
            for line in lines
        )
    ]


def check_wheels(manifest: dict, lines=PYTHON_LINES) -> None:
    """Stop with a clear message when the manifest's wheels do not cover every supported (Python, platform) pair."""
    gaps = missing_wheels(manifest["wheels"], manifest["platforms"], lines)
    stray = stray_wheels(manifest["wheels"], manifest["platforms"], lines)
    problems = [f"no wheel of {gap}" for gap in gaps] + [f"{w} serves no supported (Python, platform) pair" for w in stray]
    if problems:
        raise SystemExit(
            f"{MANIFEST}: " + "; ".join(problems) + ". Every supported (Python, platform) pair "
            "(PYTHON_LINES in tools/build_extension.py) needs its wheel in `wheels`, and every wheel must serve one."
        )


def blender_ext_script() -> Path:
    """Blender's extension command-line tool inside the installed ``bpy`` module."""
    spec = importlib.util.find_spec("bpy")
    if spec is None or not spec.submodule_search_locations:
        raise SystemExit("the bpy module is not installed; run `make setup` or pass --blender PATH")
    base = Path(list(spec.submodule_search_locations)[0])
    found = sorted(base.glob("*/scripts/addons_core/bl_pkg/cli/blender_ext.py"))
    if not found:
        raise SystemExit(f"blender_ext.py not found under {base}")
    return found[-1]


def valid_tags_file(script: Path) -> Path:
    """Blender's list of valid extension tags, beside the extension tool."""
    return script.parents[3] / "modules" / "_bpy_internal" / "extensions" / "tags.py"


def blender_command(blender: str | None) -> list[str]:
    if blender:
        return [blender, "--factory-startup", "--command", "extension"]
    return [sys.executable, str(blender_ext_script())]


def fetch_wheel(filename: str, cache: Path) -> Path:
    """The cached wheel, downloaded first if needed."""
    path = cache / filename
    if path.is_file():
        return path
    cache.mkdir(parents=True, exist_ok=True)
    name, version, python_tag, platform = wheel_tags(filename)
    command = [sys.executable, "-m", "pip", "download", "--quiet", "--only-binary=:all:", "--no-deps", "-d", str(cache)]
    if platform != "any":
        command += ["--platform", platform, "--implementation", "cp", "--python-version", python_tag[2:]]
    completed = subprocess.run(command + [f"{name}=={version}"])
    if completed.returncode != 0 or not path.is_file():
        raise SystemExit(f"could not download {filename} into {cache} (pip exit {completed.returncode})")
    return path


def platforms_of_wheel(filename: str, platforms: list[str]) -> list[str]:
    """Blender platforms a wheel serves (``any`` serves all)."""
    tag = filename[: -len(".whl")].split("-")[-1]
    if tag == "any":
        return list(platforms)
    system = "windows" if tag.startswith("win") else "macos" if tag.startswith("macosx") else "linux"
    machine = "arm64" if tag.endswith(("arm64", "aarch64")) else "x64"
    return [p for p in platforms if p == f"{system}-{machine}"]


def replace_list(text: str, key: str, values: list[str]) -> str:
    """Rewrite one top-level TOML array of strings in the manifest text."""
    body = "".join(f'  "{value}",\n' for value in values)
    pattern = re.compile(rf"^{key} = \[.*?\]", re.MULTILINE | re.DOTALL)
    if not pattern.search(text):
        raise SystemExit(f"{MANIFEST} has no `{key} = [...]` list")
    return pattern.sub(lambda _m: f"{key} = [\n{body}]", text, count=1)


def set_blender_range(text: str, line: PythonLine) -> str:
    """The manifest text with ``blender_version_min``/``max`` of ``line`` (no ``max`` line when it has no end)."""
    text = re.sub(r'^blender_version_max = "[^"]*"\n', "", text, flags=re.MULTILINE)
    pattern = re.compile(r'^blender_version_min = "[^"]*"\n', re.MULTILINE)
    if not pattern.search(text):
        raise SystemExit(f"{MANIFEST} has no `blender_version_min` line")
    lines = f'blender_version_min = "{line.blender_min}"\n'
    if line.blender_max:
        lines += f'blender_version_max = "{line.blender_max}"\n'
    return pattern.sub(lambda _m: lines, text, count=1)


def stage(root: Path, staging: Path, platforms: list[str], cache: Path, line: PythonLine) -> None:
    """Copy the package, and the wheels of ``line`` for ``platforms``, into ``staging``."""
    manifest = read_manifest(root)
    unknown = sorted(set(platforms) - set(manifest["platforms"]))
    if unknown:
        raise SystemExit(f"unknown platform(s) {unknown}; the manifest lists {manifest['platforms']}")
    shutil.copytree(root, staging, ignore=shutil.ignore_patterns(*STAGING_IGNORE))
    wheels = [
        w for w in manifest["wheels"]
        if platforms_of_wheel(Path(w).name, platforms) and wheel_serves_line(Path(w).name, line)
    ]
    (staging / "wheels").mkdir()
    for wheel in wheels:
        shutil.copy2(fetch_wheel(Path(wheel).name, cache), staging / wheel)
    text = (root / MANIFEST).read_text()
    text = replace_list(replace_list(text, "platforms", platforms), "wheels", wheels)
    text = set_blender_range(text, line)
    (staging / MANIFEST).write_text(text)
    staged = read_manifest(staging)
    assert staged["platforms"] == platforms and staged["wheels"] == wheels
    assert staged["blender_version_min"] == line.blender_min and staged.get("blender_version_max") == line.blender_max


def zip_name(manifest: dict, line: PythonLine, platform: str) -> str:
    """``{id}-{version}-{line label}-{platform}.zip``, as Blender's build names a split package."""
    return f"{manifest['id']}-{manifest['version']}-{line.label}-{platform.replace('-', '_')}.zip"


def build(
    output_dir: Path,
    platforms: list[str] | None = None,
    blender: str | None = None,
    root: Path = ROOT,
    pythons: list[str] | None = None,
) -> list[Path]:
    """Build one zip per Python line and platform (all by default); returns their paths."""
    manifest = read_manifest(root)
    check_wheels(manifest)
    platforms = platforms or manifest["platforms"]
    lines = [python_line(p) for p in pythons] if pythons else list(PYTHON_LINES)
    output_dir = Path(output_dir).resolve()
    output_dir.mkdir(parents=True, exist_ok=True)
    command = blender_command(blender)
    tags = [] if blender else ["--valid-tags", str(valid_tags_file(blender_ext_script()))]
    zips = []
    for line in lines:
        line_platforms = [p for p in platforms if p in line.platforms]
        if not line_platforms:
            if pythons:
                raise SystemExit(f"Blender {line.releases} is not released for {', '.join(platforms)}")
            continue
        with tempfile.TemporaryDirectory(prefix="ib-extension-") as tmp:
            staging = Path(tmp) / "package"
            stage(root, staging, line_platforms, wheel_cache(), line)
            subprocess.run(command + ["validate", *tags, str(staging)], check=True)
            base = output_dir / f"{manifest['id']}-{manifest['version']}-{line.label}.zip"
            subprocess.run(
                command + ["build", "--split-platforms", *tags, "--source-dir", str(staging), "--output-filepath", str(base)],
                check=True,
            )
        zips += [output_dir / zip_name(manifest, line, p) for p in line_platforms]
    missing = [z for z in zips if not z.is_file()]
    if missing:
        raise SystemExit(f"the build did not produce {missing}")
    return zips


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output-dir", default=str(ROOT / "dist"))
    parser.add_argument("--platform", action="append", help="build only this platform (repeatable), e.g. linux-x64")
    parser.add_argument("--python", action="append", help="build only this Python line (repeatable), e.g. 3.13")
    parser.add_argument("--blender", help="a Blender executable to build with instead of the bpy module")
    args = parser.parse_args(argv)
    for path in build(Path(args.output_dir), args.platform, args.blender, pythons=args.python):
        print(f"{path}  {path.stat().st_size / 2**20:.1f} MiB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
