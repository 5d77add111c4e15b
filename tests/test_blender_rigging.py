"""The Transfer operator rigs a garment from an armature-deformed body (real bpy, the bundled rig and weights)."""

import pytest

from blender_harness import installed_extension, run_scenario


@pytest.fixture(scope="module")
def rigged(tmp_path_factory):
    installed = installed_extension(tmp_path_factory.getbasetemp())
    return run_scenario(installed.resources, "rigging")


def test_the_shirt_gets_the_deform_groups_by_name_and_the_armature(rigged):
    assert rigged["transfer"]["result"] == ["FINISHED"], rigged["transfer"]
    assert rigged["bones"] == 163 and rigged["has_deform_names"]  # no suffix, no paint_mask
    assert rigged["armature_modifiers"] == ["Rig"] and rigged["parent"] == "Rig"
    assert any(line.startswith("Map surface: the target lies within") for line in rigged["transfer"]["report"]["messages"])


def test_posing_the_armature_moves_the_shirt_with_the_body(rigged):
    assert rigged["moved_max"] > 0.1  # the pose moves the shirt by decimetres
    assert rigged["gap_p99"] <= rigged["offset_max"] + 0.01  # it stays within its offset of the posed body
    assert rigged["gap_change_p95"] < 0.005


def test_limit_total_keeps_four_bones_a_vertex_and_the_partition(rigged):
    assert rigged["limited"] == ["FINISHED"]
    assert rigged["limited_max_influences"] <= 4
    assert rigged["limited_sum_error"] < 1e-6  # float32 in Blender
    assert rigged["limited_modifiers"] == 0  # Copy Armature off: none added


def test_the_skin_weights_and_surface_options_are_in_the_panels(rigged):
    assert {"keep_names", "deform_only", "copy_armature", "partition", "normalize", "limit_total", "clean",
            "surface_distance", "surface_angle", "flipped_normals", "smoothing"} <= set(rigged["panel_drawn"])
    assert rigged["panel_unknown"] == []
