"""The artist's panel in real ``bpy``: redo, the two levels, presets, batches, menus, the trust preview, mix and mask.

Run by ``run.py panel``; returns one JSON-ready dict that
tests/test_blender_panel.py asserts on.
"""

from __future__ import annotations

import importlib
import json
import re

import bpy
import numpy as np

import scenes

PACKAGE = "indicator_basis_transfer"
MODULE = f"bl_ext.user_default.{PACKAGE}"
GROUPS = ["top", "bottom", "side", "band"]


def call(operator, *args, **properties) -> dict:
    """Run an operator; an ERROR report surfaces as RuntimeError in scripts."""
    bpy.context.window_manager.ib_last_report = ""
    try:
        result, error = sorted(operator(*args, **properties)), None
    except RuntimeError as exc:
        result, error = ["CANCELLED"], str(exc)
    raw = bpy.context.window_manager.ib_last_report
    return {"result": result, "error": error, "report": json.loads(raw) if raw else None}


def checked_call(operator, *args, **properties) -> dict:
    before = scenes.snapshot()
    out = call(operator, *args, **properties)
    out["unchanged"] = scenes.snapshot() == before
    return out


def weights(obj, name):
    return scenes.group_weights(obj, name) if obj.vertex_groups.get(name) is not None else None


class Layout:
    """Stands in for ``UILayout`` headless: records every property and operator drawn, and whether it exists."""

    def __init__(self, log: list):
        object.__setattr__(self, "log", log)

    def __getattr__(self, name):
        if name in ("row", "column", "box", "split", "column_flow", "grid_flow"):
            return lambda *args, **kwargs: Layout(self.log)
        return lambda *args, **kwargs: None

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)

    def prop(self, data, name, **kwargs):
        self.log.append(("prop", name, name in data.bl_rna.properties))

    def prop_search(self, data, name, search_data, search_name, **kwargs):
        self.log.append(("prop", name, name in data.bl_rna.properties and hasattr(search_data, search_name)))

    def operator(self, idname, **kwargs):
        category, name = idname.split(".")
        known = hasattr(bpy.types, f"{category.upper()}_OT_{name}")
        self.log.append(("operator", idname, known))
        return Layout(self.log)

    def label(self, text="", **kwargs):
        self.log.append(("label", text, True))

    def template_list(self, list_type, list_id, data, prop, active_data, active_prop, **kwargs):
        ok = hasattr(bpy.types, list_type) and prop in data.bl_rna.properties and active_prop in active_data.bl_rna.properties
        self.log.append(("template_list", prop, ok))


def drawn(draw, *args) -> list:
    log = []
    holder = type("Holder", (), {"layout": Layout(log)})()
    draw(holder, *args)
    return log


def sphere_settings() -> None:
    """Every setting back to its default (the scene remembers each run's), then a basis small enough for the spheres."""
    s = bpy.context.scene.ib_settings
    for prop in s.bl_rna.properties:
        if prop.identifier != "rna_type" and not prop.is_readonly:
            s.property_unset(prop.identifier)
    s.taus.clear()
    s.group_list.clear()
    s.k_source = s.k_target = 30
    s.sample_ratio = 0.1


def plain_language(rna) -> list[str]:
    """Labels and tooltips (of properties and enum items) that cite equations or use Greek letters or method names."""
    bad = re.compile(r"eq\.|[τγρα]|Batch-OMP|OMP|Laplace|eigenpair", re.IGNORECASE)
    found = []
    for prop in rna.properties:
        texts = [prop.name, prop.description]
        if prop.type == 'ENUM':
            texts += [t for item in prop.enum_items for t in (item.name, item.description)]
        found += [f"{prop.identifier}: {t}" for t in texts if t and bad.search(t)]
    return found


# 1. Redo.


def redo(out: dict) -> None:
    source, target, target2 = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = bpy.context.scene.ib_settings
    properties = importlib.import_module(f"{MODULE}.panels.properties")
    operator_rna = bpy.ops.object.ib_transfer_groups.get_rna_type().properties
    out["mirrored"] = list(properties.MIRRORED)
    out["missing_on_operator"] = [n for n in properties.MIRRORED if n not in operator_rna]
    out["skip_save"] = sorted(n for n in properties.MIRRORED if not operator_rna[n].is_skip_save)
    scenes.select(source, target)
    # a call without properties takes the scene's
    s.output_suffix, s.weight_mode = "_scene", 'HARD'
    out["from_scene"] = call(bpy.ops.object.ib_transfer_groups)
    out["from_scene_values"] = sorted(set(np.round(weights(target, "top_scene"), 6).tolist()))
    # properties given to the call are used, and the scene remembers them
    out["given"] = call(bpy.ops.object.ib_transfer_groups, output_suffix="_given", weight_mode='SOFT', mix_factor=0.5)
    out["scene_after_given"] = [s.output_suffix, s.weight_mode, round(s.mix_factor, 3)]
    # the next call without properties takes the scene's values again, not the last call's saved ones
    s.output_suffix, s.weight_mode = "_again", 'HARD'
    out["again"] = call(bpy.ops.object.ib_transfer_groups)
    out["again_values"] = sorted(set(np.round(weights(target, "top_again"), 6).tolist()))
    # a failed run leaves the scene's settings as they were
    before = [s.output_suffix, s.k_source]
    out["failed"] = checked_call(bpy.ops.object.ib_transfer_groups, output_suffix="_fail", k_source=100000)
    out["settings_after_failure"] = [s.output_suffix, s.k_source] == before
    # adjusting the last run (F9): undo, then the same operator with one property changed, as Blender's redo does
    bpy.ops.ed.undo_push(message="before redo")
    s.weight_mode = 'SOFT'
    first = call(bpy.ops.object.ib_transfer_groups, 'EXEC_DEFAULT', True, output_suffix="_redo")
    soft = weights(bpy.data.objects["Target"], "top_redo")
    bpy.ops.ed.undo()
    redone = call(bpy.ops.object.ib_transfer_groups, 'EXEC_DEFAULT', True, output_suffix="_redo", weight_mode='HARD')
    hard = weights(bpy.data.objects["Target"], "top_redo")
    out["redo"] = {
        "results": [first["result"], redone["result"]],
        "soft_values": len(set(np.round(soft, 4).tolist())),
        "hard_values": sorted(set(np.round(hard, 6).tolist())),
        "scene_weight_mode": bpy.context.scene.ib_settings.weight_mode,
    }


# 2. Two levels.


def levels(out: dict) -> None:
    source, target, _ = scenes.sphere_scene(subdivisions=2)
    scenes.select(source, target)
    sidebar = importlib.import_module(f"{MODULE}.panels.sidebar")
    s = bpy.context.scene.ib_settings
    out["closed"] = {
        name: sorted(getattr(sidebar, name).bl_options) if hasattr(getattr(sidebar, name), "bl_options") else []
        for name in ("VIEW3D_PT_ib_main", "VIEW3D_PT_ib_basis", "VIEW3D_PT_ib_advanced")
    }
    out["parents"] = {name: getattr(getattr(sidebar, name), "bl_parent_id", "") for name in
                      ("VIEW3D_PT_ib_basis", "VIEW3D_PT_ib_advanced", "VIEW3D_PT_ib_groups", "VIEW3D_PT_ib_map", "VIEW3D_PT_ib_skin",
                       "VIEW3D_PT_ib_result")}
    main = drawn(sidebar.VIEW3D_PT_ib_main.draw, bpy.context)
    out["main_props"] = sorted({e[1] for e in main if e[0] == "prop"})
    out["main_operators"] = sorted({e[1] for e in main if e[0] == "operator"})
    basis = drawn(sidebar.VIEW3D_PT_ib_basis.draw, bpy.context)
    out["basis_props"] = sorted({e[1] for e in basis if e[0] in ("prop", "template_list")})
    everything = []
    for selection in ("ALL", "LIST", "FILTER"):
        s.group_selection = selection
        for panel in (sidebar.VIEW3D_PT_ib_main, sidebar.VIEW3D_PT_ib_basis, sidebar.VIEW3D_PT_ib_advanced,
                      sidebar.VIEW3D_PT_ib_groups, sidebar.VIEW3D_PT_ib_map, sidebar.VIEW3D_PT_ib_skin):
            everything += drawn(panel.draw, bpy.context)
    s.group_selection = 'ALL'
    out["unknown"] = sorted({e[1] for e in everything if not e[2]})
    out["drawn_anywhere"] = sorted({e[1] for e in everything})
    out["jargon"] = plain_language(s.bl_rna) + plain_language(bpy.ops.object.ib_transfer_groups.get_rna_type())
    bad = re.compile(r"eq\.|[τγρα]|Batch-OMP")
    for category, name in (("scene", "ib_tau_add"), ("scene", "ib_tau_remove"), ("scene", "ib_taus_reset"),
                           ("object", "ib_transfer_groups"), ("object", "ib_select_untrusted"), ("object", "ib_show_trust")):
        rna = getattr(getattr(bpy.ops, category), name).get_rna_type()
        out["jargon"] += [f"{name}: {t}" for t in (rna.name, rna.description) if bad.search(t)]
    sphere_settings()
    result = call(bpy.ops.object.ib_transfer_groups, output_rule='IB')
    out["report_lines"] = result["report"]["messages"]
    # the Adjust Last Operation panel draws the operator's own properties (checked against the operator's RNA)
    log = []
    drawing = importlib.import_module(f"{MODULE}.panels.drawing")
    properties = bpy.ops.object.ib_transfer_groups.get_rna_type()
    stand_in = type("OperatorProperties", (), {"bl_rna": properties, "show_basis": True,
                                               **{p.identifier: getattr(s, p.identifier, p.default if hasattr(p, "default") else None)
                                                  for p in properties.properties if p.identifier not in ("rna_type",)}})()
    drawing.draw_redo(Layout(log), stand_in, bpy.context)
    out["redo_drawn"] = sorted({e[1] for e in log})
    out["redo_unknown"] = sorted({e[1] for e in log if not e[2]})


# 3. Presets.


def presets(out: dict) -> None:
    s = bpy.context.scene.ib_settings
    table = importlib.import_module(f"{MODULE}.panels.presets")
    out["preset_items"] = {item.identifier: item.description for item in s.bl_rna.properties["preset"].enum_items}
    applied = {}
    for preset in table.PRESET_VALUES:
        s.preset = preset
        applied[preset] = all(
            abs(getattr(s, name) - value) < 1e-6 if isinstance(value, float) else getattr(s, name) == value
            for name, value in table.PRESET_VALUES[preset].items()
        )
    out["preset_applied"] = applied
    s.preset = 'CLOTHING'
    s.weight_mode = 'HARD'
    out["edited_preset"] = s.preset
    s.weight_mode = 'SOFT'

    # rigging onto a remeshed copy (another topology, the same surface): a UV sphere over the icosphere
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    bpy.ops.mesh.primitive_uv_sphere_add(segments=40, ring_count=20, radius=1.0)
    remeshed = bpy.context.active_object
    remeshed.name = "Remeshed"
    paint = remeshed.data.color_attributes.new("Paint", 'FLOAT_COLOR', 'POINT')
    remeshed.data.color_attributes.active_color = paint
    remeshed.data.color_attributes.render_color_index = 0
    remeshed.data.color_attributes.new("Dirt", 'FLOAT_COLOR', 'POINT')
    old = remeshed.vertex_groups.new(name="top")
    old.add(list(range(len(remeshed.data.vertices))), 0.25, 'REPLACE')
    scenes.select(source, remeshed)
    s.preset = 'REMESHED'
    out["rig"] = call(bpy.ops.object.ib_transfer_groups)
    w = np.stack([weights(remeshed, g) for g in GROUPS], axis=1)
    attributes = remeshed.data.color_attributes
    out["rig_result"] = {
        "groups": sorted(g.name for g in remeshed.vertex_groups),
        "top_changed": float(np.abs(w[:, 0] - 0.25).max()),
        "row_sums": sorted({round(float(x), 4) for x in w.sum(axis=1)}),
        "most_per_vertex": int((w > 0).sum(axis=1).max()),
        "smallest": float(w[w > 0].min()),
        "colors": sorted(a.name for a in attributes),
        "active": attributes.active_color_name,
        "render": attributes[attributes.render_color_index].name,
        "map": out["rig"]["report"]["details"]["targets"]["Remeshed"]["map"]["mode"] if out["rig"]["report"]["details"] else None,
    }
    out["rig_rerun"] = call(bpy.ops.object.ib_transfer_groups, limit_total=2)
    out["rig_rerun_groups"] = sorted(g.name for g in remeshed.vertex_groups)
    w = np.stack([weights(remeshed, g) for g in GROUPS], axis=1)
    out["rig_rerun_limited"] = {"most_per_vertex": int((w > 0).sum(axis=1).max()),
                                "row_sums": sorted({round(float(x), 4) for x in w.sum(axis=1)}), "preset": s.preset}

    # segments: the color attribute shown at once
    s.preset = 'SEGMENTS'
    scenes.select(source, target)
    out["segments"] = call(bpy.ops.object.ib_transfer_groups)
    attributes = target.data.color_attributes
    out["segments_colors"] = {
        "active": attributes.active_color_name,
        "render": attributes[attributes.render_color_index].name if len(attributes) else None,
        "viewports": [space.shading.color_type for area in bpy.context.screen.areas if area.type == 'VIEW_3D'
                      for space in area.spaces if space.type == 'VIEW_3D' and space.shading.type == 'SOLID'],
    }

    # a rerun replaces the color attribute the extension wrote, without Replace Existing; not someone else's
    s.preset = 'CUSTOM'
    s.keep_names, s.replace_existing, s.color_attribute_name, s.show_colors = False, False, "IB Segments", True
    s.output_suffix = "_first"
    scenes.select(source, target)
    out["own_color_first"] = call(bpy.ops.object.ib_transfer_groups)
    s.output_suffix = "_second"
    out["own_color_rerun"] = call(bpy.ops.object.ib_transfer_groups)
    target2 = bpy.data.objects["Target2"]
    target2.data.color_attributes.new("IB Segments", 'FLOAT_COLOR', 'POINT')
    scenes.select(source, target2)
    out["foreign_color"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.preset = 'CUSTOM'


# 4. Batches.


def batches(out: dict, library_path: str) -> None:
    source, target, target2 = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = bpy.context.scene.ib_settings
    s.output_suffix = "_b"
    s.use_color_attribute = False
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, location=(0.0, 5.0, 0.0))
    tiny = bpy.context.active_object
    tiny.name = "Tiny"  # 42 vertices: k = 30 fits, 50 does not
    taken = scenes.mesh_object("Taken", scenes.positions(target), [tuple(p.vertices) for p in target.data.polygons])
    taken.vertex_groups.new(name="top_b")  # an output name, without Replace Existing
    s.k_target = 50
    scenes.select(source, target, target2, tiny, taken)
    before = {name: scenes.snapshot()["objects"][name] for name in ("Tiny", "Taken")}
    out["batch"] = call(bpy.ops.object.ib_transfer_groups)
    after = scenes.snapshot()["objects"]
    out["batch_failed_unchanged"] = all(after[name] == before[name] for name in before)
    out["batch_groups"] = {name: sorted(g.name for g in bpy.data.objects[name].vertex_groups if g.name.endswith("_b"))
                           for name in ("Target", "Target2")}
    out["last_transfer"] = json.loads(bpy.context.window_manager.ib_last_transfer)
    s.output_suffix, s.stop_on_failure = "_stop", True
    out["stop"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.stop_on_failure, s.k_target = False, 30
    # every target failing: cancelled, nothing changed
    s.output_suffix = "_b"
    scenes.select(source, taken, target)
    out["all_failed"] = checked_call(bpy.ops.object.ib_transfer_groups, k_target=50, output_rule='IB')
    # a collection as the targets
    clothes = bpy.data.collections.new("Clothes")
    bpy.context.scene.collection.children.link(clothes)
    clothes.objects.link(target2)
    s.output_suffix = "_col"
    scenes.select(source)
    s.collection = clothes
    out["collection"] = call(bpy.ops.object.ib_transfer_groups)
    out["collection_groups"] = sorted(g.name for g in target2.vertex_groups if g.name.endswith("_col"))
    s.collection = None


# 5. Menus, Weight Paint and the Source field.


def menus(out: dict) -> None:
    source, target, target2 = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = bpy.context.scene.ib_settings
    module = importlib.import_module(f"{MODULE}.panels.menus")
    out["menus"] = {}
    for menu, draw in module.MENUS:
        functions = getattr(getattr(bpy.types, menu).draw, "_draw_funcs", [])
        log = drawn(lambda holder, ctx, draw=draw: draw(holder, ctx), bpy.context)
        out["menus"][menu] = {
            "label": getattr(bpy.types, menu).bl_label,
            "appended": any(f is draw for f in functions),
            "operators": [e[1] for e in log if e[0] == "operator" and e[2]],
        }
    # Weight Paint: the selected mesh is the source, the active one (painted) the target
    s.output_suffix, s.use_color_attribute = "_wp", False
    scenes.select(target, source)
    bpy.ops.object.mode_set(mode='WEIGHT_PAINT')
    out["weight_paint"] = call(bpy.ops.object.ib_transfer_groups)
    out["weight_paint_mode"] = target.mode
    out["weight_paint_groups"] = sorted(g.name for g in target.vertex_groups if g.name.endswith("_wp"))
    out["weight_paint_source_groups"] = sorted(g.name for g in source.vertex_groups if g.name.endswith("_wp"))
    scenes.select(target)
    out["weight_paint_no_source"] = checked_call(bpy.ops.object.ib_transfer_groups)
    bpy.ops.object.mode_set(mode='OBJECT')
    # the Source field: the active object is a target like the others
    s.output_suffix, s.source_object = "_field", source
    scenes.select(target2)
    out["source_field"] = call(bpy.ops.object.ib_transfer_groups)
    out["source_field_groups"] = sorted(g.name for g in target2.vertex_groups if g.name.endswith("_field"))
    s.source_object = None


# 6. Preview and diagnosis.


def preview(out: dict) -> None:
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = bpy.context.scene.ib_settings
    bpy.ops.mesh.primitive_uv_sphere_add(segments=24, ring_count=12, radius=1.0, location=(0.0, 0.0, 0.0))
    other = bpy.context.active_object
    other.name = "Other"
    own = other.data.color_attributes.new("Own", 'FLOAT_COLOR', 'POINT')
    other.data.color_attributes.active_color = own
    s.output_suffix, s.map_mode, s.show_colors = "_pv", 'AUTO', False
    scenes.select(source, other)
    out["auto"] = call(bpy.ops.object.ib_transfer_groups)
    out["auto_summary"] = json.loads(bpy.context.window_manager.ib_last_transfer)
    s.output_suffix, s.map_mode = "_in", 'INTRINSIC'
    out["intrinsic"] = call(bpy.ops.object.ib_transfer_groups)
    out["intrinsic_summary"] = json.loads(bpy.context.window_manager.ib_last_transfer)
    attributes = other.data.color_attributes
    trust = attributes.get("IB Map Trust")
    colors = np.empty(len(other.data.vertices) * 4, dtype=np.float32)
    trust.data.foreach_get("color", colors)
    colors = colors.reshape(-1, 4)
    out["trust"] = {
        "domain": trust.domain,
        "active_after_run": attributes.active_color_name,
        "red_is_one_minus_green": float(np.abs(colors[:, 0] + colors[:, 1] - 1.0).max()),
        "range": [float(colors[:, 1].min()), float(colors[:, 1].max())],
    }
    sidebar = importlib.import_module(f"{MODULE}.panels.sidebar")
    log = drawn(sidebar.VIEW3D_PT_ib_result.draw, bpy.context)
    out["result_panel"] = {"poll": sidebar.VIEW3D_PT_ib_result.poll(bpy.context), "unknown": sorted({e[1] for e in log if not e[2]}),
                           "operators": sorted({e[1] for e in log if e[0] == "operator"})}
    scenes.select(other)
    out["show"] = call(bpy.ops.object.ib_show_trust)
    out["shown"] = other.data.color_attributes.active_color_name
    for threshold in (0.999, 0.5):
        out[f"select_{threshold}"] = call(bpy.ops.object.ib_select_untrusted, threshold=threshold)
        out[f"select_{threshold}_mode"] = other.mode
        bpy.ops.object.mode_set(mode='OBJECT')
        flags = np.zeros(len(other.data.vertices), dtype=bool)
        other.data.vertices.foreach_get("select", flags)
        out[f"select_{threshold}_matches"] = bool(np.array_equal(flags, colors[:, 1] < threshold))
        out[f"select_{threshold}_count"] = int(flags.sum())
    out["clear"] = call(bpy.ops.object.ib_clear_trust)
    out["after_clear"] = [other.data.color_attributes.active_color_name, sorted(a.name for a in other.data.color_attributes)]
    out["select_without_trust"] = checked_call(bpy.ops.object.ib_select_untrusted)


# 7. Mix and mask.


def mix_and_mask(out: dict) -> None:
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = bpy.context.scene.ib_settings
    s.use_color_attribute, s.trust_preview = False, False
    co = scenes.positions(target)
    scenes.add_group(target, "half", (co[:, 0] > 0).astype(float))
    scenes.select(source, target)
    source_top = scenes.group_weights(source, "band")  # same topology: the transfer copies it exactly
    out["mix"] = {}
    for mode, factor in (("REPLACE", 1.0), ("MULTIPLY", 1.0), ("ADD", 0.5), ("BLEND", 0.25), ("MULTIPLY", 0.5)):
        old = weights(target, "band_m")
        old = np.zeros(len(co)) if old is None else old
        result = call(bpy.ops.object.ib_transfer_groups, output_suffix="_m", mix_mode=mode, mix_factor=factor)
        new = weights(target, "band_m")
        expected = {
            "REPLACE": source_top,
            "MULTIPLY": old * (1 - factor + factor * source_top),
            "ADD": np.clip(old + factor * source_top, 0, 1),
            "BLEND": (1 - factor) * old + factor * source_top,
        }[mode]
        out["mix"][f"{mode}_{factor}"] = {"result": result["result"], "error": float(np.abs(new - expected).max()),
                                          "changed": float(np.abs(new - old).max())}
    # the mask: only the target's "half" receives weights; elsewhere the group keeps what it had
    existing = target.vertex_groups.new(name="band_k")
    existing.add(list(range(len(co))), 0.3, 'REPLACE')
    out["mask"] = call(bpy.ops.object.ib_transfer_groups, output_suffix="_k", mask_group="half", mix_mode='REPLACE')
    got = weights(target, "band_k")
    inside = co[:, 0] > 0
    out["mask_inside_error"] = float(np.abs(got[inside] - source_top[inside]).max())
    out["mask_outside_error"] = float(np.abs(got[~inside] - 0.3).max())
    out["mask_missing"] = checked_call(bpy.ops.object.ib_transfer_groups, output_suffix="_k", mask_group="nowhere")
    # a locked output group, rows not normalized: left exactly as it was, the other groups written
    locked = target.vertex_groups.new(name="top_l")
    locked.add(list(range(len(co))), 0.3, 'REPLACE')
    locked.lock_weight = True
    out["locked"] = call(bpy.ops.object.ib_transfer_groups, output_suffix="_l", partition='OFF', normalize=False, mask_group="")
    out["locked_top"] = float(np.abs(weights(target, "top_l") - np.float32(0.3)).max())
    out["locked_band_error"] = float(np.abs(weights(target, "band_l") - source_top).max())
    out["locked_recorded"] = sorted(json.loads(target.get("ib_outputs", "{}")))
    # every output group locked: refused, nothing changed
    for name in ("band_l", "bottom_l", "side_l"):
        target.vertex_groups[name].lock_weight = True
    out["all_locked"] = checked_call(bpy.ops.object.ib_transfer_groups, output_suffix="_l", replace_existing=True)


# 8. The first run: From Selection.


def rig_source(source, bone_names) -> object:
    """An armature with one deforming bone per name, deforming ``source`` through an Armature modifier."""
    data = bpy.data.armatures.new("SphereRig")
    rig = bpy.data.objects.new("SphereRig", data)
    bpy.context.scene.collection.objects.link(rig)
    scenes.select(rig)
    bpy.ops.object.mode_set(mode='EDIT')
    for i, name in enumerate(bone_names):
        bone = data.edit_bones.new(name)
        bone.head, bone.tail = (0.0, 0.0, 0.2 * i), (0.0, 0.0, 0.2 * i + 0.1)
    bpy.ops.object.mode_set(mode='OBJECT')
    modifier = source.modifiers.new("Armature", 'ARMATURE')
    modifier.object = rig
    return rig


def uv_sphere(name: str, location) -> object:
    """A UV sphere over the icosphere's surface: another topology, so the method's spatial map runs."""
    bpy.ops.mesh.primitive_uv_sphere_add(segments=32, ring_count=16, radius=1.0, location=location)
    obj = bpy.context.active_object
    obj.name = name
    return obj


def first_run(out: dict) -> None:
    source, _target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = bpy.context.scene.ib_settings
    out["default_preset"] = s.preset
    plain = uv_sphere("Plain", (0.0, 0.0, 0.0))
    scenes.select(source, plain)
    out["unrigged"] = call(bpy.ops.object.ib_transfer_groups)
    out["unrigged_groups"] = sorted(g.name for g in plain.vertex_groups)
    out["unrigged_settings"] = [s.preset, s.keep_names, s.copy_armature]
    rig_source(source, GROUPS)
    garment = uv_sphere("Garment", (0.0, 0.0, 0.0))
    paint = garment.data.color_attributes.new("Paint", 'FLOAT_COLOR', 'POINT')
    garment.data.color_attributes.active_color = paint
    scenes.select(source, garment)
    out["rigged"] = call(bpy.ops.object.ib_transfer_groups)
    w = np.stack([weights(garment, g) if garment.vertex_groups.get(g) else np.zeros(len(garment.data.vertices))
                  for g in GROUPS], axis=1)
    details = (out["rigged"]["report"] or {}).get("details") or {}
    out["rigged_result"] = {
        "groups": sorted(g.name for g in garment.vertex_groups),
        "map": details.get("targets", {}).get("Garment", {}).get("map", {}).get("mode"),
        "sum_error": float(np.abs(w.sum(axis=1) - 1.0).max()),
        "most_per_vertex": int((w > 0).sum(axis=1).max()),
        "armature": [m.object.name for m in garment.modifiers if m.type == 'ARMATURE' and m.object],
        "active_color": garment.data.color_attributes.active_color_name,
        "scene": [s.preset, s.keep_names, s.replace_existing, s.copy_armature],
    }
    # a rerun: the groups exist and Replace Existing is off, so nothing is changed and the message says how
    out["rerun"] = checked_call(bpy.ops.object.ib_transfer_groups)
    out["rerun_replacing"] = call(bpy.ops.object.ib_transfer_groups, replace_existing=True)
    out["rerun_replacing_groups"] = sorted(g.name for g in garment.vertex_groups)
    out["preset_after_given"] = s.preset  # a setting given with the call is an edit by hand
    # picked in the panel, From Selection sets the rigging values at once
    s.keep_names = False
    scenes.select(source)
    s.preset = 'FROM_SELECTION'
    out["picked"] = [s.keep_names, s.normalize, s.copy_armature, s.replace_existing]
    sidebar = importlib.import_module(f"{MODULE}.panels.sidebar")
    log = drawn(sidebar.VIEW3D_PT_ib_main.draw, bpy.context)
    out["main_unknown"] = sorted({e[1] for e in log if not e[2]})
    out["main_labels"] = [e[1] for e in log if e[0] == "label"]


def run(library_path: str = "") -> dict:
    """Each part on its own scene; a part that raises records its error (its tests then fail) and the others still run."""
    import traceback

    bpy.ops.preferences.addon_enable(module=MODULE)
    out: dict = {}
    parts = (redo, levels, presets, menus, preview, mix_and_mask, lambda o: batches(o, library_path), first_run)
    for name, part in zip(("redo", "levels", "presets", "menus", "preview", "mix_and_mask", "batches", "first_run"), parts):
        out[name] = {}
        try:
            part(out[name])
        except Exception:
            out[name]["crash"] = traceback.format_exc()
        if bpy.context.object is not None and bpy.context.object.mode != 'OBJECT':
            bpy.ops.object.mode_set(mode='OBJECT')
    return out
