"""Running the Blender scenarios (tests/blender_scenarios/) in fresh processes.

The extension zip for this machine's platform and the running Python's line
(3.11: Blender 4.2 to 5.0; 3.13: Blender 5.1 and later) is built once per
test session (wheels from ``~/.cache/ib-addon-wheels``, downloaded when
missing) and installed into an isolated user-resources folder; each scenario
then starts a new Python process with ``BLENDER_USER_RESOURCES`` pointing there.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
RUNNER = REPO / "tests" / "blender_scenarios" / "run.py"
PYTHON_LINE_RUNNER = REPO / "tests" / "blender_scenarios" / "python_line.py"
sys.path.insert(0, str(REPO / "tools"))

import build_extension  # noqa: E402


@dataclass(frozen=True)
class Installed:
    zip_path: Path
    resources: Path
    install: dict


def this_platform() -> str:
    system = {"linux": "linux", "darwin": "macos", "win32": "windows"}[sys.platform]
    machine = "arm64" if platform.machine().lower() in ("arm64", "aarch64") else "x64"
    return f"{system}-{machine}"


def this_python() -> str:
    """The running Python's ``major.minor``, the line whose zip the tests build."""
    return f"{sys.version_info.major}.{sys.version_info.minor}"


def bundled_version(distribution: str, python: str | None = None) -> str:
    """The version of the manifest's wheel of ``distribution`` for a Python line (the running one by default)."""
    line = build_extension.python_line(python or this_python())
    manifest = tomllib.loads((build_extension.ROOT / build_extension.MANIFEST).read_text())
    (version,) = {
        build_extension.wheel_tags(name)[1]
        for name in (w.rsplit("/", 1)[-1] for w in manifest["wheels"])
        if name.startswith(distribution + "-") and build_extension.wheel_serves_line(name, line)
    }
    return version


def run_scenario(resources: Path, name: str, *args: str, timeout: float = 600, runner: Path = RUNNER) -> dict:
    """Run one scenario (of ``run.py`` unless ``runner`` says otherwise) and return its ``IB_RESULT`` payload."""
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(resources))
    completed = subprocess.run(
        [sys.executable, str(runner), name, *args],
        cwd=resources.parent,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    lines = [line for line in completed.stdout.splitlines() if line.startswith("IB_RESULT ")]
    if completed.returncode != 0 or not lines:
        raise AssertionError(
            f"scenario {name} failed (exit {completed.returncode}):\n"
            f"{completed.stdout[-3000:]}\n{completed.stderr[-3000:]}"
        )
    return json.loads(lines[-1][len("IB_RESULT "):])


def check_passed(result: dict, name: str) -> None:
    """Fail with the Blender side's message unless the scenario's check ``name`` ran and passed
    (a scenario that asserts in Blender: ``{"checks": {name: None | message}}``)."""
    checks = result["checks"]
    if name not in checks:
        raise AssertionError(f"the scenario ran no check {name!r}; it ran {sorted(checks)}")
    if checks[name] is not None:
        raise AssertionError(f"{name} failed in Blender:\n{checks[name]}")


def installed_extension(base: Path) -> Installed:
    """Build and install once; later calls in the same session reuse the result."""
    root = base / "ib_extension"
    marker = root / "installed.json"
    if marker.is_file():
        data = json.loads(marker.read_text())
        return Installed(Path(data["zip"]), Path(data["resources"]), data["install"])
    root.mkdir(parents=True, exist_ok=True)
    (zip_path,) = build_extension.build(root / "dist", [this_platform()], pythons=[this_python()])
    resources = root / "user"
    resources.mkdir()
    install = run_scenario(resources, "install", str(zip_path))
    marker.write_text(json.dumps({"zip": str(zip_path), "resources": str(resources), "install": install}))
    return Installed(zip_path, resources, install)
