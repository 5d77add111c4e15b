"""List the ``bpy`` releases on the package index beside the ones the tests run.

    python tools/blender_releases.py [--pythons 3.11 3.12 3.13 3.14] [--timeout 60]

Each Blender release ships one Python, and its ``bpy`` module is published
for that Python only, so asking the index for ``bpy`` once per Python shows
every Blender line. The tested releases are the ``bpy==X; python_version ==
'Y'`` pins of the ``dev`` extra in ``pyproject.toml``. Releases newer than a
tested one, and Pythons with releases but no tested one, are listed as
untested. This only reports: it exits 0 even when the index cannot be reached.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PYTHONS = ("3.11", "3.12", "3.13", "3.14", "3.15")
PIN = re.compile(r"""^bpy==(?P<release>[\w.]+)\s*;\s*python_version\s*==\s*['"](?P<python>[\d.]+)['"]$""")


@dataclass(frozen=True)
class LineReleases:
    """The ``bpy`` releases published for one Python (None: the index did not answer) and the tested one."""

    python: str
    releases: list[str] | None
    tested: str | None
    error: str = ""

    @property
    def untested_newer(self) -> list[str]:
        """Releases newer than the tested one (all of them when none is tested)."""
        if not self.releases:
            return []
        if self.tested is None:
            return list(self.releases)
        return [r for r in self.releases if release_key(r) > release_key(self.tested)]


def release_key(release: str) -> tuple[int, ...]:
    return tuple(int(part) for part in re.findall(r"\d+", release))


def tested_releases(pyproject: Path = ROOT / "pyproject.toml") -> dict[str, str]:
    """Python version → the ``bpy`` release the tests run on it, from the ``dev`` extra's pins."""
    extras = tomllib.loads(pyproject.read_text())["project"]["optional-dependencies"]["dev"]
    pins = {}
    for requirement in extras:
        found = PIN.match(requirement.strip())
        if found:
            pins[found["python"]] = found["release"]
    return pins


def parse_index_versions(output: str) -> list[str]:
    """The releases in the output of ``pip index versions`` (none when it found none), newest first."""
    for line in output.splitlines():
        if line.startswith("Available versions:"):
            releases = [r.strip() for r in line.split(":", 1)[1].split(",") if r.strip()]
            return sorted(releases, key=release_key, reverse=True)
    return []


def index_releases(python: str, timeout: float) -> tuple[list[str] | None, str]:
    """The ``bpy`` releases with wheels for ``python`` on the package index, or None and why not."""
    command = [
        sys.executable, "-m", "pip", "index", "versions", "bpy",
        "--python-version", python, "--only-binary=:all:", "--retries", "1",
    ]
    try:
        completed = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return None, f"no answer from the package index in {timeout:.0f} s"
    if completed.returncode != 0:
        if "No matching distribution" in completed.stderr:
            return [], ""
        lines = [line for line in completed.stderr.splitlines() if line.startswith("ERROR")]
        return None, (lines[-1] if lines else f"pip exit {completed.returncode}")
    return parse_index_versions(completed.stdout), ""


def report(lines: list[LineReleases]) -> str:
    """The report: one paragraph per Python, then the untested releases in one line."""
    out = ["bpy releases on the package index (* = run by the tests):"]
    untested = []
    for line in lines:
        if line.releases is None:
            out.append(f"  Python {line.python}: not known ({line.error})")
            continue
        if line.tested and line.tested not in line.releases:
            out.append(f"  Python {line.python}: not known (the index does not list the tested {line.tested}: is it reachable?)")
            continue
        if not line.releases:
            out.append(f"  Python {line.python}: none")
            continue
        shown = ", ".join(r + ("*" if r == line.tested else "") for r in line.releases)
        out.append(f"  Python {line.python}: {shown}")
        if line.tested is None:
            out.append(f"    no tested release: a Blender line on Python {line.python} is not covered")
        untested += [f"{r} (Python {line.python})" for r in line.untested_newer]
    out.append("untested newer releases: " + (", ".join(untested) if untested else "none"))
    return "\n".join(out)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pythons", nargs="+", default=list(PYTHONS))
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds per look-up")
    args = parser.parse_args(argv)
    tested = tested_releases()
    lines = []
    for python in args.pythons:
        releases, error = index_releases(python, args.timeout)
        lines.append(LineReleases(python, releases, tested.get(python), error))
    print(report(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
