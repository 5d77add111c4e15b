"""Bad input to the operators: each refusal names the problem and leaves the scene as it was."""

from __future__ import annotations

import bpy
import numpy as np

import scenes
from common import Checks, assert_refused, checked_call, enable, extension, settings, sphere_settings


def scenario_failures(check: Checks, library_path: str) -> None:
    enable()
    source, target, target2 = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = settings()

    def refused(name: str, message: str, operator=bpy.ops.object.ib_transfer_groups) -> None:
        """Check ``name``: ``operator`` refuses with ``message`` and changes nothing."""
        out = checked_call(operator)
        check.run(name, assert_refused, out, message)

    bpy.ops.object.empty_add()
    empty = bpy.context.active_object
    empty.name = "Empty"
    scenes.select(empty, target)
    refused("a_source_that_is_not_a_mesh", "is not a mesh")
    refused("an_approximation_of_an_object_that_is_not_a_mesh", "is not a mesh", bpy.ops.object.ib_approximate_groups)
    scenes.select(source, empty)
    refused("a_target_that_is_not_a_mesh", "is not a mesh")
    refused("a_basis_of_an_object_that_is_not_a_mesh", "is not a mesh", bpy.ops.object.ib_compute_basis)

    scenes.select(target, target2)
    target.vertex_groups.clear()
    refused("a_source_without_vertex_groups", "has no vertex groups")
    scenes.select(source)
    refused("no_target_selected", "select the target mesh")

    points = scenes.mesh_object("Points", np.random.default_rng(0).normal(size=(20, 3)), [])
    scenes.select(source, points)
    refused("a_target_without_faces", "has no faces")
    points.vertex_groups.new(name="g").add(list(range(20)), 1.0, 'REPLACE')
    scenes.select(points)
    refused("an_approximation_without_faces", "has no faces", bpy.ops.object.ib_approximate_groups)

    # Linked library data as target.
    linked = scenes.linked_copy(source, library_path)
    scenes.select(source, linked)

    @check
    def the_linked_target_really_is_linked():
        assert linked.library is not None

    refused("a_linked_target", "linked library data")

    # Edit mode.
    scenes.select(source, target)
    bpy.ops.object.mode_set(mode='EDIT')
    refused("a_transfer_in_edit_mode", "Edit Mode")
    refused("an_approximation_in_edit_mode", "Edit Mode", bpy.ops.object.ib_approximate_groups)
    bpy.ops.object.mode_set(mode='OBJECT')

    # Parameters out of range.
    scenes.select(source, target)
    for name, attribute, value, message in (
        ("k_larger_than_the_mesh", "k_source", 100000, "must be smaller than"),
        ("gamma_of_one", "gamma", 1.0, "gamma must lie in (0, 1)"),
        ("a_sample_ratio_of_zero", "sample_ratio", 0.0, "sample ratio must lie in (0, 1]"),
    ):
        old = getattr(s, attribute)
        setattr(s, attribute, value)
        refused(name, message)
        setattr(s, attribute, old)
    s.taus.add().value = 0.0
    refused("a_tau_of_zero", "every tau must be a finite number > 0")
    s.taus.clear()
    s.output_suffix = "_" + "x" * 70
    refused("an_output_name_too_long", "longer than Blender allows")
    s.output_suffix = "_ib"
    s.map_mode = 'IDENTITY'
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, location=(0.0, 3.0, 0.0))
    scenes.select(source, bpy.context.active_object)
    refused("the_identity_map_between_vertex_counts_that_differ", "same vertex count")

    # Color attribute name taken by a non-color attribute.
    target.data.attributes.new("IB Segments", 'FLOAT', 'POINT')
    s.replace_existing = True
    scenes.select(source, target)
    refused("a_color_name_taken_by_another_attribute", "not a color attribute")
    s.replace_existing = False

    # Color attribute names Blender refuses: a vertex group's name (an output or an existing one), too long.
    target.vertex_groups.new(name="painted")
    s.color_attribute_name = "top_ib"
    refused("a_color_name_that_is_an_output", "also the name of a vertex group")
    s.color_attribute_name = "painted"
    refused("a_color_name_that_is_a_group", "also the name of a vertex group")
    s.color_attribute_name = "C" * 70
    refused("a_color_name_too_long", "longer than Blender allows")
    refused("a_color_name_too_long_in_an_approximation", "longer than Blender allows", bpy.ops.object.ib_approximate_groups)
    s.color_attribute_name = "IB Segments"

    # A landmark ticked in the chosen list.
    s.group_selection = 'LIST'
    s.group_list.clear()
    s.group_list.add().name = "landmark_north"
    refused("a_landmark_in_the_group_list", "is a landmark group")
    s.group_list.clear()
    s.group_selection = 'ALL'

    # The only output group exists and is locked, with Replace Existing on: nothing is left to write.
    # (With other outputs free, the locked one is left as it was and named; tests/test_blender_panel.py.)
    locked = target.vertex_groups.new(name="top_ib")
    locked.lock_weight = True
    s.replace_existing = True
    s.group_selection = 'LIST'
    s.group_list.clear()
    s.group_list.add().name = "top"
    scenes.select(source, target)
    refused("a_locked_output_group", "'top_ib' of 'Target' are locked")
    s.group_list.clear()
    s.group_selection = 'ALL'
    s.replace_existing = False
    target.vertex_groups.remove(locked)

    # Two landmark groups of the target marking one vertex.
    s.map_mode, s.use_landmarks, s.use_color_attribute = 'AUTO', True, False
    south = int(np.argmin(scenes.positions(source)[:, 2]))
    scenes.add_group(source, "landmark_twin", np.eye(len(source.data.vertices))[south])
    for name in ("landmark_north", "landmark_twin"):
        scenes.add_group(target, name, np.eye(len(target.data.vertices))[0])
    refused("two_landmarks_on_one_vertex", "mark the same target vertex 0")
    for obj, names in ((source, ["landmark_twin"]), (target, ["landmark_north", "landmark_twin"])):
        for name in names:
            obj.vertex_groups.remove(obj.vertex_groups[name])
    s.map_mode, s.use_color_attribute = 'IDENTITY', True

    # The target renamed during a run and another object of the same vertex count given its name.
    bridge, common = extension("operators.bridge"), extension("operators.common")
    read = bridge.read_mesh(target, bpy.context.evaluated_depsgraph_get(), False)
    impostor = bpy.data.objects.new("Impostor", target.data.copy())
    bpy.context.scene.collection.objects.link(impostor)
    original_name = target.name
    target.name = "Renamed"
    impostor.name = original_name
    try:
        common.object_again(read.object_name, read.vertex_count, read.pointer)
        outcome = "accepted"
    except Exception as error:
        outcome = str(error)
    bpy.data.objects.remove(impostor)
    target.name = original_name

    @check
    def results_are_not_written_to_another_object_given_the_targets_name():
        assert "renamed during the computation" in outcome, outcome

    # A shared mesh: the target is a linked duplicate of the source.
    duplicate = bpy.data.objects.new("Duplicate", source.data)
    bpy.context.scene.collection.objects.link(duplicate)
    scenes.select(source, duplicate)
    refused("a_target_sharing_the_sources_mesh", "shares its mesh data")
