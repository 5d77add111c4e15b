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


def test_the_clothing_preset_rigs_each_garment(rigged):
    clothing = rigged["clothing"]
    # the body has an armature: the preset brings it along; a garment takes the surface below
    assert clothing["preset_values"] == {"copy_armature": True, "deform_only": True, "map_mode": "SURFACE",
                                         "keep_names": True, "limit_total": 4}
    assert clothing["result"] == ["FINISHED"], clothing
    assert clothing["outcomes"] == {"Trousers": "done", "LockedShirt": "done"} and clothing["map"] == "surface"
    assert clothing["trousers_armature"] == ["Rig"] and clothing["trousers_parent"] == "Rig"
    assert clothing["trousers_max_influences"] <= 4 and clothing["trousers_sum_error"] < 1e-6
    assert clothing["locked_armature"] == ["Rig"]
    # the surface transfer's trust: 1 where the closest point was accepted, 0 where the weights were inpainted
    rows = {row["target"]: row for row in clothing["last_transfer"]["targets"]}
    assert rows["Trousers"]["map_mode"] == "surface" and rows["Trousers"]["why"] == ""  # asked for by the preset
    assert 0.5 < rows["Trousers"]["trusted"] < 1.0  # a loose garment: part of it inpainted
    assert clothing["trousers_trust_attribute"]


def test_normalize_leaves_locked_groups_as_they_were_and_fills_what_they_leave(rigged):
    clothing = rigged["clothing"]
    kept = clothing["locked_kept"]
    assert kept["spine03"] == 0.0 and kept["pin"] == 0.0 and kept["locks"] == [True, True]  # exactly as painted
    assert clothing["locked_groups"] == 163 + 1  # every bone, spine03 not doubled, the pin mask
    # the bone groups, the locked one among them, sum to one: the transferred weights fill 1 - 0.4 where it is painted
    assert clothing["locked_sum_error"] < 1e-6
    assert clothing["locked_others_on_painted"] < 1e-6
    assert clothing["locked_max_influences"] <= 4  # Limit Total counts the locked group
    assert rows_locked(clothing) == ["spine03"]
    messages = clothing["messages"]
    assert any(line.startswith("Warning (LockedShirt): the locked group(s) 'spine03' were left") for line in messages)
    assert any("'LockedShirt': weights normalized around the locked group(s) 'spine03'" in line for line in messages)
    assert not any("'pin'" in line for line in messages)


def rows_locked(clothing) -> list[str]:
    return next(row["locked"] for row in clothing["last_transfer"]["targets"] if row["target"] == "LockedShirt")
