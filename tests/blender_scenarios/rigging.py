"""An armature-deformed MakeHuman body and a shirt cut from it: the Transfer operator rigs the shirt."""

from __future__ import annotations

import json

import bpy
import numpy as np
from mathutils import Quaternion

import scenes

#: Bones turned for the posed check (local axis, degrees).
POSE = {"upperarm01.L": ((0.0, 0.0, 1.0), 60.0), "lowerarm01.R": ((1.0, 0.0, 0.0), 70.0),
        "spine03": ((0.0, 1.0, 0.0), 25.0), "neck01": ((1.0, 0.0, 0.0), 20.0)}


def armature_object(body):
    """The rig as real bpy bones (heads, tails, parents from the bundled rig), all deforming."""
    data = bpy.data.armatures.new("Rig")
    rig = bpy.data.objects.new("Rig", data)
    bpy.context.scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode='EDIT')
    bones = []
    for name, head, tail in zip(body.bone_names, body.bone_heads, body.bone_tails):
        bone = data.edit_bones.new(name)
        bone.head = tuple(map(float, head))
        bone.tail = tuple(map(float, tail if np.linalg.norm(tail - head) > 1e-4 else head + [0.0, 0.01, 0.0]))
        bone.use_deform = True
        bones.append(bone)
    for bone, parent in zip(bones, body.bone_parents):
        if parent >= 0:
            bone.parent = bones[parent]
    bpy.ops.object.mode_set(mode='OBJECT')
    return rig


def write_weights(obj, names, weights) -> None:
    for j, name in enumerate(names):
        group = obj.vertex_groups.new(name=name)
        column = weights[:, j]
        for value in np.unique(column[column > 0]):
            group.add(np.flatnonzero(column == value).tolist(), float(value), 'REPLACE')


def evaluated_positions(obj) -> np.ndarray:
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        values = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
        mesh.vertices.foreach_get("co", values)
        matrix = np.array(evaluated.matrix_world)
        return values.reshape(-1, 3).astype(np.float64) @ matrix[:3, :3].T + matrix[:3, 3]
    finally:
        evaluated.to_mesh_clear()


def scenario_rigging(enable, settings, call) -> dict:
    from ib_addon.alignment import SurfaceIndex
    from bench.garments import garment, offset_of, cut, GARMENTS
    from bench.makehuman import load_body

    enable()
    scenes.clear_scene()
    body_data = load_body()
    rig = armature_object(body_data)
    body = scenes.mesh_object("Body", body_data.vertices, body_data.faces)
    write_weights(body, body_data.bone_names, body_data.bone_weights)
    body.vertex_groups.new(name="paint_mask")  # not a bone: left out with Deform Bones Only
    modifier = body.modifiers.new("Armature", 'ARMATURE')
    modifier.object = rig
    body.parent = rig
    vertices, faces, _ = garment(body_data, "long_shirt", "loose")
    rest_offset = offset_of("loose", cut(body_data, GARMENTS["long_shirt"])[0])
    shirt = scenes.mesh_object("Shirt", vertices, faces)
    s = settings()
    s.keep_names = s.deform_only = s.copy_armature = True
    s.use_color_attribute = False
    scenes.select(body, shirt)
    out = {"transfer": call(bpy.ops.object.ib_transfer_groups)}
    deform = [b.name for b in rig.data.bones if b.use_deform]
    out["bones"] = len(deform)
    out["shirt_groups"] = sorted(g.name for g in shirt.vertex_groups)
    out["has_deform_names"] = sorted(deform) == out["shirt_groups"]
    out["armature_modifiers"] = [m.object.name for m in shirt.modifiers if m.type == 'ARMATURE' and m.object]
    out["parent"] = shirt.parent.name if shirt.parent else None
    rest_shirt = evaluated_positions(shirt)
    rest_gap = SurfaceIndex(evaluated_positions(body), body_data.faces).closest(rest_shirt).distance
    for name, (axis, angle) in POSE.items():
        bone = rig.pose.bones[name]
        bone.rotation_mode = 'QUATERNION'
        bone.rotation_quaternion = Quaternion(axis, np.radians(angle))
    bpy.context.view_layer.update()
    posed_body, posed_shirt = evaluated_positions(body), evaluated_positions(shirt)
    gap = SurfaceIndex(posed_body, body_data.faces).closest(posed_shirt).distance
    out["moved_max"] = float(np.linalg.norm(posed_shirt - rest_shirt, axis=1).max())
    out["rest_gap_max"] = float(rest_gap.max())
    out["gap_change_p95"] = float(np.percentile(np.abs(gap - rest_gap), 95))
    out["gap_p99"] = float(np.percentile(gap, 99))
    out["offset_max"] = float(rest_offset.max())
    out.update(limited_copy(body_data, body, settings, call))
    out.update(clothing_batch(body_data, body, settings, call))
    out.update(drawn_panels())
    return out


def weight_rows(obj) -> np.ndarray:
    """(n, groups) weights of every vertex group, read in one pass over the vertices."""
    rows = np.zeros((len(obj.data.vertices), len(obj.vertex_groups)))
    for vertex in obj.data.vertices:
        for element in vertex.groups:
            rows[vertex.index, element.group] = element.weight
    return rows


def limited_copy(body_data, body, settings, call) -> dict:
    """A tight shirt rigged with Limit Total 4: at most four bones a vertex, rows still summing to one."""
    from bench.garments import garment

    vertices, faces, _ = garment(body_data, "shirt", "tight")
    shirt = scenes.mesh_object("Shirt4", vertices, faces)
    s = settings()
    s.copy_armature = False
    s.limit_total = 4
    scenes.select(body, shirt)
    result = call(bpy.ops.object.ib_transfer_groups)
    rows = weight_rows(shirt)
    return {
        "limited": result["result"],
        "limited_max_influences": int(np.count_nonzero(rows, axis=1).max()),
        "limited_sum_error": float(np.abs(rows.sum(axis=1) - 1.0).max()),
        "limited_modifiers": len(shirt.modifiers),
    }


#: The weight of the locked bone group painted on the locked shirt.
LOCKED_WEIGHT = 0.4


def clothing_batch(body_data, body, settings, call) -> dict:
    """The Clothing preset on a rigged body, in a batch of two garments; the second has a locked bone group
    (painted on a third of its vertices) and a locked mask: the locked groups stay exactly as they were, the
    bone group counts in the normalized rows, the mask does not, and both garments get the armature."""
    from bench.garments import garment

    vertices, faces, _ = garment(body_data, "trousers", "loose")
    trousers = scenes.mesh_object("Trousers", vertices, faces)
    locked = scenes.mesh_object("LockedShirt", *garment(body_data, "shirt", "tight")[:2])
    count = len(locked.data.vertices)
    painted = np.arange(count) % 3 == 0  # a bone group the rigger painted and locked, on a third of the vertices
    spine = locked.vertex_groups.new(name="spine03")
    spine.add(np.flatnonzero(painted).tolist(), LOCKED_WEIGHT, 'REPLACE')
    spine.lock_weight = True
    pin = locked.vertex_groups.new(name="pin")  # a locked mask, not a bone: neither changed nor counted
    pin.add(list(range(count)), 1.0, 'REPLACE')
    pin.lock_weight = True
    s = settings()
    s.copy_armature = s.deform_only = False
    s.use_color_attribute = False
    scenes.select(body, trousers, locked)
    s.preset = 'CLOTHING'
    preset_values = {"copy_armature": s.copy_armature, "deform_only": s.deform_only, "map_mode": s.map_mode,
                     "keep_names": s.keep_names, "limit_total": s.limit_total}
    result = call(bpy.ops.object.ib_transfer_groups)
    rows = weight_rows(trousers)
    details = result["report"].get("details") or {}
    bones = {b.name for b in body.parent.data.bones if b.use_deform}
    locked_rows = weight_rows(locked)
    bone_columns = [g.index for g in locked.vertex_groups if g.name in bones]
    spine_column, pin_column = locked.vertex_groups["spine03"].index, locked.vertex_groups["pin"].index
    return {
        "clothing": {
            "preset_values": preset_values,
            "result": result["result"],
            "messages": result["report"].get("messages", []),
            "outcomes": details.get("outcomes", {}),
            "map": details.get("targets", {}).get("Trousers", {}).get("map", {}).get("mode"),
            "trousers_armature": [m.object.name for m in trousers.modifiers if m.type == 'ARMATURE' and m.object],
            "trousers_parent": trousers.parent.name if trousers.parent else None,
            "trousers_max_influences": int(np.count_nonzero(rows, axis=1).max()),
            "trousers_sum_error": float(np.abs(rows.sum(axis=1) - 1.0).max()),
            "trousers_trust_attribute": "IB Map Trust" in trousers.data.color_attributes,
            "last_transfer": json.loads(bpy.context.window_manager.ib_last_transfer or "{}"),
            "locked_armature": [m.object.name for m in locked.modifiers if m.type == 'ARMATURE' and m.object],
            "locked_groups": len(locked.vertex_groups),
            "locked_kept": {
                "spine03": float(np.abs(locked_rows[:, spine_column] - np.where(painted, np.float32(LOCKED_WEIGHT), 0.0)).max()),
                "pin": float(np.abs(locked_rows[:, pin_column] - 1.0).max()),
                "locks": [locked.vertex_groups["spine03"].lock_weight, locked.vertex_groups["pin"].lock_weight],
            },
            "locked_sum_error": float(np.abs(locked_rows[:, bone_columns].sum(axis=1) - 1.0).max()),
            "locked_max_influences": int(np.count_nonzero(locked_rows[:, bone_columns], axis=1).max()),
            "locked_others_on_painted": float(np.abs(locked_rows[np.ix_(painted, [c for c in bone_columns if c != spine_column])]
                                                     .sum(axis=1) - (1.0 - LOCKED_WEIGHT)).max()),
        },
    }


def drawn_panels() -> dict:
    """The Map and Skin Weights panels drawn headless (``run.RecordingLayout``): every property they name exists."""
    import importlib

    import __main__

    module = importlib.import_module(f"{__main__.MODULE}.panels.sidebar")
    log = []
    for panel in (module.VIEW3D_PT_ib_map, module.VIEW3D_PT_ib_skin):
        holder = type("Holder", (), {"layout": __main__.RecordingLayout(log)})()
        panel.draw(holder, bpy.context)
    return {"panel_drawn": sorted({entry[1] for entry in log}), "panel_unknown": sorted({entry[1] for entry in log if not entry[2]})}


# The checks, run in this process on what :func:`scenario_rigging` recorded (``rigged``); each is named
# after the behaviour it asserts, and tests/test_blender_rigging.py asks for it by that name.

def the_shirt_gets_the_deform_groups_by_name_and_the_armature(rigged):
    assert rigged["transfer"]["result"] == ["FINISHED"], rigged["transfer"]
    assert rigged["bones"] == 163 and rigged["has_deform_names"]  # no suffix, no paint_mask
    assert rigged["armature_modifiers"] == ["Rig"] and rigged["parent"] == "Rig"
    assert any(line.startswith("Map surface: the target lies within") for line in rigged["transfer"]["report"]["messages"])


def posing_the_armature_moves_the_shirt_with_the_body(rigged):
    assert rigged["moved_max"] > 0.1  # the pose moves the shirt by decimetres
    assert rigged["gap_p99"] <= rigged["offset_max"] + 0.01  # it stays within its offset of the posed body
    assert rigged["gap_change_p95"] < 0.005


def limit_total_keeps_four_bones_a_vertex_and_the_partition(rigged):
    assert rigged["limited"] == ["FINISHED"]
    assert rigged["limited_max_influences"] <= 4
    assert rigged["limited_sum_error"] < 1e-6  # float32 in Blender
    assert rigged["limited_modifiers"] == 0  # Copy Armature off: none added


def the_skin_weights_and_surface_options_are_in_the_panels(rigged):
    assert {"keep_names", "deform_only", "copy_armature", "partition", "normalize", "limit_total", "clean",
            "surface_distance", "surface_angle", "flipped_normals", "smoothing"} <= set(rigged["panel_drawn"])
    assert rigged["panel_unknown"] == []


def the_clothing_preset_rigs_each_garment(rigged):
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


def normalize_leaves_locked_groups_as_they_were_and_fills_what_they_leave(rigged):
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


def scenario(check, enable, settings, call) -> None:
    rigged = scenario_rigging(enable, settings, call)
    for function in (
        the_shirt_gets_the_deform_groups_by_name_and_the_armature,
        posing_the_armature_moves_the_shirt_with_the_body,
        limit_total_keeps_four_bones_a_vertex_and_the_partition,
        the_skin_weights_and_surface_options_are_in_the_panels,
        the_clothing_preset_rigs_each_garment,
        normalize_leaves_locked_groups_as_they_were_and_fills_what_they_leave,
    ):
        check.run(function.__name__, function, rigged)
