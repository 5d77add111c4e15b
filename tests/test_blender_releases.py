"""The report of bpy releases on the package index against the tested ones (no network here)."""

import subprocess
import sys

from blender_harness import REPO

sys.path.insert(0, str(REPO / "tools"))

import blender_releases  # noqa: E402
from blender_releases import LineReleases, parse_index_versions, report  # noqa: E402

PIP_OUTPUT = """bpy (5.3.1)
Available versions: 5.3.1, 5.3.0, 5.2.4, 5.2.3, 5.2.2, 5.10.0, 5.1.0
"""


def test_the_tested_releases_are_the_dev_extras_bpy_pins():
    assert blender_releases.tested_releases() == {"3.11": "5.0.1", "3.13": "5.2.3"}


def test_index_output_is_read_newest_first_with_numeric_order():
    assert parse_index_versions(PIP_OUTPUT) == ["5.10.0", "5.3.1", "5.3.0", "5.2.4", "5.2.3", "5.2.2", "5.1.0"]
    assert parse_index_versions("") == []


def test_newer_untested_releases_and_untested_pythons_are_named():
    lines = [
        LineReleases("3.11", ["5.0.1", "5.0.0", "4.2.0"], "5.0.1"),
        LineReleases("3.13", parse_index_versions(PIP_OUTPUT), "5.2.3"),
        LineReleases("3.14", ["5.4.0"], None),
        LineReleases("3.15", [], None),
        LineReleases("3.12", None, None, "no answer from the package index in 60 s"),
        LineReleases("3.10", [], "4.0.0"),
    ]
    text = report(lines)
    assert "Python 3.11: 5.0.1*, 5.0.0, 4.2.0" in text
    assert "5.2.3*" in text and "5.2.2," in text
    assert "no tested release: a Blender line on Python 3.14 is not covered" in text
    assert "Python 3.15: none" in text
    assert "Python 3.12: not known (no answer from the package index in 60 s)" in text
    assert "Python 3.10: not known (the index does not list the tested 4.0.0: is it reachable?)" in text
    assert text.splitlines()[-1] == (
        "untested newer releases: 5.10.0 (Python 3.13), 5.3.1 (Python 3.13), 5.3.0 (Python 3.13), "
        "5.2.4 (Python 3.13), 5.4.0 (Python 3.14)"
    )


def test_the_report_exits_zero_when_the_index_cannot_be_reached(tmp_path):
    # an index on a closed local port: pip finds nothing, the report says so and still exits 0
    completed = subprocess.run(
        [sys.executable, str(REPO / "tools" / "blender_releases.py"), "--pythons", "3.13", "--timeout", "60"],
        env={"PATH": "/usr/bin:/bin", "PIP_INDEX_URL": "http://127.0.0.1:9/simple", "PIP_TIMEOUT": "5",
             "PIP_FIND_LINKS": "", "PIP_EXTRA_INDEX_URL": "", "HOME": str(tmp_path)},
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert completed.returncode == 0, completed.stderr
    assert "Python 3.13: not known (the index does not list the tested 5.2.3" in completed.stdout
    assert blender_releases.PYTHONS[0] == "3.11"
