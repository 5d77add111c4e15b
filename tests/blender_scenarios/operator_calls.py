"""Each operator through ``bpy.ops`` on the sphere scene: defaults, basis cache, transfer and its options,
approximation, cache clearing, chains of transfers; undo and redo; disable, enable and reload; the sidebar."""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import bpy
import numpy as np

import scenes
from modal import check_worker_jobs
from common import (
    GROUPS, MODULE, OUTPUTS, Checks, assert_finished, assert_refused, call, checked_call, color_summary, core,
    correlation, enable, group_names_ending, settings, sphere_settings, weights_summary,
)

REPO = Path(__file__).resolve().parents[2]


def bundled_wheel_version(name: str) -> str:
    """The version of the wheel ``name`` that blender_manifest.toml bundles for this Python (one for every platform)."""
    manifest = tomllib.loads((REPO / "blender_manifest.toml").read_text())
    tags = {f"cp{sys.version_info.major}{sys.version_info.minor}", "py3"}
    versions = {
        Path(wheel).name.split("-")[1] for wheel in manifest["wheels"]
        if Path(wheel).name.startswith(name + "-") and Path(wheel).name.split("-")[2] in tags
    }
    assert len(versions) == 1, versions
    return versions.pop()


def max_difference(a, b) -> float:
    return float(np.abs(a - b).max())


def scenario_operators(check: Checks) -> None:
    import scipy

    enable()
    source, target, target2 = scenes.sphere_scene()
    sphere_settings()
    s = settings()

    @check
    def the_bundled_scipy_wheel_is_imported():
        assert scipy.__version__ == bundled_wheel_version("scipy"), scipy.__version__
        resources = bpy.utils.resource_path('USER')
        assert scipy.__file__.startswith(str(Path(resources).parent)), (scipy.__file__, resources)

    @check
    def defaults_follow_the_paper():
        assert len(s.taus) == 0  # empty list: the paper's 0.001, 0.005, 0.01
        assert abs(s.gamma - 0.75) < 1e-6
        assert (s.output_suffix, s.replace_existing, s.weight_mode, s.use_color_attribute) == ("_ib", False, "SOFT", True)
        assert (s.mesh_source, s.coefficients, s.group_selection) == ("BASE", "SPARSE", "ALL")
        assert s.map_mode == "AUTO" and s.output_rule == "HYBRID"
        assert (s.automatic_landmarks, s.both_directions, s.proxy, s.extrinsic_refinement) == ("AUTO",) * 4
        assert s.swap_sides is False

    scenes.select(source, target)
    for tau in (0.001, 0.005, 0.01):
        s.taus.add().value = tau
    s.gamma = 0.7
    first = call(bpy.ops.object.ib_compute_basis)
    again = call(bpy.ops.object.ib_compute_basis)
    s.gamma = 0.6
    new_gamma = call(bpy.ops.object.ib_compute_basis)
    moved = scenes.positions(target)
    moved[0] += 0.05
    scenes.set_positions(target, moved)
    moved_vertex = call(bpy.ops.object.ib_compute_basis)
    moved[0] -= 0.05
    scenes.set_positions(target, moved)
    s.gamma = 0.7

    @check
    def compute_basis_reports_sizes_and_caches():
        assert_finished(first)
        meshes = first["report"]["details"]["meshes"]
        assert [m["object"] for m in meshes] == ["Source", "Target"]
        assert all(m["vertices"] == 642 and m["basis_size"] == 3 * 64 and not m["cached"] for m in meshes), meshes
        assert "642 vertices, basis of 192 functions" in first["report"]["messages"][0]
        assert all(m["cached"] for m in again["report"]["details"]["meshes"])
        # a parameter of the basis changed: both rebuilt; one target vertex moved: only the target
        assert [m["cached"] for m in new_gamma["report"]["details"]["meshes"]] == [False, False]
        assert [m["cached"] for m in moved_vertex["report"]["details"]["meshes"]] == [True, False]

    scenes.select(source, target, target2)
    transfer = call(bpy.ops.object.ib_transfer_groups)

    @check
    def transfer_writes_groups_and_the_segment_colors():
        assert_finished(transfer)
        assert [g.name for g in source.vertex_groups] == GROUPS + ["landmark_north", "landmark_south"]
        for obj in (target, target2):
            assert [g.name for g in obj.vertex_groups] == ["landmark_north", "landmark_south"] + OUTPUTS, obj.name
            for output, w in weights_summary(obj, OUTPUTS).items():
                assert 0.0 <= w["min"] and w["max"] <= 1.0 and w["sum"] > 10, (obj.name, output, w)
            # same topology, identity map: the transferred groups follow the source's
            for g in GROUPS:
                assert correlation(scenes.group_weights(source, g), scenes.group_weights(obj, g + "_ib")) > 0.8, g
            colors = color_summary(obj, "IB Segments", OUTPUTS)
            assert (colors["domain"], colors["data_type"], colors["count"]) == ("POINT", "FLOAT_COLOR", 642)
            assert colors["active"] == colors["render"] == "IB Segments"
            assert colors["max_difference"] < 1e-5 and colors["distinct_group_colors"] == 4, colors
            assert colors["alpha_min"] == 1.0

    # Existing outputs: refused unless Replace Existing is on.
    transfer_again = checked_call(bpy.ops.object.ib_transfer_groups)
    s.replace_existing = True
    before = scenes.weights_digest(target)
    transfer_replace = call(bpy.ops.object.ib_transfer_groups)

    @check
    def existing_groups_are_replaced_only_when_asked():
        assert_refused(transfer_again, "already has the vertex group")
        assert "Replace Existing" in transfer_again["error"]
        assert_finished(transfer_replace)
        assert [g.name for g in target.vertex_groups] == ["landmark_north", "landmark_south"] + OUTPUTS  # not duplicated
        assert scenes.weights_digest(target) == before  # same input, same output

    s.replace_existing = False
    s.use_color_attribute = False

    # Weight modes.
    modes = {}
    for mode, suffix in (("HARD", "_hard"), ("PARTITION", "_part")):
        s.weight_mode, s.output_suffix = mode, suffix
        scenes.select(source, target)
        modes[mode] = call(bpy.ops.object.ib_transfer_groups), np.stack([scenes.group_weights(target, g + suffix) for g in GROUPS], axis=1)
    s.weight_mode = 'SOFT'

    @check
    def hard_and_partition_weights():
        for mode, (out, w) in modes.items():
            assert_finished(out)
            assert sorted(set(np.round(w, 6).ravel().tolist())) == [0.0, 1.0], mode
        w = modes["PARTITION"][1]
        assert w.sum(axis=1).max() == 1.0 and (w.sum(axis=1) > 0).mean() > 0.9

    # Output rules: the default hybrid copies the groups through the identity; the paper's rule approximates them.
    hybrid_difference = max(max_difference(scenes.group_weights(source, g), scenes.group_weights(target, g + "_ib")) for g in GROUPS)
    s.output_rule, s.output_suffix = 'IB', "_paper"
    scenes.select(source, target)
    paper = call(bpy.ops.object.ib_transfer_groups)

    @check
    def output_rules_copy_through_the_identity_or_follow_the_paper():
        assert hybrid_difference < 1e-6, hybrid_difference  # same topology: the groups themselves (float32)
        assert_finished(paper)
        difference = max(max_difference(scenes.group_weights(source, g), scenes.group_weights(target, g + "_paper")) for g in GROUPS)
        agreement = min(correlation(scenes.group_weights(source, g), scenes.group_weights(target, g + "_paper")) for g in GROUPS)
        assert difference > 0.05 and agreement > 0.8, (difference, agreement)  # eq. 13: an approximation

    s.output_rule, s.output_suffix = 'HYBRID', "_ib"

    # Group selection.
    s.group_selection, s.group_filter, s.output_suffix = 'FILTER', "b*", "_f"
    scenes.select(source, target)
    by_filter = call(bpy.ops.object.ib_transfer_groups)
    s.group_selection, s.output_suffix = 'LIST', "_l"
    s.group_list.add().name = "side"
    by_list = call(bpy.ops.object.ib_transfer_groups)
    s.group_selection = 'ALL'

    @check
    def group_selection_by_filter_and_list():
        assert_finished(by_filter)
        assert group_names_ending(target, "_f") == ["band_f", "bottom_f"]
        assert_finished(by_list)
        assert group_names_ending(target, "_l") == ["side_l"]

    # Map modes: one the core offers runs; the same one taken out of the core's list is refused by the core,
    # and the refusal reaches the user with the scene unchanged.
    correspondence = core("correspondence")
    offered = correspondence.MAP_MODES
    s.map_mode, s.output_suffix = 'SPATIAL', "_sp"
    spatial = checked_call(bpy.ops.object.ib_transfer_groups)
    correspondence.MAP_MODES = tuple(mode for mode in offered if mode != "spatial")
    s.output_suffix = "_sp_missing"
    try:
        spatial_missing = checked_call(bpy.ops.object.ib_transfer_groups)
    finally:
        correspondence.MAP_MODES = offered
    s.map_mode, s.output_suffix = 'IDENTITY', "_ib"

    @check
    def a_map_mode_the_core_lacks_is_reported():
        assert "spatial" in offered
        assert_finished(spatial)
        assert_refused(spatial_missing, "unknown map mode 'spatial'")

    # Evaluated mesh: a modifier that adds vertices cannot be written back; one that keeps them can, and the
    # method then works on the deformed mesh (the paper's rule through an intrinsic map, which the bend changes).
    s.mesh_source, s.output_suffix = 'EVALUATED', "_eval"
    subsurf = target.modifiers.new("Subdivision", 'SUBSURF')
    evaluated_subsurf = checked_call(bpy.ops.object.ib_transfer_groups)
    target.modifiers.remove(subsurf)
    s.map_mode, s.output_rule = 'INTRINSIC', 'IB'
    bent = target.modifiers.new("Bend", 'SIMPLE_DEFORM')
    bent.deform_method, bent.angle = 'BEND', 2.0
    scenes.select(source, target)
    evaluated_twist = call(bpy.ops.object.ib_transfer_groups)
    s.mesh_source, s.output_suffix = 'BASE', "_base"
    base_intrinsic = call(bpy.ops.object.ib_transfer_groups)
    target.modifiers.remove(bent)
    s.map_mode, s.output_rule, s.output_suffix = 'IDENTITY', 'HYBRID', "_ib"

    @check
    def evaluated_mesh_only_when_modifiers_keep_the_vertices():
        assert_refused(evaluated_subsurf, "vertices after modifiers")
        assert_finished(evaluated_twist)
        assert evaluated_twist["report"]["details"]["targets"]["Target"]["map"]["mode"] == "intrinsic"
        assert_finished(base_intrinsic)
        assert group_names_ending(target, "_eval") == sorted(g + "_eval" for g in GROUPS)
        # the paper's rule through an intrinsic map of the bent mesh gives another result than on the base mesh
        difference = max(max_difference(scenes.group_weights(target, g + "_eval"), scenes.group_weights(target, g + "_base")) for g in GROUPS)
        assert difference > 0.05, difference

    # Approximation on the active mesh.
    s.use_color_attribute = True
    scenes.select(source)
    approximate = call(bpy.ops.object.ib_approximate_groups)

    @check
    def approximate_reports_each_groups_error():
        assert_finished(approximate)
        groups = approximate["report"]["details"]["report"]["groups"]
        assert sorted(groups) == sorted(GROUPS)
        weights = weights_summary(source, OUTPUTS)
        for name in GROUPS:
            error = groups[name]["approximation_error"]
            assert 0.0 < error < 0.3, (name, error)
            assert any(line.startswith(f"{name}_ib: error {error:.4f}") for line in approximate["report"]["messages"])
            assert correlation(scenes.group_weights(source, name), scenes.group_weights(source, name + "_ib")) > 0.8, name
            assert 0.0 <= weights[name + "_ib"]["min"] and weights[name + "_ib"]["max"] <= 1.0
        assert color_summary(source, "IB Segments", OUTPUTS)["active"] == "IB Segments"

    @check
    def operator_results_equal_the_cores_on_the_same_arrays():
        report = approximate["report"]["details"]["report"]
        reference = core_approximation(source)
        assert report["parameters"] == reference["parameters"]  # typed values, not float32 round-offs
        assert report["parameters"]["taus"] == [0.001, 0.005, 0.01] and report["parameters"]["gamma"] == 0.7
        for name in GROUPS:
            assert report["groups"][name]["approximation_error"] == reference["errors"][name], name

    cleared = call(bpy.ops.object.ib_clear_cache)

    @check
    def clear_cache_reports_the_meshes_it_dropped():
        assert cleared["report"]["details"]["meshes"] == 3  # Source, Target, Target2

    # Invoked as from a button: in background mode it runs at once.
    s.output_suffix, s.use_color_attribute = "_inv", False
    scenes.select(source, target)
    invoked = call(bpy.ops.object.ib_transfer_groups, 'INVOKE_DEFAULT')

    @check
    def invoking_in_background_runs_synchronously():
        assert_finished(invoked)
        assert group_names_ending(target, "_inv") == sorted(g + "_inv" for g in GROUPS)

    # Transferred groups are ordinary inputs on their new mesh; approximations are not.
    s.group_selection, s.group_filter, s.output_suffix = 'FILTER', "*_ib", "_chain"
    scenes.select(target, target2)
    chain = call(bpy.ops.object.ib_transfer_groups)
    scenes.select(source, target2)
    from_approximations = checked_call(bpy.ops.object.ib_transfer_groups)

    @check
    def transferred_groups_are_inputs_but_approximations_are_not():
        assert_finished(chain)
        assert group_names_ending(target2, "_chain") == sorted(g + "_ib_chain" for g in GROUPS)
        assert_refused(from_approximations, "matches '*_ib'")

    check_worker_jobs(check)


def core_approximation(obj) -> dict:
    """The same approximation computed by the core directly from the mesh's arrays."""
    from ib_addon import Settings, Shape, approximate_groups

    obj.data.calc_loop_triangles()
    faces = np.array([tuple(t.vertices) for t in obj.data.loop_triangles])
    world = np.array(obj.matrix_world)
    vertices = scenes.positions(obj) @ world[:3, :3].T + world[:3, 3]
    groups = {g: scenes.group_weights(obj, g) for g in GROUPS}
    parameters = Settings(k=30, k_target=30, taus=(0.001, 0.005, 0.01), gamma=0.7, sample_ratio=0.1)
    report = approximate_groups(Shape(vertices, faces), groups, parameters).report
    return {"parameters": report["parameters"], "errors": {g: report["groups"][g]["approximation_error"] for g in GROUPS}}


def scenario_undo(check: Checks) -> None:
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    names = {"source": source.name, "target": target.name}

    @check
    def transfer_and_approximate_register_undo_steps():
        for name in ("OBJECT_OT_ib_transfer_groups", "OBJECT_OT_ib_approximate_groups"):
            assert "UNDO" in getattr(bpy.types, name).bl_options, name

    scenes.select(source, target)
    bpy.ops.ed.undo_push(message="scene ready")
    before = scenes.snapshot()
    transfer = call(bpy.ops.object.ib_transfer_groups, 'EXEC_DEFAULT', True)
    after = scenes.snapshot()
    bpy.ops.ed.undo()
    undone = scenes.snapshot()
    bpy.ops.ed.redo()
    redone = scenes.snapshot()

    @check
    def undo_restores_the_scene_after_a_transfer_and_redo_reapplies():
        assert_finished(transfer)
        assert after != before
        assert [name for name, _ in after["objects"][names["target"]]["groups"]] == ["landmark_north", "landmark_south"] + OUTPUTS
        assert [name for name, _ in undone["objects"][names["target"]]["groups"]] == ["landmark_north", "landmark_south"]
        assert undone == before and redone == after

    scenes.select(bpy.data.objects[names["source"]])
    bpy.ops.ed.undo_push(message="before approximation")
    before = scenes.snapshot()
    approximate = call(bpy.ops.object.ib_approximate_groups, 'EXEC_DEFAULT', True)
    changed = scenes.snapshot() != before
    bpy.ops.ed.undo()
    # (undo replaces the scene's data: no reference from before it is used again)
    restored = scenes.snapshot() == before

    @check
    def undo_restores_the_scene_after_an_approximation():
        assert_finished(approximate)
        assert changed and restored


def registered() -> dict:
    return {
        "scene_property": hasattr(bpy.types.Scene, "ib_settings"),
        "operators": [hasattr(bpy.types, c) for c in ("OBJECT_OT_ib_compute_basis", "OBJECT_OT_ib_transfer_groups")],
        "panel": hasattr(bpy.types, "VIEW3D_PT_ib_main"),
        "load_handlers": sum(getattr(h, "__name__", "") == "clear_on_load" for h in bpy.app.handlers.load_post),
    }


def scenario_reload(check: Checks) -> None:
    on = {"scene_property": True, "operators": [True, True], "panel": True, "load_handlers": 1}
    off = {"scene_property": False, "operators": [False, False], "panel": False, "load_handlers": 0}
    enable()
    enabled = registered()
    bpy.ops.preferences.addon_disable(module=MODULE)
    disabled = registered()
    enable()
    enabled_again = registered()
    module = sys.modules[MODULE]
    operator_class = bpy.types.OBJECT_OT_ib_transfer_groups
    module.unregister()
    import importlib

    importlib.reload(module)
    module.register()
    reloaded = registered()

    @check
    def disable_enable_and_reload_register_cleanly():
        assert enabled == on, enabled
        assert disabled == off, disabled
        assert enabled_again == on, enabled_again
        assert reloaded == on, reloaded
        assert bpy.types.OBJECT_OT_ib_transfer_groups is not operator_class  # new classes

    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    scenes.select(source, target)
    after_reload = call(bpy.ops.object.ib_transfer_groups)

    @check
    def a_transfer_runs_after_the_reload():
        assert_finished(after_reload)
