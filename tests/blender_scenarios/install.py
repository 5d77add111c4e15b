"""Installing the extension zip into the isolated user folder (the data its pytest side checks against the zip)."""

from __future__ import annotations

import sys
from pathlib import Path

import bpy

from common import MODULE, PACKAGE

OPERATORS = ("OBJECT_OT_ib_compute_basis", "OBJECT_OT_ib_approximate_groups", "OBJECT_OT_ib_transfer_groups",
             "OBJECT_OT_ib_clear_cache", "OBJECT_OT_ib_mark_landmark")


def scenario_install(zip_path: str) -> dict:
    result = sorted(bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True))
    repo = next(r for r in bpy.context.preferences.extensions.repos if r.module == "user_default")
    package = Path(repo.directory) / PACKAGE
    python = f"python{sys.version_info.major}.{sys.version_info.minor}"
    site = Path(repo.directory).parent / ".local" / "lib" / python / "site-packages"
    return {
        "result": result,
        "enabled": MODULE in bpy.context.preferences.addons,
        "files": sorted(str(p.relative_to(package)) for p in package.rglob("*") if p.is_file() and "__pycache__" not in p.parts),
        "site_packages": sorted(p.name for p in site.iterdir()) if site.is_dir() else [],
        "operators": [hasattr(bpy.types, c) for c in OPERATORS],
    }
