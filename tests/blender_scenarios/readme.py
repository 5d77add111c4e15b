"""The README's Blender example as written, on a scene with its ``Body`` (groups, landmarks) and ``Scan`` (a bent copy)."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import bpy

import scenes
from common import GROUPS, Checks, correlation, enable, sphere_settings


def scenario_readme(check: Checks, script_path: str) -> None:
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    bpy.data.objects.remove(bpy.data.objects["Target2"])
    source.name, target.name = "Body", "Scan"
    sphere_settings()
    bpy.context.view_layer.update()  # as in a file opened with the objects in it: the view layer lists them
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(Path(script_path).read_text(), script_path, "exec"), {})
    report = json.loads(bpy.context.window_manager.ib_last_report)
    last_line = printed.getvalue().strip().splitlines()[-1]  # the script's print; Blender echoes its reports before it

    @check
    def the_blender_example_transfers_the_groups():
        assert report["result"] == "FINISHED", report
        assert last_line.startswith("[\"'Scan': 4 group(s) from 'Body' (matched by shape, 2 landmark(s)"), last_line
        assert [g.name for g in target.vertex_groups] == ["landmark_north", "landmark_south", "top_ib", "bottom_ib", "side_ib", "band_ib"]
        # the two landmarks are the poles: the map may turn about the axis through them, so only the groups
        # that are round about it (caps and band) are checked against the source's, vertex for vertex
        agreement = {g: correlation(scenes.group_weights(source, g), scenes.group_weights(target, g + "_ib")) for g in GROUPS}
        assert min(agreement[g] for g in ("top", "bottom", "band")) > 0.5, agreement
