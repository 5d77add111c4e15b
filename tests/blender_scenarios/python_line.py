"""Scenarios that check the installed extension on the Blender and Python running them.

    python python_line.py SCENARIO [ARGS...]

Run with any supported ``bpy`` (Python 3.11 or 3.13). ``BLENDER_USER_RESOURCES``
must point at the isolated user folder where the zip was installed. The last
line printed is ``IB_RESULT <json>``, as for ``run.py``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import bpy
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenes  # noqa: E402

PACKAGE = "indicator_basis_transfer"
MODULE = f"bl_ext.user_default.{PACKAGE}"


def user_site_packages() -> Path:
    """Where Blender installs an extension's wheels for this Python: ``<extensions>/.local/lib/pythonX.Y/site-packages``."""
    repo = next(r for r in bpy.context.preferences.extensions.repos if r.module == "user_default")
    python = f"python{sys.version_info.major}.{sys.version_info.minor}"
    return Path(repo.directory).parent / ".local" / "lib" / python / "site-packages"


def module_origin(name: str) -> list[str]:
    module = __import__(name)
    return [module.__version__, str(Path(module.__file__).resolve())]


def scenario_environment() -> dict:
    """The Blender, Python and numpy running, and where the enabled extension's scipy, trimesh and threadpoolctl come from."""
    bpy.ops.preferences.addon_enable(module=MODULE)
    site = user_site_packages()
    return {
        "blender": list(bpy.app.version),
        "python": list(sys.version_info[:2]),
        "enabled": MODULE in bpy.context.preferences.addons,
        "numpy": module_origin("numpy"),
        "scipy": module_origin("scipy"),
        "trimesh": module_origin("trimesh"),
        "threadpoolctl": module_origin("threadpoolctl"),
        "site_packages": str(site.resolve()) if site.is_dir() else None,
        "installed_wheels": sorted(p.name for p in site.glob("*.dist-info")) if site.is_dir() else [],
    }


def scenario_posed_transfer() -> dict:
    """Transfer Groups from the bundled human to a posed copy through the estimated (intrinsic) map and landmarks."""
    bpy.ops.preferences.addon_enable(module=MODULE)
    human, posed, names, labels, _ = scenes.human_scene(reindex=True)
    settings = bpy.context.scene.ib_settings
    settings.k_source = settings.k_target = 30
    settings.map_mode = 'INTRINSIC'
    settings.use_landmarks = True
    settings.weight_mode = 'PARTITION'
    scenes.select(human, posed)
    bpy.context.window_manager.ib_last_report = ""
    start = time.perf_counter()
    result = sorted(bpy.ops.object.ib_transfer_groups())
    seconds = time.perf_counter() - start
    report = json.loads(bpy.context.window_manager.ib_last_report)
    got = np.stack([scenes.group_weights(posed, n + "_ib") for n in names], axis=1)
    target = report["details"]["targets"][posed.name]
    return {
        "result": result,
        "messages": report["messages"],
        "map_mode": target["map"]["mode"],
        "landmarks": len(target["landmarks"]),
        "parts": len(names),
        "accuracy": float(np.mean(np.argmax(got, axis=1) == labels)),
        "covered": float(np.mean(got.sum(axis=1) > 0)),
        "seconds": round(seconds, 2),
    }


SCENARIOS = {
    "environment": scenario_environment,
    "posed_transfer": scenario_posed_transfer,
}


if __name__ == "__main__":
    name, *arguments = sys.argv[1:]
    payload = SCENARIOS[name](*arguments)
    print("IB_RESULT " + json.dumps(payload, default=str), flush=True)
