"""The Transfer operator rigs a garment from an armature-deformed body (real bpy, the bundled rig and weights).

The scenario ``rigging`` (tests/blender_scenarios/rigging.py) acts and asserts in Blender; a test here names
one of its checks."""

import pytest

from blender_harness import check_passed, installed_extension, run_scenario

CHECKS = [
    "the_shirt_gets_the_deform_groups_by_name_and_the_armature",
    "posing_the_armature_moves_the_shirt_with_the_body",
    "limit_total_keeps_four_bones_a_vertex_and_the_partition",
    "the_skin_weights_and_surface_options_are_in_the_panels",
    "the_clothing_preset_rigs_each_garment",
    "normalize_leaves_locked_groups_as_they_were_and_fills_what_they_leave",
]


@pytest.fixture(scope="module")
def rigged(tmp_path_factory):
    installed = installed_extension(tmp_path_factory.getbasetemp())
    return run_scenario(installed.resources, "rigging")


@pytest.mark.parametrize("check", CHECKS)
def test_rigging(rigged, check):
    check_passed(rigged, check)


def test_every_check_of_the_rigging_is_named_here(rigged):
    assert sorted(rigged["checks"]) == sorted(CHECKS)
