"""Runs ``python -m ib_addon`` from the repository root, as the tests of the command line need."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(*args):
    """``python -m ib_addon ARGS`` (arguments turned to strings); the completed process, output captured."""
    return subprocess.run(
        [sys.executable, "-m", "ib_addon", *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
