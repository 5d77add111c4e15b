"""Several targets with one bad among them, and a real transfer run the UI way (worker thread, modal timer),
cancelled with Esc and then to the end."""

from __future__ import annotations

import bpy
import numpy as np

import scenes
from common import GROUPS, Checks, assert_finished, call, enable, group_names_ending, settings, sphere_settings
from modal import check_real_modal_runs


def batch_call(good, bad, suffix: str) -> dict:
    """Transfer to a good and a bad target: the result, which groups each got, and whether the bad one changed."""
    before = [(g.name, g.index) for g in bad.vertex_groups], scenes.snapshot()["objects"][bad.name]
    out = call(bpy.ops.object.ib_transfer_groups)
    out["good_groups"] = group_names_ending(good, suffix)
    out["bad_unchanged"] = ([(g.name, g.index) for g in bad.vertex_groups], scenes.snapshot()["objects"][bad.name]) == before
    return out


def assert_batch_rule(out: dict, good: str, bad: str, message: str, suffix: str) -> None:
    """The rule for several targets with one bad: the bad target is reported and skipped, the others are done.

    (Stop at First Failure turns this into "refuse the run whole": tests/test_blender_panel.py.)
    """
    assert_finished(out)
    outcomes = out["report"]["details"]["outcomes"]
    assert outcomes[good] == "done", outcomes
    assert outcomes[bad].startswith("skipped") and message in outcomes[bad], outcomes
    assert any(line.startswith(f"{bad!r} skipped: ") and message in line for line in out["report"]["messages"]), out["report"]["messages"]
    assert out["good_groups"] == sorted(g + suffix for g in GROUPS), out["good_groups"]
    assert out["bad_unchanged"]


def scenario_batch(check: Checks) -> None:
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    bpy.data.objects.remove(bpy.data.objects["Target2"])
    sphere_settings()
    s = settings()

    # One target of two is bad: found while reading the selection (no faces), or only in the computation
    # (fewer vertices than k); either way the message names it, the bad target is skipped, the good one done.
    points = scenes.mesh_object("Points", np.random.default_rng(0).normal(size=(20, 3)), [])
    scenes.select(source, target, points)
    s.output_suffix = "_reading"
    check.run("a_bad_target_found_while_reading_is_named_and_skipped", assert_batch_rule,
              batch_call(target, points, "_reading"), target.name, "Points", "'Points' has no faces", "_reading")
    bpy.data.objects.remove(points)
    small_co, small_faces = scenes.icosphere(1)  # 12 vertices: k = 45 must be smaller than a mesh's vertex count
    small = scenes.mesh_object("Small", small_co, small_faces.tolist(), location=(0.0, 4.0, 0.0))
    s.k_source = s.k_target = 45
    s.map_mode = 'SPATIAL'  # a mode asked for: the core checks k before any map is estimated
    s.output_suffix = "_computation"
    scenes.select(source, target, small)
    check.run("a_bad_target_found_in_the_computation_is_named_and_skipped", assert_batch_rule,
              batch_call(target, small, "_computation"), target.name, "Small",
              "k (45) must be smaller than the target's vertex count (12)", "_computation")
    bpy.data.objects.remove(small)
    sphere_settings()

    # The real transfer through the UI path: the paper's rule through an intrinsic map, so the worker has
    # seconds of work to be cancelled in.
    s.map_mode, s.output_rule, s.output_suffix = 'INTRINSIC', 'IB', "_ui"
    scenes.select(source, target)
    check_real_modal_runs(check, target)
