"""The artist's panel with the installed extension in real ``bpy``: redo, two levels, presets, batches,
menus and Weight Paint, the trust preview, mix and mask, locked groups and the first run.

The scenario ``panel`` (tests/blender_scenarios/panel.py) acts and asserts in Blender; a test here names
one of its checks."""

import pytest

from blender_harness import check_passed, installed_extension, run_scenario

CHECKS = [
    "every_part_ran_to_its_end",
    "the_operator_mirrors_every_setting_and_does_not_save_its_own",
    "a_call_takes_the_scenes_settings_and_the_scene_remembers_the_call",
    "a_failed_run_leaves_the_scene_and_its_settings",
    "adjusting_the_last_run_replaces_its_result",
    "basis_and_advanced_start_closed_under_the_main_panel",
    "the_main_panel_holds_the_artists_choices_only",
    "labels_and_tooltips_are_plain_language",
    "the_redo_panel_draws_the_operators_properties",
    "each_preset_sets_its_values_and_an_edit_makes_it_custom",
    "a_rigging_preset_keeps_names_replaces_groups_and_finishes_skin_weights",
    "the_segments_preset_shows_its_colors_at_once",
    "a_rerun_replaces_the_color_attribute_it_wrote_but_not_another",
    "a_failing_target_is_reported_and_skipped_while_the_others_are_done",
    "stop_at_first_failure_cancels_and_changes_nothing",
    "a_collection_gives_the_targets",
    "the_operator_is_in_the_link_transfer_and_weights_menus",
    "weight_paint_sends_the_selected_meshs_groups_to_the_active_one",
    "the_source_field_names_the_source",
    "the_panel_shows_what_automatic_chose_and_why_and_the_maps_figures",
    "the_trust_preview_is_a_color_attribute_that_does_not_take_the_active_color",
    "select_untrusted_vertices_selects_them_in_edit_mode",
    "the_mask_limits_which_target_vertices_receive_weights",
    "a_locked_output_group_is_left_as_it_was_and_named",
    "the_first_run_names_results_with_the_suffix_only_for_a_source_without_an_armature",
    "the_first_run_from_a_rigged_source_gives_skin_weights_the_armature_finds",
    "a_rerun_replaces_existing_groups_only_when_asked",
    "picking_from_selection_sets_the_rigging_values_and_the_panel_says_why",
    "mix_modes_combine_with_the_targets_weights[REPLACE_1.0]",
    "mix_modes_combine_with_the_targets_weights[MULTIPLY_1.0]",
    "mix_modes_combine_with_the_targets_weights[ADD_0.5]",
    "mix_modes_combine_with_the_targets_weights[BLEND_0.25]",
    "mix_modes_combine_with_the_targets_weights[MULTIPLY_0.5]",
]


@pytest.fixture(scope="module")
def panel(tmp_path_factory):
    installed = installed_extension(tmp_path_factory.getbasetemp())
    return run_scenario(installed.resources, "panel", str(tmp_path_factory.mktemp("panel") / "library.blend"))


@pytest.mark.parametrize("check", CHECKS)
def test_panel(panel, check):
    check_passed(panel, check)


def test_every_check_of_the_panel_is_named_here(panel):
    assert sorted(panel["checks"]) == sorted(CHECKS)
