"""Meshes the method must read whole: a sphere with beads (small pieces of their own) and the bundled human
onto a posed copy whose vertices come in another order."""

from __future__ import annotations

import bpy
import numpy as np
from mathutils import Vector

import scenes
from common import Checks, assert_finished, call, color_summary, enable, settings, sphere_settings, warnings_of


def scenario_pieces(check: Checks) -> None:
    """A sphere with three beads of its own: a bead's group crosses with the paper's rule and the automatic map."""
    enable()
    vertices, faces, n_body = scenes.sphere_with_beads(3)
    source = scenes.mesh_object("Source", vertices, faces)
    index = np.arange(len(vertices))
    scenes.add_group(source, "cap", np.clip(vertices[:, 2], 0.0, 1.0) * (index < n_body))
    second_bead = (index >= n_body + 42) & (index < n_body + 84)
    scenes.add_group(source, "bead", second_bead)
    copy = scenes.mesh_object("Copy", vertices, faces, location=(4.0, 0.0, 0.0))
    kept = n_body + 84  # the first two beads only: another topology, so the automatic map is spatial
    fewer = scenes.mesh_object("Fewer", vertices[:kept], [f for f in faces if max(f) < kept])
    sphere_settings()
    s = settings()
    s.output_rule = 'IB'
    scenes.select(source, copy)
    identity = call(bpy.ops.object.ib_transfer_groups)
    s.output_rule = 'HYBRID'
    scenes.select(source, fewer)
    automatic = call(bpy.ops.object.ib_transfer_groups)

    @check
    def small_pieces_are_atoms_of_the_basis():
        for out in (identity, automatic):
            assert_finished(out)
            assert "3 of them small pieces" in out["report"]["messages"][0], out["report"]["messages"]

    @check
    def a_beads_group_crosses_as_one_atom_with_the_papers_rule():
        bead = scenes.group_weights(copy, "bead_ib")
        assert np.allclose(bead[second_bead], 1.0) and np.allclose(bead[~second_bead], 0.0)

    @check
    def a_beads_group_crosses_by_the_automatic_map_to_a_copy_with_fewer_beads():
        bead = scenes.group_weights(fewer, "bead_ib")
        assert np.allclose(bead[second_bead[:kept]], 1.0) and bead[:n_body].max() < 0.5


def scenario_human(check: Checks, render_path: str = "") -> None:
    """The body parts onto a posed copy whose vertices come in another order: the automatic map is estimated."""
    enable()
    human, posed, names, labels, _ = scenes.human_scene(reindex=True)
    s = settings()
    s.k_source = s.k_target = 30
    s.weight_mode = 'PARTITION'
    scenes.select(human, posed)
    transfer = call(bpy.ops.object.ib_transfer_groups)
    got = np.stack([scenes.group_weights(posed, n + "_ib") for n in names], axis=1)

    @check
    def human_body_parts_reach_a_posed_copy():
        assert_finished(transfer)
        assert transfer["report"]["details"]["targets"]["Posed"]["map"]["mode"] == "intrinsic"  # re-indexed: estimated
        accuracy = float(np.mean(np.argmax(got, axis=1) == labels))
        assert accuracy > 0.95, accuracy  # k = 30 on 13380 vertices, 19 parts (0.984 through the core)
        assert np.mean(got.sum(axis=1) > 0) > 0.99
        assert warnings_of(transfer, "Posed") == [], transfer["report"]["messages"]  # a sound map: nothing to report

    @check
    def the_segment_colors_show_each_part():
        colors = color_summary(posed, "IB Segments", [n + "_ib" for n in names])
        assert colors["count"] == 13380 and colors["distinct_group_colors"] == len(names) >= 16, colors
        assert colors["max_difference"] < 1e-5, colors

    if render_path:
        render(posed, render_path)


def render(obj, path: str) -> str:
    """A Workbench render of ``obj`` showing its active color attribute."""
    scene = bpy.context.scene
    scene.render.engine = 'BLENDER_WORKBENCH'
    scene.display.shading.light = 'STUDIO'
    scene.display.shading.color_type = 'VERTEX'
    scene.render.resolution_x, scene.render.resolution_y = 480, 640
    scene.render.filepath = path
    for other in bpy.data.objects:
        other.hide_render = other is not obj
    camera = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    scene.collection.objects.link(camera)
    scene.camera = camera
    corners = np.array([obj.matrix_world @ Vector(corner) for corner in obj.bound_box])
    center = (corners.min(axis=0) + corners.max(axis=0)) / 2
    camera.location = tuple(center + np.array([0.0, -3.2 * np.ptp(corners[:, 2]), 0.0]))
    camera.rotation_euler = (np.pi / 2, 0.0, 0.0)
    bpy.ops.render.render(write_still=True)
    return path
