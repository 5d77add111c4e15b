"""Blender scenarios of landmarks, batches, warnings and meshes in pieces, with the installed extension.

Each scenario acts and asserts in Blender (tests/blender_scenarios/); a test here names one of its checks."""

import pytest

from blender_harness import check_passed, installed_extension, run_scenario

CHECKS = {
    "landmarks": [
        "mark_landmark_writes_a_one_vertex_group_in_object_and_edit_mode",
        "a_landmark_with_no_vertex_selected",
        "a_landmark_with_two_vertices_selected",
        "a_landmark_on_a_vertex_taken",
        "a_landmark_without_a_name",
        "a_landmark_name_too_long",
        "a_locked_landmark_group",
        "a_landmark_on_an_object_that_is_not_a_mesh",
        "a_landmark_on_linked_data",
        "marked_landmarks_pair_the_meshes_in_a_transfer",
        "automatic_landmarks_are_the_stars_six_arm_tips_unless_off",
        "both_directions_keep_the_inverse_only_when_clearly_better",
        "refine_by_position_reaches_the_core",
        "swap_sides_reaches_the_core",
        "undo_removes_a_new_landmark_group",
    ],
    "batch": [
        "a_bad_target_found_while_reading_is_named_and_skipped",
        "a_bad_target_found_in_the_computation_is_named_and_skipped",
        "esc_cancels_a_real_transfer_and_leaves_the_scene_as_it_was",
        "a_real_transfer_runs_on_a_worker_and_writes_on_the_main_thread",
    ],
    "warnings": [
        "a_spatial_map_between_surfaces_apart_is_reported_as_likely_wrong",
        "a_group_that_comes_out_empty_is_named",
        "a_collapsed_map_is_reported",
        "a_torn_map_is_reported",
        "a_loose_garment_taken_for_another_body_is_reported",
        "a_mirrored_map_is_reported_naming_swap_sides",
        "swap_sides_undoes_the_mirrored_map",
    ],
    "pieces": [
        "small_pieces_are_atoms_of_the_basis",
        "a_beads_group_crosses_as_one_atom_with_the_papers_rule",
        "a_beads_group_crosses_by_the_automatic_map_to_a_copy_with_fewer_beads",
    ],
    "human": [
        "human_body_parts_reach_a_posed_copy",
        "the_segment_colors_show_each_part",
    ],
}

#: Scenarios whose command line takes a path for a library file.
WITH_LIBRARY = {"landmarks"}

RESULTS: dict = {}


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    """The result of a scenario by name, run once."""
    installed = installed_extension(tmp_path_factory.getbasetemp())

    def result(name: str) -> dict:
        if name not in RESULTS:
            args = [str(tmp_path_factory.mktemp(name) / "library.blend")] if name in WITH_LIBRARY else []
            try:
                RESULTS[name] = run_scenario(installed.resources, name, *args)
            except AssertionError as error:  # a scenario that failed whole fails each of its tests, run once
                RESULTS[name] = error
        if isinstance(RESULTS[name], AssertionError):
            raise RESULTS[name]
        return RESULTS[name]

    return result


@pytest.mark.parametrize("name, check", [(name, check) for name, checks in CHECKS.items() for check in checks])
def test_scenario(scenario, name, check):
    check_passed(scenario(name), check)


@pytest.mark.parametrize("name", sorted(CHECKS))
def test_every_check_of_the_scenario_is_named_here(scenario, name):
    assert sorted(scenario(name)["checks"]) == sorted(CHECKS[name])
