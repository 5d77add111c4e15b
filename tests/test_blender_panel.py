"""The artist's panel with the installed extension in real ``bpy``: redo, two levels, presets, batches,
menus and Weight Paint, the trust preview, mix and mask (scenario ``panel``)."""

import pytest

from blender_harness import installed_extension, run_scenario

GROUPS = ["band", "bottom", "side", "top"]


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    installed = installed_extension(tmp_path_factory.getbasetemp())
    return run_scenario(installed.resources, "panel", str(tmp_path_factory.mktemp("panel") / "library.blend"))


# Redo.


def test_the_operator_mirrors_every_setting_and_does_not_save_its_own(out):
    redo = out["redo"]
    assert len(redo["mirrored"]) > 30 and redo["missing_on_operator"] == []
    assert redo["skip_save"] == []  # a call without properties takes the scene's, not the last call's


def test_a_call_takes_the_scenes_settings_and_the_scene_remembers_the_call(out):
    redo = out["redo"]
    assert redo["from_scene"]["result"] == ["FINISHED"] and redo["from_scene_values"] == [0.0, 1.0]  # scene: Hard
    assert redo["given"]["result"] == ["FINISHED"]
    assert redo["scene_after_given"] == ["_given", "SOFT", 0.5]
    assert redo["again"]["result"] == ["FINISHED"] and redo["again_values"] == [0.0, 1.0]


def test_a_failed_run_leaves_the_scene_and_its_settings(out):
    redo = out["redo"]
    assert redo["failed"]["result"] == ["CANCELLED"] and redo["failed"]["unchanged"]
    assert redo["settings_after_failure"]


def test_adjusting_the_last_run_replaces_its_result(out):
    redo = out["redo"]["redo"]
    assert redo["results"] == [["FINISHED"], ["FINISHED"]]
    assert redo["hard_values"] == [0.0, 1.0] and redo["scene_weight_mode"] == "HARD"


# Two levels.


def test_basis_and_advanced_start_closed_under_the_main_panel(out):
    levels = out["levels"]
    assert levels["closed"]["VIEW3D_PT_ib_basis"] == ["DEFAULT_CLOSED"]
    assert levels["closed"]["VIEW3D_PT_ib_advanced"] == ["DEFAULT_CLOSED"]
    assert levels["closed"]["VIEW3D_PT_ib_main"] == []
    assert levels["parents"]["VIEW3D_PT_ib_groups"] == levels["parents"]["VIEW3D_PT_ib_map"] == "VIEW3D_PT_ib_advanced"
    assert levels["parents"]["VIEW3D_PT_ib_skin"] == "VIEW3D_PT_ib_advanced"


def test_the_main_panel_holds_the_artists_choices_only(out):
    levels = out["levels"]
    assert levels["main_props"] == [
        "collection", "group_selection", "landmark_name", "map_mode", "preset", "source_object", "use_landmarks",
    ]
    assert levels["main_operators"] == ["object.ib_mark_landmark", "object.ib_transfer_groups"]
    for name in ("taus", "gamma", "sample_ratio", "k_source", "k_target", "coefficients", "rho", "seed", "max_samples"):
        assert name in levels["basis_props"], name
    assert levels["unknown"] == []
    for name in ("mix_mode", "mix_factor", "mask_group", "keep_names", "normalize", "limit_total", "clean", "stop_on_failure",
                 "partition", "deform_only", "copy_armature", "surface_distance", "surface_angle", "smoothing"):
        assert name in levels["drawn_anywhere"], name


def test_labels_and_tooltips_are_plain_language(out):
    assert out["levels"]["jargon"] == []
    assert not any("basis of" in line for line in out["levels"]["report_lines"])


def test_the_redo_panel_draws_the_operators_properties(out):
    levels = out["levels"]
    assert levels["redo_unknown"] == []
    for name in ("preset", "source", "collection", "map_mode", "mix_mode", "weight_mode", "keep_names"):
        assert name in levels["redo_drawn"], name


# Presets.


def test_each_preset_sets_its_values_and_an_edit_makes_it_custom(out):
    presets = out["presets"]
    assert set(presets["preset_items"]) == {"FROM_SELECTION", "CUSTOM", "SAME_MESH", "REMESHED", "OTHER_BODY", "CLOTHING",
                                            "SEGMENTS"}
    assert all(len(text) > 30 for key, text in presets["preset_items"].items() if key != "CUSTOM")
    assert all(presets["preset_applied"].values()), presets["preset_applied"]
    assert presets["edited_preset"] == "CUSTOM"


def test_a_rigging_preset_keeps_names_replaces_groups_and_finishes_skin_weights(out):
    presets = out["presets"]
    assert presets["rig"]["result"] == ["FINISHED"], presets["rig"]["error"]
    rig = presets["rig_result"]
    assert rig["map"] == "spatial"  # another topology: the method ran, no identity copy
    assert rig["groups"] == GROUPS  # the source's names, the old 'top' replaced rather than doubled
    assert rig["top_changed"] > 0.5
    assert rig["row_sums"] == [1.0]  # normalized on every vertex
    assert rig["smallest"] > 0
    assert "IB Weights" in rig["colors"]
    assert rig["active"] == rig["render"] == "Paint"  # the asset's own colors stay
    assert presets["rig_rerun"]["result"] == ["FINISHED"] and presets["rig_rerun_groups"] == GROUPS
    limited = presets["rig_rerun_limited"]
    assert limited["most_per_vertex"] <= 2 and limited["row_sums"] == [1.0]


def test_the_segments_preset_shows_its_colors_at_once(out):
    presets = out["presets"]
    assert presets["segments"]["result"] == ["FINISHED"]
    colors = presets["segments_colors"]
    assert colors["active"] == colors["render"] == "IB Segments"
    assert colors["viewports"] and set(colors["viewports"]) == {"VERTEX"}


def test_a_rerun_replaces_the_color_attribute_it_wrote_but_not_another(out):
    presets = out["presets"]
    assert presets["own_color_first"]["result"] == ["FINISHED"]
    assert presets["own_color_rerun"]["result"] == ["FINISHED"], presets["own_color_rerun"]["error"]
    foreign = presets["foreign_color"]
    assert foreign["result"] == ["CANCELLED"] and foreign["unchanged"] and "already has an attribute" in foreign["error"]


# Batches.


def test_a_failing_target_is_reported_and_skipped_while_the_others_are_done(out):
    batches = out["batches"]
    batch = batches["batch"]
    assert batch["result"] == ["FINISHED"], batch["error"]
    assert batches["batch_groups"] == {"Target": [g + "_b" for g in GROUPS], "Target2": [g + "_b" for g in GROUPS]}
    assert batches["batch_failed_unchanged"]
    outcomes = batch["report"]["details"]["outcomes"]
    assert outcomes["Target"] == outcomes["Target2"] == "done"
    assert outcomes["Taken"].startswith("skipped") and "already has the vertex group(s) 'top_b'" in outcomes["Taken"]
    assert outcomes["Tiny"].startswith("skipped") and "must be smaller than" in outcomes["Tiny"]
    messages = batch["report"]["messages"]
    for name in ("Target", "Target2", "Taken", "Tiny"):
        assert any(f"'{name}'" in line for line in messages), name
    assert "Transferred to 2 of 4 targets" in messages[-1]
    panel = {row["target"]: row["status"] for row in batches["last_transfer"]["targets"]}
    assert panel == {"Target": "done", "Target2": "done", "Taken": "skipped", "Tiny": "skipped"}


def test_stop_at_first_failure_cancels_and_changes_nothing(out):
    stop = out["batches"]["stop"]
    assert stop["result"] == ["CANCELLED"] and stop["unchanged"]
    all_failed = out["batches"]["all_failed"]
    assert all_failed["result"] == ["CANCELLED"] and all_failed["unchanged"]
    assert "no target could be done" in all_failed["error"]


def test_a_collection_gives_the_targets(out):
    batches = out["batches"]
    assert batches["collection"]["result"] == ["FINISHED"], batches["collection"]["error"]
    assert batches["collection_groups"] == [g + "_col" for g in GROUPS]


# Menus, Weight Paint, the Source field.


def test_the_operator_is_in_the_link_transfer_and_weights_menus(out):
    menus = out["menus"]["menus"]
    assert menus["VIEW3D_MT_make_links"]["label"] == "Link/Transfer Data"
    assert menus["VIEW3D_MT_paint_weight"]["label"] == "Weights"
    for menu in menus.values():
        assert menu["appended"] and "object.ib_transfer_groups" in menu["operators"]


def test_weight_paint_sends_the_selected_meshs_groups_to_the_active_one(out):
    menus = out["menus"]
    assert menus["weight_paint"]["result"] == ["FINISHED"], menus["weight_paint"]["error"]
    assert menus["weight_paint_mode"] == "WEIGHT_PAINT"
    assert menus["weight_paint_groups"] == [g + "_wp" for g in GROUPS] and menus["weight_paint_source_groups"] == []
    refused = menus["weight_paint_no_source"]
    assert refused["result"] == ["CANCELLED"] and refused["unchanged"] and "Weight Paint" in refused["error"]


def test_the_source_field_names_the_source(out):
    menus = out["menus"]
    assert menus["source_field"]["result"] == ["FINISHED"], menus["source_field"]["error"]
    assert menus["source_field_groups"] == [g + "_field" for g in GROUPS]


# Preview and diagnosis.


def test_the_panel_shows_what_automatic_chose_and_why_and_the_maps_figures(out):
    auto = out["preview"]["auto_summary"]["targets"][0]
    assert auto["status"] == "done" and auto["map_mode"] == "spatial" and auto["why"] == "the surfaces overlap"
    intrinsic = out["preview"]["intrinsic_summary"]["targets"][0]
    assert intrinsic["map_mode"] == "intrinsic" and intrinsic["why"] == ""
    for key in ("coverage", "stretch", "trusted", "received"):
        assert intrinsic[key] is not None, key
    assert 0 < intrinsic["trusted"] < 1 and intrinsic["warnings"]
    panel = out["preview"]["result_panel"]
    assert panel["poll"] and panel["unknown"] == []


def test_the_trust_preview_is_a_color_attribute_that_does_not_take_the_active_color(out):
    preview = out["preview"]
    trust = preview["trust"]
    assert trust["domain"] == "POINT" and trust["active_after_run"] == "Own"
    assert trust["red_is_one_minus_green"] < 1e-6 and 0.0 <= trust["range"][0] < trust["range"][1] <= 1.0
    assert preview["show"]["result"] == ["FINISHED"] and preview["shown"] == "IB Map Trust"
    assert preview["clear"]["result"] == ["FINISHED"] and preview["after_clear"] == ["Own", ["IB Segments", "Own"]]


def test_select_untrusted_vertices_selects_them_in_edit_mode(out):
    preview = out["preview"]
    for threshold in ("0.999", "0.5"):
        assert preview[f"select_{threshold}"]["result"] == ["FINISHED"]
        assert preview[f"select_{threshold}_mode"] == "EDIT"
        assert preview[f"select_{threshold}_matches"]
    assert 0 < preview["select_0.5_count"] < preview["select_0.999_count"]
    refused = preview["select_without_trust"]
    assert refused["result"] == ["CANCELLED"] and refused["unchanged"]


# Mix and mask.


@pytest.mark.parametrize("case", ["REPLACE_1.0", "MULTIPLY_1.0", "ADD_0.5", "BLEND_0.25", "MULTIPLY_0.5"])
def test_mix_modes_combine_with_the_targets_weights(out, case):
    mixed = out["mix_and_mask"]["mix"][case]
    assert mixed["result"] == ["FINISHED"]
    assert mixed["error"] < 1e-5  # float32 in Blender
    assert mixed["changed"] > 0.01


def test_the_mask_limits_which_target_vertices_receive_weights(out):
    mix = out["mix_and_mask"]
    assert mix["mask"]["result"] == ["FINISHED"]
    assert mix["mask_inside_error"] < 1e-5 and mix["mask_outside_error"] < 1e-5
    missing = mix["mask_missing"]
    assert missing["result"] == ["CANCELLED"] and missing["unchanged"] and "Only Group" in missing["error"]


def test_a_locked_output_group_is_left_as_it_was_and_named(out):
    mix = out["mix_and_mask"]
    assert mix["locked"]["result"] == ["FINISHED"], mix["locked"]["error"]
    assert mix["locked_top"] == 0.0 and mix["locked_band_error"] < 1e-5
    assert "top_l" not in mix["locked_recorded"] and "band_l" in mix["locked_recorded"]
    messages = mix["locked"]["report"]["messages"]
    assert any(line.startswith("Warning (Target): the locked group(s) 'top_l' were left as they were") for line in messages)
    assert mix["locked"]["report"]["details"]["targets"]["Target"]["locked"]["left"] == ["top_l"]
    refused = mix["all_locked"]
    assert refused["result"] == ["CANCELLED"] and refused["unchanged"] and "are locked" in refused["error"]


# The first run: From Selection.


def test_the_first_run_names_results_with_the_suffix_only_for_a_source_without_an_armature(out):
    first = out["first_run"]
    assert first["default_preset"] == "FROM_SELECTION"
    assert first["unrigged"]["result"] == ["FINISHED"], first["unrigged"]["error"]
    assert first["unrigged_groups"] == sorted(g + "_ib" for g in GROUPS)
    assert first["unrigged_settings"] == ["FROM_SELECTION", False, False]


def test_the_first_run_from_a_rigged_source_gives_skin_weights_the_armature_finds(out):
    first = out["first_run"]
    assert first["rigged"]["result"] == ["FINISHED"], first["rigged"]["error"]
    rigged = first["rigged_result"]
    assert rigged["map"] == "spatial"  # another topology: the method ran
    assert rigged["groups"] == sorted(GROUPS)  # the bones' names, no suffix
    assert rigged["sum_error"] < 1e-6 and rigged["most_per_vertex"] <= 4
    assert rigged["armature"] == ["SphereRig"] and rigged["active_color"] == "Paint"
    assert rigged["scene"] == ["FROM_SELECTION", True, False, True]


def test_a_rerun_replaces_existing_groups_only_when_asked(out):
    first = out["first_run"]
    rerun = first["rerun"]
    assert rerun["result"] == ["CANCELLED"] and rerun["unchanged"]
    assert "already has the vertex group(s) 'top', 'bottom', 'side', 'band'" in rerun["error"] and "enable Replace Existing" in rerun["error"]
    assert first["rerun_replacing"]["result"] == ["FINISHED"], first["rerun_replacing"]["error"]
    assert first["rerun_replacing_groups"] == sorted(GROUPS)
    assert first["preset_after_given"] == "CUSTOM"


def test_picking_from_selection_sets_the_rigging_values_and_the_panel_says_why(out):
    first = out["first_run"]
    assert first["picked"] == [True, True, True, False]
    assert first["main_unknown"] == []
    assert "Skin weights: SphereRig deforms Source, names kept" in first["main_labels"]
