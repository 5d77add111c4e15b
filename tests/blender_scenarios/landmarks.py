"""Mark Landmark in Object and Edit Mode, its refusals, and transfers that pair the marked vertices or find
landmarks of their own (a star's arm tips), one way or both, with the sides swapped."""

from __future__ import annotations

import sys
from pathlib import Path

import bpy
import numpy as np

import scenes
from common import Checks, assert_finished, assert_refused, call, checked_call, core, enable, settings, sphere_settings


def select_only_vertex(obj, vertex: int | None) -> None:
    """In Object Mode: exactly ``vertex`` selected (none for None)."""
    flags = np.zeros(len(obj.data.vertices), dtype=bool)
    if vertex is not None:
        flags[vertex] = True
    obj.data.vertices.foreach_set("select", flags)
    obj.data.update()


def group_members(obj, name: str) -> list | None:
    if obj.vertex_groups.get(name) is None:
        return None
    weights = scenes.group_weights(obj, name)
    return [[int(v), round(float(weights[v]), 6)] for v in np.flatnonzero(weights > 0)]


def scenario_landmarks(check: Checks, library_path: str) -> None:
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = settings()
    tip = int(np.argmax(scenes.positions(source)[:, 0]))  # +X: far from both poles

    scenes.select(source, target)
    select_only_vertex(source, tip)
    s.landmark_name = "tip"
    object_mode = call(bpy.ops.object.ib_mark_landmark)
    object_mode_group = group_members(source, "landmark_tip")

    # the target in Edit Mode: the selection made there counts, and the mode stays
    scenes.select(target, source)
    select_only_vertex(target, tip + 1)
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='DESELECT')
    bpy.ops.object.mode_set(mode='OBJECT')
    select_only_vertex(target, tip)
    bpy.ops.object.mode_set(mode='EDIT')
    edit_mode = call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="landmark_tip")
    edit_mode_after = target.mode
    bpy.ops.object.mode_set(mode='OBJECT')
    edit_mode_group = group_members(target, "landmark_tip")

    # marked again elsewhere: the group now holds the new vertex alone
    select_only_vertex(target, tip + 2)
    again = call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="tip")
    again_group = group_members(target, "landmark_tip")
    select_only_vertex(target, tip)
    call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="tip")

    @check
    def mark_landmark_writes_a_one_vertex_group_in_object_and_edit_mode():
        assert "UNDO" in bpy.types.OBJECT_OT_ib_mark_landmark.bl_options
        assert_finished(object_mode)
        assert "mark the same name on the other mesh" in object_mode["report"]["messages"][0]
        vertex = object_mode["report"]["details"]["vertex"]
        assert object_mode_group == [[vertex, 1.0]], object_mode_group
        assert_finished(edit_mode)
        assert edit_mode["report"]["details"]["group"] == "landmark_tip"
        assert edit_mode["report"]["details"]["also_on"] == ["Source"]
        assert edit_mode_after == "EDIT"  # the mode is given back
        assert edit_mode_group == [[vertex, 1.0]]  # the Edit Mode selection, not the stale one
        assert_finished(again)
        assert again_group == [[vertex + 2, 1.0]], again_group

    def refused(name: str, message: str, recorded: bool = True, **properties) -> None:
        out = checked_call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', **properties) if properties else \
            checked_call(bpy.ops.object.ib_mark_landmark)
        check.run(name, assert_refused, out, message, recorded)

    # refusals, each leaving the scene as it was
    select_only_vertex(target, None)
    refused("a_landmark_with_no_vertex_selected", "select exactly one vertex of 'Target' for the landmark (0 are selected)")
    flags = np.zeros(len(target.data.vertices), dtype=bool)
    flags[[tip, tip + 1]] = True
    target.data.vertices.foreach_set("select", flags)
    refused("a_landmark_with_two_vertices_selected", "(2 are selected)")
    north = int(np.argmax(scenes.group_weights(target, "landmark_north")))
    select_only_vertex(target, north)
    refused("a_landmark_on_a_vertex_taken", "is already landmark 'landmark_north'", landmark_name="pole")
    select_only_vertex(target, tip + 3)
    refused("a_landmark_without_a_name", "give the landmark a name", landmark_name="  ")
    refused("a_landmark_name_too_long", "longer than Blender allows", landmark_name="x" * 70)
    target.vertex_groups["landmark_tip"].lock_weight = True
    refused("a_locked_landmark_group", "is locked", landmark_name="tip")
    target.vertex_groups["landmark_tip"].lock_weight = False
    bpy.ops.object.empty_add()
    empty = bpy.context.active_object
    refused("a_landmark_on_an_object_that_is_not_a_mesh", "Make a mesh active", recorded=False)  # poll refuses
    bpy.data.objects.remove(empty)
    linked = scenes.linked_copy(source, library_path)
    scenes.select(linked)
    refused("a_landmark_on_linked_data", "uses linked library data", landmark_name="tip")
    bpy.data.objects.remove(linked)

    # the transfer pairs the marked vertices with the others
    scenes.select(source, target)
    s.map_mode, s.use_landmarks, s.use_color_attribute = 'INTRINSIC', True, False
    transfer = call(bpy.ops.object.ib_transfer_groups)

    @check
    def marked_landmarks_pair_the_meshes_in_a_transfer():
        assert_finished(transfer)
        report = transfer["report"]["details"]["targets"]["Target"]
        assert report["map"]["mode"] == "intrinsic" and report["map"]["landmarks"] == 3
        assert sorted(report["landmarks"]) == ["landmark_north", "landmark_south", "landmark_tip"]
        assert report["map"]["automatic_landmarks"] == 0  # given landmarks: no automatic ones

    # automatic landmarks: a star and a curled copy, the star's arms their extremities
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import shapes
    DIRECTION_MARGIN = core("correspondence.directions").DIRECTION_MARGIN
    ISOMETRIC_DEFECT = core("correspondence.extrinsic_refinement").ISOMETRIC_DEFECT

    points, faces = shapes.star()
    curled, _ = shapes.star(bend=0.1)
    star = scenes.mesh_object("Star", points, faces)
    scenes.add_group(star, "arm", (points[:, 0] > 1.5).astype(float))
    scenes.mesh_object("Curled", curled, faces, location=(8.0, 0.0, 0.0))
    scenes.select(star, bpy.data.objects["Curled"])
    s.use_landmarks, s.k_source, s.k_target = False, 30, 30
    automatic = {}
    for flag in ('AUTO', 'OFF'):
        s.automatic_landmarks, s.output_suffix = flag, f"_{flag.lower()}"
        automatic[flag] = call(bpy.ops.object.ib_transfer_groups)
    s.automatic_landmarks, s.both_directions, s.output_suffix = 'AUTO', 'OFF', "_one_way"
    one_way = call(bpy.ops.object.ib_transfer_groups)
    s.both_directions = 'AUTO'
    s.swap_sides, s.output_suffix = True, "_swapped"
    swapped = call(bpy.ops.object.ib_transfer_groups)
    s.swap_sides = False
    refinement = {}
    for flag in ('ON', 'OFF'):
        s.extrinsic_refinement, s.output_suffix = flag, f"_refine_{flag.lower()}"
        refinement[flag] = call(bpy.ops.object.ib_transfer_groups)
    s.extrinsic_refinement = 'AUTO'

    @check
    def automatic_landmarks_are_the_stars_six_arm_tips_unless_off():
        for flag, count in (("AUTO", 6), ("OFF", 0)):
            out = automatic[flag]
            assert_finished(out)
            report = out["report"]["details"]["targets"]["Curled"]
            assert report["map"]["mode"] == "intrinsic" and report["map"]["automatic_landmarks"] == count, (flag, report["map"])
            assert ("6 automatic landmark(s)" in out["report"]["messages"][0]) == (flag == "AUTO")

    @check
    def both_directions_keep_the_inverse_only_when_clearly_better():
        for flag in ("AUTO", "OFF"):
            # estimated both ways by default, unless the placement settles the forward map
            direction = automatic[flag]["report"]["details"]["targets"]["Curled"]["map"]["direction"]
            if "reverse" in direction:
                assert direction == {"chosen": "forward", "reverse": "skipped: the placement settles the forward map"}, direction
            else:
                forward, reverse = direction["distortion"]["forward"], direction["distortion"]["reverse"]
                assert direction["chosen"] == ("reverse" if reverse < (1 - DIRECTION_MARGIN) * forward else "forward")
        assert_finished(one_way)
        assert "direction" not in one_way["report"]["details"]["targets"]["Curled"]["map"]

    @check
    def refine_by_position_reaches_the_core():
        # auto measures the map's commutativity defect and refines only away from an isometry
        auto = automatic["AUTO"]["report"]["details"]["targets"]["Curled"]["map"]["extrinsic"]
        assert auto["refined"] == (auto["defect"] >= ISOMETRIC_DEFECT), auto
        assert_finished(refinement["ON"])
        on = refinement["ON"]["report"]["details"]["targets"]["Curled"]["map"]["extrinsic"]
        assert on["refined"] is True and on["rounds"] > 0, on
        assert_finished(refinement["OFF"])
        assert "extrinsic" not in refinement["OFF"]["report"]["details"]["targets"]["Curled"]["map"]

    @check
    def swap_sides_reaches_the_core():
        assert_finished(swapped)  # the report says what it swapped
        assert "sides_swapped" in swapped["report"]["details"]["targets"]["Curled"]["map"]

    # undo removes a new landmark group
    scenes.select(source)
    select_only_vertex(source, tip + 3)
    before = sorted(g.name for g in source.vertex_groups)
    bpy.ops.ed.undo_push(message="before")
    marked = call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', True, landmark_name="spare")
    bpy.ops.ed.undo()
    # (undo replaces the scene's data: no reference from before it is used again)
    after_undo = sorted(g.name for g in bpy.data.objects["Source"].vertex_groups)

    @check
    def undo_removes_a_new_landmark_group():
        assert_finished(marked)
        assert after_undo == before, after_undo
