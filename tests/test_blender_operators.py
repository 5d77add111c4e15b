"""Every operator through ``bpy.ops`` on generated scenes, with the installed extension."""

import numpy as np
import pytest

from blender_harness import installed_extension, run_scenario
from ib_addon.correspondence.directions import DIRECTION_MARGIN

GROUPS = ["top", "bottom", "side", "band"]
OUTPUTS = [g + "_ib" for g in GROUPS]


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    return installed_extension(tmp_path_factory.getbasetemp())


@pytest.fixture(scope="module")
def run(installed):
    return run_scenario(installed.resources, "operators")


@pytest.fixture(scope="module")
def failures(installed, tmp_path_factory):
    library = tmp_path_factory.mktemp("library") / "library.blend"
    return run_scenario(installed.resources, "failures", str(library))


def bundled_wheel_version(name: str) -> str:
    """The version of the wheel ``name`` that blender_manifest.toml bundles for this Python (one for every platform)."""
    import sys
    import tomllib
    from pathlib import Path

    manifest = tomllib.loads((Path(__file__).resolve().parents[1] / "blender_manifest.toml").read_text())
    tags = {f"cp{sys.version_info.major}{sys.version_info.minor}", "py3"}
    versions = {
        Path(wheel).name.split("-")[1] for wheel in manifest["wheels"]
        if Path(wheel).name.startswith(name + "-") and Path(wheel).name.split("-")[2] in tags
    }
    assert len(versions) == 1, versions
    return versions.pop()


def test_the_bundled_scipy_wheel_is_imported(run, installed):
    version, path = run["scipy"]
    assert version == bundled_wheel_version("scipy")
    assert path.startswith(str(installed.resources))


def test_defaults_follow_the_paper(run):
    d = run["defaults"]
    assert d["taus"] == 0  # empty list: the paper's 0.001, 0.005, 0.01
    assert d["gamma"] == pytest.approx(0.75)
    assert (d["suffix"], d["replace"], d["weight_mode"], d["color"]) == ("_ib", False, "SOFT", True)
    assert (d["mesh_source"], d["coefficients"], d["group_selection"]) == ("BASE", "SPARSE", "ALL")
    assert d["map_mode"] == "AUTO"
    assert d["output_rule"] == "HYBRID"
    assert d["automatic_landmarks"] == "AUTO" and d["both_directions"] == "AUTO" and d["proxy"] == "AUTO"
    assert d["swap_sides"] is False


def test_output_rules_copy_through_the_identity_or_follow_the_paper(run):
    rules = run["rules"]
    assert rules["hybrid_difference"] < 1e-6  # same topology: the groups themselves (float32 in Blender)
    assert rules["ib_result"] == ["FINISHED"]
    assert rules["ib_difference"] > 0.05 and rules["ib_correlation"] > 0.8  # eq. 13: an approximation


def test_compute_basis_reports_sizes_and_caches(run):
    first, again = run["basis"], run["basis_again"]
    assert first["result"] == ["FINISHED"]
    meshes = first["report"]["details"]["meshes"]
    assert [m["object"] for m in meshes] == ["Source", "Target"]
    assert all(m["vertices"] == 642 and m["basis_size"] == 3 * 64 and not m["cached"] for m in meshes)
    assert "642 vertices, basis of 192 functions" in first["report"]["messages"][0]
    assert all(m["cached"] for m in again["report"]["details"]["meshes"])
    # a parameter of the basis changed: both rebuilt; one target vertex moved: only the target
    assert [m["cached"] for m in run["basis_new_gamma"]["report"]["details"]["meshes"]] == [False, False]
    assert [m["cached"] for m in run["basis_moved_vertex"]["report"]["details"]["meshes"]] == [True, False]


def test_transfer_writes_groups_and_the_segment_colors(run):
    assert run["transfer"]["result"] == ["FINISHED"]
    assert run["source_after_transfer"] == GROUPS + ["landmark_north", "landmark_south"]
    for name, target in run["targets"].items():
        assert target["groups"] == ["landmark_north", "landmark_south"] + OUTPUTS, name
        for output in OUTPUTS:
            w = target["weights"][output]
            assert 0.0 <= w["min"] and w["max"] <= 1.0 and w["sum"] > 10
        # same topology, identity map: the transferred groups follow the source's
        assert min(target["correlation"].values()) > 0.8, target["correlation"]
        colors = target["colors"]
        assert (colors["domain"], colors["data_type"], colors["count"]) == ("POINT", "FLOAT_COLOR", 642)
        assert colors["active"] == colors["render"] == "IB Segments"
        assert colors["max_difference"] < 1e-5 and colors["distinct_group_colors"] == 4
        assert colors["alpha_min"] == 1.0


def test_existing_groups_are_replaced_only_when_asked(run):
    again = run["transfer_again"]
    assert again["result"] == ["CANCELLED"] and again["unchanged"]
    assert "already has the vertex group" in again["error"] and "Replace Existing" in again["error"]
    assert run["transfer_replace"]["result"] == ["FINISHED"]
    assert run["replace_groups"] == ["landmark_north", "landmark_south"] + OUTPUTS  # replaced, not duplicated
    assert run["replace_same_weights"]  # same input, same output


def test_hard_and_partition_weights(run):
    assert run["hard"]["result"] == ["FINISHED"] and run["hard"]["values"] == [0.0, 1.0]
    part = run["partition"]
    assert part["result"] == ["FINISHED"] and part["values"] == [0.0, 1.0]
    assert part["max_row_sum"] == 1.0 and part["covered"] > 0.9


def test_group_selection_by_filter_and_list(run):
    assert run["filter"]["result"] == ["FINISHED"] and run["filter_groups"] == ["band_f", "bottom_f"]
    assert run["list"]["result"] == ["FINISHED"] and run["list_groups"] == ["side_l"]


def test_a_map_mode_the_core_lacks_is_reported(run):
    assert "spatial" in run["core_map_modes"] and run["spatial"]["result"] == ["FINISHED"]
    missing = run["spatial_missing"]  # the same run with spatial taken out of the core's modes
    assert missing["result"] == ["CANCELLED"] and missing["unchanged"]
    assert "unknown map mode 'spatial'" in missing["error"], missing["error"]


def test_evaluated_mesh_only_when_modifiers_keep_the_vertices(run):
    subsurf = run["evaluated_subsurf"]
    assert subsurf["result"] == ["CANCELLED"] and subsurf["unchanged"]
    assert "vertices after modifiers" in subsurf["error"]
    bent = run["evaluated_twist"]  # a Bend modifier: same vertices, other shape
    assert bent["result"] == ["FINISHED"], bent["error"]
    assert bent["report"]["details"]["targets"]["Target"]["map"]["mode"] == "intrinsic"
    assert run["base_intrinsic"]["result"] == ["FINISHED"]
    assert run["evaluated_groups"] == sorted(g + "_eval" for g in GROUPS)
    # the paper's rule through an intrinsic map of the bent mesh gives another result than on the base mesh
    assert run["evaluated_against_base"] > 0.05


def test_approximate_reports_each_groups_error(run):
    approx = run["approximate"]
    assert approx["result"] == ["FINISHED"]
    groups = approx["report"]["details"]["report"]["groups"]
    assert sorted(groups) == sorted(GROUPS)
    for name in GROUPS:
        error = groups[name]["approximation_error"]
        assert 0.0 < error < 0.3
        assert any(line.startswith(f"{name}_ib: error {error:.4f}") for line in approx["report"]["messages"])
        assert run["approximate_correlation"][name] > 0.8
        w = run["approximate_weights"][name + "_ib"]
        assert 0.0 <= w["min"] and w["max"] <= 1.0
    assert run["approximate_colors"]["active"] == "IB Segments"


def test_operator_results_equal_the_cores_on_the_same_arrays(run):
    report = run["approximate"]["report"]["details"]["report"]
    reference = run["approximate_reference"]
    assert report["parameters"] == reference["parameters"]  # typed values, not float32 round-offs
    assert report["parameters"]["taus"] == [0.001, 0.005, 0.01] and report["parameters"]["gamma"] == 0.7
    for name in GROUPS:
        assert report["groups"][name]["approximation_error"] == reference["errors"][name]


def test_clear_cache_reports_the_meshes_it_dropped(run):
    report = run["clear_cache"]["report"]
    assert report["details"]["meshes"] == 3  # Source, Target, Target2


def test_invoking_in_background_runs_synchronously(run):
    assert run["invoke"]["result"] == ["FINISHED"]
    assert run["invoke_groups"] == sorted(g + "_inv" for g in GROUPS)


def test_transferred_groups_are_inputs_but_approximations_are_not(run):
    assert run["chain"]["result"] == ["FINISHED"]
    assert run["chain_groups"] == sorted(g + "_ib_chain" for g in GROUPS)
    refused = run["chain_from_approximations"]
    assert refused["result"] == ["CANCELLED"] and refused["unchanged"]
    assert "matches '*_ib'" in refused["error"]


def test_worker_jobs_finish_and_cancel(run):
    assert run["jobs"]["finished"] == [True, "done", True, pytest.approx(49 / 50)]
    assert run["jobs"]["cancelled"] == [True, None, "JobCancelled", True]


def test_ui_runs_on_a_worker_thread_and_writes_on_the_main_thread(run):
    done = run["jobs"]["modal"]["completed"]
    assert done["invoke"] == ["RUNNING_MODAL"] and done["busy_while_running"] and not done["busy_after"]
    assert done["result"] == ["FINISHED"] and done["last_report"] == "FINISHED"
    assert done["compute_on_worker"] and done["apply_on_main"]
    assert not done["poll_while_running"] and done["poll_after"]  # one run at a time
    assert done["calls"] == ["timer_add", "modal_handler", "progress_begin", "timer_remove", "progress_end"]
    assert done["progress_updates"] >= 2 and done["status_shown"] and done["status_cleared"]
    assert done["reports"] == [["INFO", "applied outcome"]]


def test_esc_cancels_the_ui_run_without_applying(run):
    cancelled = run["jobs"]["modal"]["cancelled"]
    assert cancelled["result"] == ["CANCELLED"] and cancelled["last_report"] == "CANCELLED"
    assert not cancelled["apply_on_main"]  # apply never ran
    assert cancelled["reports"][0][0] == "WARNING" and "cancelled" in cancelled["reports"][0][1]
    assert cancelled["calls"][-2:] == ["timer_remove", "progress_end"] and not cancelled["busy_after"]


FAILURES = {
    "non_mesh_source": "is not a mesh",
    "non_mesh_approximate": "is not a mesh",
    "non_mesh_target": "is not a mesh",
    "non_mesh_basis": "is not a mesh",
    "no_source_groups": "has no vertex groups",
    "no_targets": "select the target mesh",
    "no_faces_target": "has no faces",
    "no_faces_approximate": "has no faces",
    "linked_target": "linked library data",
    "edit_mode": "Edit Mode",
    "edit_mode_approximate": "Edit Mode",
    "k_too_large": "must be smaller than",
    "gamma_one": "gamma must lie in (0, 1)",
    "sample_ratio_zero": "sample ratio must lie in (0, 1]",
    "tau_zero": "every tau must be a finite number > 0",
    "name_too_long": "longer than Blender allows",
    "identity_count_mismatch": "same vertex count",
    "attribute_not_color": "not a color attribute",
    "shared_mesh": "shares its mesh data",
    "color_name_is_an_output": "also the name of a vertex group",
    "color_name_is_a_group": "also the name of a vertex group",
    "color_name_too_long": "longer than Blender allows",
    "color_name_too_long_approximate": "longer than Blender allows",
    "landmark_in_list": "is a landmark group",
    "locked_output": "'top_ib' of 'Target' are locked",
    "landmarks_on_one_vertex": "mark the same target vertex 0",
}


@pytest.mark.parametrize("case", sorted(FAILURES))
def test_bad_input_is_reported_and_changes_nothing(failures, case):
    out = failures[case]
    assert out["result"] == ["CANCELLED"]
    assert out["report"]["result"] == "CANCELLED"
    assert FAILURES[case] in out["error"], out["error"]
    assert out["unchanged"]


def test_the_linked_target_really_is_linked(failures):
    assert failures["linked_is_linked"]


def test_results_are_not_written_to_another_object_given_the_targets_name(failures):
    assert "renamed during the computation" in failures["impostor"]


def test_undo_restores_the_scene_and_redo_reapplies(installed):
    out = run_scenario(installed.resources, "undo")
    for flags in out["undo_flags"].values():
        assert "UNDO" in flags
    assert out["transfer"]["result"] == ["FINISHED"] and out["changed"]
    assert out["target_groups_after"] == ["landmark_north", "landmark_south"] + OUTPUTS
    assert out["target_groups_undone"] == ["landmark_north", "landmark_south"]
    assert out["undone_equals_before"] and out["redone_equals_after"]
    assert out["approximate"]["result"] == ["FINISHED"]
    assert out["approximate_changed"] and out["approximate_undone"]


def test_human_body_parts_reach_a_posed_copy(installed):
    out = run_scenario(installed.resources, "human")
    assert out["transfer"]["result"] == ["FINISHED"], out["transfer"]["error"]
    assert out["transfer"]["report"]["details"]["targets"]["Posed"]["map"]["mode"] == "intrinsic"  # re-indexed: estimated
    assert out["accuracy"] > 0.95  # k = 30 on 13380 vertices, 19 parts (0.984 through the core)
    assert out["covered"] > 0.99
    colors = out["colors"]
    assert colors["count"] == 13380 and colors["distinct_group_colors"] == len(out["parts"]) >= 16
    assert colors["max_difference"] < 1e-5


@pytest.fixture(scope="module")
def landmarks(installed, tmp_path_factory):
    library = tmp_path_factory.mktemp("landmark_library") / "library.blend"
    return run_scenario(installed.resources, "landmarks", str(library))


def test_mark_landmark_writes_a_one_vertex_group_in_object_and_edit_mode(landmarks):
    assert "UNDO" in landmarks["flags"]
    first = landmarks["object_mode"]
    assert first["result"] == ["FINISHED"] and "mark the same name on the other mesh" in first["report"]["messages"][0]
    vertex = first["report"]["details"]["vertex"]
    assert landmarks["object_mode_group"] == [[vertex, 1.0]]
    edit = landmarks["edit_mode"]
    assert edit["result"] == ["FINISHED"] and edit["report"]["details"]["group"] == "landmark_tip"
    assert edit["report"]["details"]["also_on"] == ["Source"]
    assert landmarks["edit_mode_after"] == "EDIT"  # the mode is given back
    assert landmarks["edit_mode_group"] == [[vertex, 1.0]]  # the Edit Mode selection, not the stale one
    assert landmarks["again"]["result"] == ["FINISHED"] and landmarks["again_group"] == [[vertex + 2, 1.0]]
    assert landmarks["undo_mark"]["result"] == ["FINISHED"] and landmarks["undone"]


LANDMARK_FAILURES = {
    "none_selected": "select exactly one vertex of 'Target' for the landmark (0 are selected)",
    "two_selected": "(2 are selected)",
    "vertex_taken": "is already landmark 'landmark_north'",
    "empty_name": "give the landmark a name",
    "name_too_long": "longer than Blender allows",
    "locked": "is locked",
    "not_a_mesh": "Make a mesh active",
    "linked": "uses linked library data",
}


@pytest.mark.parametrize("case", sorted(LANDMARK_FAILURES))
def test_mark_landmark_refusals_change_nothing(landmarks, case):
    out = landmarks[case]
    assert out["result"] == ["CANCELLED"]
    assert LANDMARK_FAILURES[case] in out["error"], out["error"]
    assert out["unchanged"]


def test_marked_landmarks_pair_the_meshes_in_a_transfer(landmarks):
    out = landmarks["transfer"]
    assert out["result"] == ["FINISHED"], out["error"]
    report = out["report"]["details"]["targets"]["Target"]
    assert report["map"]["mode"] == "intrinsic" and report["map"]["landmarks"] == 3
    assert sorted(report["landmarks"]) == ["landmark_north", "landmark_south", "landmark_tip"]
    assert report["map"]["automatic_landmarks"] == 0  # given landmarks: no automatic ones
    for flag, count in (("AUTO", 6), ("OFF", 0)):  # a star's six arm tips, found by default
        out = landmarks[f"automatic_{flag}"]
        assert out["result"] == ["FINISHED"], out["error"]
        report = out["report"]["details"]["targets"]["Curled"]
        assert report["map"]["mode"] == "intrinsic" and report["map"]["automatic_landmarks"] == count
        assert ("6 automatic landmark(s)" in out["report"]["messages"][0]) == (flag == "AUTO")
        # estimated both ways by default, unless the placement settles the forward map; the inverse only if
        # clearly better
        direction = report["map"]["direction"]
        if "reverse" in direction:
            assert direction == {"chosen": "forward", "reverse": "skipped: the placement settles the forward map"}
        else:
            forward, reverse = direction["distortion"]["forward"], direction["distortion"]["reverse"]
            assert direction["chosen"] == ("reverse" if reverse < (1 - DIRECTION_MARGIN) * forward else "forward")
    one_way = landmarks["one_way"]
    assert one_way["result"] == ["FINISHED"], one_way["error"]
    assert "direction" not in one_way["report"]["details"]["targets"]["Curled"]["map"]
    swapped = landmarks["swapped"]  # Swap Sides reaches the core: the report says what it swapped
    assert swapped["result"] == ["FINISHED"], swapped["error"]
    assert "sides_swapped" in swapped["report"]["details"]["targets"]["Curled"]["map"]


def test_a_mesh_in_pieces_keeps_a_beads_group(installed):
    out = run_scenario(installed.resources, "pieces")
    n_body = out["n_body"]
    for case in ("identity", "auto"):
        assert out[case]["result"] == ["FINISHED"], out[case]
        assert "3 of them small pieces" in out[case]["report"]["messages"][0]
    identity = np.array(out["identity_bead"])  # the paper's rule: the bead is one atom, carried by the point map
    assert np.allclose(identity[n_body + 42 : n_body + 84], 1.0) and np.allclose(np.delete(identity, np.s_[n_body + 42 : n_body + 84]), 0.0)
    fewer = np.array(out["auto_bead"])  # the automatic (spatial) map to the copy without the third bead
    assert np.allclose(fewer[n_body + 42 : n_body + 84], 1.0) and fewer[:n_body].max() < 0.5


@pytest.fixture(scope="module")
def batch(installed):
    return run_scenario(installed.resources, "batch")


def assert_batch_rule(out: dict, suffix: str) -> None:
    """The rule for several targets with one bad: the bad target is reported and skipped, the others are done.

    (Stop at First Failure turns this into "refuse the run whole": tests/test_blender_panel.py.)
    """
    assert out["result"] == ["FINISHED"] and out["report"]["result"] == "FINISHED"
    assert out["good_groups"] == sorted(g + suffix for g in GROUPS)
    assert out["bad_unchanged"]


@pytest.mark.parametrize("case, message", [
    ("at_reading", "'Points' has no faces"),
    ("in_computation", "k (45) must be smaller than the target's vertex count (12)"),
])
def test_several_targets_with_one_bad_name_it_and_follow_the_batch_rule(batch, case, message):
    out = batch[f"bad_{case}"]
    bad = batch["batch_names"][case]
    outcomes = out["report"]["details"]["outcomes"]
    assert outcomes[batch["batch_names"]["good"]] == "done"
    assert outcomes[bad].startswith("skipped") and message in outcomes[bad], outcomes
    assert any(line.startswith(f"{bad!r} skipped: ") and message in line for line in out["report"]["messages"])
    assert_batch_rule(out, {"at_reading": "_reading", "in_computation": "_computation"}[case])


def test_a_spatial_map_between_surfaces_apart_finishes_with_a_warning(batch):
    out = batch["apart"]
    assert out["result"] == ["FINISHED"], out["error"]
    warnings = [line for line in out["report"]["messages"] if line.startswith("Warning (Far): ")]
    assert any("from the source surface: the spatial map is likely wrong" in line for line in warnings), warnings
    assert out["report"]["details"]["targets"]["Far"]["warnings"]


def test_an_empty_group_finishes_with_a_warning(batch):
    out = batch["empty_group"]
    assert out["result"] == ["FINISHED"], out["error"]
    warnings = [line for line in out["report"]["messages"] if line.startswith("Warning (Target): ")]
    assert len(warnings) == 1 and "came out empty on the target" in warnings[0], out["report"]["messages"]
    assert "'speck'" in warnings[0] and "lower rho" in warnings[0]


def test_esc_cancels_a_real_transfer_and_leaves_the_scene_as_it_was(batch):
    cancelled = batch["modal"]["cancelled"]
    assert cancelled["invoke"] == ["RUNNING_MODAL"] and cancelled["busy_while_running"]
    assert cancelled["result"] == ["CANCELLED"] and cancelled["last_report"] == "CANCELLED"
    assert cancelled["reports"][0][0] == "WARNING" and "cancelled; nothing was changed" in cancelled["reports"][0][1]
    assert cancelled["worker_stopped"] and cancelled["worker_error"] == "JobCancelled"  # the worker stopped itself
    assert cancelled["compute_on_worker"] and not cancelled["apply_on_main"] and cancelled["unchanged"]
    assert cancelled["calls"][-2:] == ["timer_remove", "progress_end"] and not cancelled["busy_after"]


def test_a_real_transfer_runs_on_a_worker_and_writes_on_the_main_thread(batch):
    done = batch["modal"]["completed"]
    assert done["invoke"] == ["RUNNING_MODAL"] and done["busy_while_running"] and not done["busy_after"]
    assert done["result"] == ["FINISHED"] and done["last_report"] == "FINISHED"
    assert done["compute_on_worker"] and done["apply_on_main"] and not done["unchanged"]
    assert done["calls"] == ["timer_add", "modal_handler", "progress_begin", "timer_remove", "progress_end"]
    assert done["progress_updates"] >= 2
    assert batch["modal_groups"] == sorted(g + "_ui" for g in GROUPS)
    assert any(level == "INFO" and "matched by shape" in message for level, message in done["reports"])
