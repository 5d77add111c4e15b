"""Scenarios run in a fresh Python process with the real ``bpy`` module.

    python run.py SCENARIO [ARGS...]

``BLENDER_USER_RESOURCES`` must point at the isolated user folder before
this starts (the caller sets it). The last line printed is
``IB_RESULT <json>``. A scenario of :data:`CHECKED` runs its actions and
asserts in this process, check by check (:class:`common.Checks`): the line
carries ``{"checks": {name: None | message}}``, and the pytest side asks
for each check by name (``blender_harness.check_passed``). The others
(:data:`DATA`: the installation) return the data their pytest side checks
against the zip.
"""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import batch  # noqa: E402
import failures  # noqa: E402
import install  # noqa: E402
import landmarks  # noqa: E402
import map_warnings  # noqa: E402
import operator_calls  # noqa: E402
import pieces  # noqa: E402
import readme  # noqa: E402
import sidebar  # noqa: E402
from common import MODULE, Checks, call, enable, settings  # noqa: E402,F401  (MODULE: read by rigging.py)
from sidebar import RecordingLayout  # noqa: E402,F401  (read by rigging.py as __main__.RecordingLayout)

#: Scenarios that assert in Blender, by name: each takes the checks first, then the command line's arguments.
CHECKED = {
    "operators": operator_calls.scenario_operators,
    "undo": operator_calls.scenario_undo,
    "reload": operator_calls.scenario_reload,
    "failures": failures.scenario_failures,
    "landmarks": landmarks.scenario_landmarks,
    "batch": batch.scenario_batch,
    "warnings": map_warnings.scenario_warnings,
    "pieces": pieces.scenario_pieces,
    "human": pieces.scenario_human,
    "readme": readme.scenario_readme,
    "panels": sidebar.scenario_panels,
    "panel": lambda check, *args: importlib.import_module("panel").scenario_panel(check, *args),
    "rigging": lambda check: importlib.import_module("rigging").scenario(check, enable, settings, call),
}

#: Scenarios that return data for their pytest side.
DATA = {
    "install": install.scenario_install,
}


def main(name: str, *arguments: str) -> dict:
    if name in CHECKED:
        checks = Checks()
        CHECKED[name](checks, *arguments)
        return checks.payload()
    return DATA[name](*arguments)


if __name__ == "__main__":
    payload = main(*sys.argv[1:])
    print("IB_RESULT " + json.dumps(payload, default=str), flush=True)
