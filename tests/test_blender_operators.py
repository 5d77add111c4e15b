"""Every operator through ``bpy.ops`` on generated scenes, with the installed extension.

Each scenario acts and asserts in Blender (tests/blender_scenarios/); a test here names one of its checks."""

import pytest

from blender_harness import check_passed, installed_extension, run_scenario

OPERATOR_CHECKS = [
    "the_bundled_scipy_wheel_is_imported",
    "defaults_follow_the_paper",
    "compute_basis_reports_sizes_and_caches",
    "transfer_writes_groups_and_the_segment_colors",
    "existing_groups_are_replaced_only_when_asked",
    "hard_and_partition_weights",
    "output_rules_copy_through_the_identity_or_follow_the_paper",
    "group_selection_by_filter_and_list",
    "a_map_mode_the_core_lacks_is_reported",
    "evaluated_mesh_only_when_modifiers_keep_the_vertices",
    "approximate_reports_each_groups_error",
    "operator_results_equal_the_cores_on_the_same_arrays",
    "clear_cache_reports_the_meshes_it_dropped",
    "invoking_in_background_runs_synchronously",
    "transferred_groups_are_inputs_but_approximations_are_not",
    "worker_jobs_finish_and_cancel",
    "ui_runs_on_a_worker_thread_and_writes_on_the_main_thread",
    "esc_cancels_the_ui_run_without_applying",
]

UNDO_CHECKS = [
    "transfer_and_approximate_register_undo_steps",
    "undo_restores_the_scene_after_a_transfer_and_redo_reapplies",
    "undo_restores_the_scene_after_an_approximation",
]

#: Bad input: each is refused with a message naming the problem, the scene left as it was.
FAILURE_CHECKS = [
    "a_source_that_is_not_a_mesh",
    "an_approximation_of_an_object_that_is_not_a_mesh",
    "a_target_that_is_not_a_mesh",
    "a_basis_of_an_object_that_is_not_a_mesh",
    "a_source_without_vertex_groups",
    "no_target_selected",
    "a_target_without_faces",
    "an_approximation_without_faces",
    "the_linked_target_really_is_linked",
    "a_linked_target",
    "a_transfer_in_edit_mode",
    "an_approximation_in_edit_mode",
    "k_larger_than_the_mesh",
    "gamma_of_one",
    "a_sample_ratio_of_zero",
    "a_tau_of_zero",
    "an_output_name_too_long",
    "the_identity_map_between_vertex_counts_that_differ",
    "a_color_name_taken_by_another_attribute",
    "a_color_name_that_is_an_output",
    "a_color_name_that_is_a_group",
    "a_color_name_too_long",
    "a_color_name_too_long_in_an_approximation",
    "a_landmark_in_the_group_list",
    "a_locked_output_group",
    "two_landmarks_on_one_vertex",
    "results_are_not_written_to_another_object_given_the_targets_name",
    "a_target_sharing_the_sources_mesh",
]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    return installed_extension(tmp_path_factory.getbasetemp())


@pytest.fixture(scope="module")
def operators(installed):
    return run_scenario(installed.resources, "operators")


@pytest.fixture(scope="module")
def undo(installed):
    return run_scenario(installed.resources, "undo")


@pytest.fixture(scope="module")
def failures(installed, tmp_path_factory):
    return run_scenario(installed.resources, "failures", str(tmp_path_factory.mktemp("library") / "library.blend"))


@pytest.mark.parametrize("check", OPERATOR_CHECKS)
def test_operators(operators, check):
    check_passed(operators, check)


@pytest.mark.parametrize("check", UNDO_CHECKS)
def test_undo(undo, check):
    check_passed(undo, check)


@pytest.mark.parametrize("check", FAILURE_CHECKS)
def test_bad_input_is_refused_and_changes_nothing(failures, check):
    check_passed(failures, check)


@pytest.mark.parametrize("fixture, checks", [
    ("operators", OPERATOR_CHECKS), ("undo", UNDO_CHECKS), ("failures", FAILURE_CHECKS),
])
def test_every_check_of_the_scenario_is_named_here(request, fixture, checks):
    assert sorted(request.getfixturevalue(fixture)["checks"]) == sorted(checks)
