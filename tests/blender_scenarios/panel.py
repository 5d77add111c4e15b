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


# The checks, run in this process on what the parts above recorded (``out``); each is named after the
# behaviour it asserts, and tests/test_blender_panel.py asks for it by that name.

#: The groups of the sphere scene, sorted.
SORTED_GROUPS = sorted(GROUPS)


def every_part_ran_to_its_end(out):
    crashed = {name: part['crash'] for name, part in out.items() if 'crash' in part}
    assert not crashed, crashed


def the_operator_mirrors_every_setting_and_does_not_save_its_own(out):
    redo = out["redo"]
    assert len(redo["mirrored"]) > 30 and redo["missing_on_operator"] == []
    assert redo["skip_save"] == []  # a call without properties takes the scene's, not the last call's


def a_call_takes_the_scenes_settings_and_the_scene_remembers_the_call(out):
    redo = out["redo"]
    assert redo["from_scene"]["result"] == ["FINISHED"] and redo["from_scene_values"] == [0.0, 1.0]  # scene: Hard
    assert redo["given"]["result"] == ["FINISHED"]
    assert redo["scene_after_given"] == ["_given", "SOFT", 0.5]
    assert redo["again"]["result"] == ["FINISHED"] and redo["again_values"] == [0.0, 1.0]


def a_failed_run_leaves_the_scene_and_its_settings(out):
    redo = out["redo"]
    assert redo["failed"]["result"] == ["CANCELLED"] and redo["failed"]["unchanged"]
    assert redo["settings_after_failure"]


def adjusting_the_last_run_replaces_its_result(out):
    redo = out["redo"]["redo"]
    assert redo["results"] == [["FINISHED"], ["FINISHED"]]
    assert redo["hard_values"] == [0.0, 1.0] and redo["scene_weight_mode"] == "HARD"


def basis_and_advanced_start_closed_under_the_main_panel(out):
    levels = out["levels"]
    assert levels["closed"]["VIEW3D_PT_ib_basis"] == ["DEFAULT_CLOSED"]
    assert levels["closed"]["VIEW3D_PT_ib_advanced"] == ["DEFAULT_CLOSED"]
    assert levels["closed"]["VIEW3D_PT_ib_main"] == []
    assert levels["parents"]["VIEW3D_PT_ib_groups"] == levels["parents"]["VIEW3D_PT_ib_map"] == "VIEW3D_PT_ib_advanced"
    assert levels["parents"]["VIEW3D_PT_ib_skin"] == "VIEW3D_PT_ib_advanced"


def the_main_panel_holds_the_artists_choices_only(out):
    levels = out["levels"]
    assert levels["main_props"] == [
        "collection", "group_selection", "landmark_name", "map_mode", "preset", "source_object", "use_landmarks",
    ]
    assert levels["main_operators"] == ["object.ib_mark_landmark", "object.ib_transfer_groups"]
    for name in ("taus", "gamma", "sample_ratio", "k_source", "k_target", "coefficients", "rho", "seed", "max_samples"):
        assert name in levels["basis_props"], name
    assert levels["unknown"] == []
    for name in ("mix_mode", "mix_factor", "mask_group", "keep_names", "normalize", "limit_total", "clean", "stop_on_failure",
                 "partition", "deform_only", "copy_armature", "surface_distance", "surface_angle", "smoothing"):
        assert name in levels["drawn_anywhere"], name


def labels_and_tooltips_are_plain_language(out):
    assert out["levels"]["jargon"] == []
    assert not any("basis of" in line for line in out["levels"]["report_lines"])


def the_redo_panel_draws_the_operators_properties(out):
    levels = out["levels"]
    assert levels["redo_unknown"] == []
    for name in ("preset", "source", "collection", "map_mode", "mix_mode", "weight_mode", "keep_names"):
        assert name in levels["redo_drawn"], name


def each_preset_sets_its_values_and_an_edit_makes_it_custom(out):
    presets = out["presets"]
    assert set(presets["preset_items"]) == {"FROM_SELECTION", "CUSTOM", "SAME_MESH", "REMESHED", "OTHER_BODY", "CLOTHING",
                                            "SEGMENTS"}
    assert all(len(text) > 30 for key, text in presets["preset_items"].items() if key != "CUSTOM")
    assert all(presets["preset_applied"].values()), presets["preset_applied"]
    assert presets["edited_preset"] == "CUSTOM"


def a_rigging_preset_keeps_names_replaces_groups_and_finishes_skin_weights(out):
    presets = out["presets"]
    assert presets["rig"]["result"] == ["FINISHED"], presets["rig"]["error"]
    rig = presets["rig_result"]
    assert rig["map"] == "spatial"  # another topology: the method ran, no identity copy
    assert rig["groups"] == SORTED_GROUPS  # the source's names, the old 'top' replaced rather than doubled
    assert rig["top_changed"] > 0.5
    assert rig["row_sums"] == [1.0]  # normalized on every vertex
    assert rig["smallest"] > 0
    assert "IB Weights" in rig["colors"]
    assert rig["active"] == rig["render"] == "Paint"  # the asset's own colors stay
    assert presets["rig_rerun"]["result"] == ["FINISHED"] and presets["rig_rerun_groups"] == SORTED_GROUPS
    limited = presets["rig_rerun_limited"]
    assert limited["most_per_vertex"] <= 2 and limited["row_sums"] == [1.0]


def the_segments_preset_shows_its_colors_at_once(out):
    presets = out["presets"]
    assert presets["segments"]["result"] == ["FINISHED"]
    colors = presets["segments_colors"]
    assert colors["active"] == colors["render"] == "IB Segments"
    assert colors["viewports"] and set(colors["viewports"]) == {"VERTEX"}


def a_rerun_replaces_the_color_attribute_it_wrote_but_not_another(out):
    presets = out["presets"]
    assert presets["own_color_first"]["result"] == ["FINISHED"]
    assert presets["own_color_rerun"]["result"] == ["FINISHED"], presets["own_color_rerun"]["error"]
    foreign = presets["foreign_color"]
    assert foreign["result"] == ["CANCELLED"] and foreign["unchanged"] and "already has an attribute" in foreign["error"]


def a_failing_target_is_reported_and_skipped_while_the_others_are_done(out):
    batches = out["batches"]
    batch = batches["batch"]
    assert batch["result"] == ["FINISHED"], batch["error"]
    assert batches["batch_groups"] == {"Target": [g + "_b" for g in SORTED_GROUPS], "Target2": [g + "_b" for g in SORTED_GROUPS]}
    assert batches["batch_failed_unchanged"]
    outcomes = batch["report"]["details"]["outcomes"]
    assert outcomes["Target"] == outcomes["Target2"] == "done"
    assert outcomes["Taken"].startswith("skipped") and "already has the vertex group(s) 'top_b'" in outcomes["Taken"]
    assert outcomes["Tiny"].startswith("skipped") and "must be smaller than" in outcomes["Tiny"]
    messages = batch["report"]["messages"]
    for name in ("Target", "Target2", "Taken", "Tiny"):
        assert any(f"'{name}'" in line for line in messages), name
    assert "Transferred to 2 of 4 targets" in messages[-1]
    panel = {row["target"]: row["status"] for row in batches["last_transfer"]["targets"]}
    assert panel == {"Target": "done", "Target2": "done", "Taken": "skipped", "Tiny": "skipped"}


def stop_at_first_failure_cancels_and_changes_nothing(out):
    stop = out["batches"]["stop"]
    assert stop["result"] == ["CANCELLED"] and stop["unchanged"]
    all_failed = out["batches"]["all_failed"]
    assert all_failed["result"] == ["CANCELLED"] and all_failed["unchanged"]
    assert "no target could be done" in all_failed["error"]


def a_collection_gives_the_targets(out):
    batches = out["batches"]
    assert batches["collection"]["result"] == ["FINISHED"], batches["collection"]["error"]
    assert batches["collection_groups"] == [g + "_col" for g in SORTED_GROUPS]


def the_operator_is_in_the_link_transfer_and_weights_menus(out):
    menus = out["menus"]["menus"]
    assert menus["VIEW3D_MT_make_links"]["label"] == "Link/Transfer Data"
    assert menus["VIEW3D_MT_paint_weight"]["label"] == "Weights"
    for menu in menus.values():
        assert menu["appended"] and "object.ib_transfer_groups" in menu["operators"]


def weight_paint_sends_the_selected_meshs_groups_to_the_active_one(out):
    menus = out["menus"]
    assert menus["weight_paint"]["result"] == ["FINISHED"], menus["weight_paint"]["error"]
    assert menus["weight_paint_mode"] == "WEIGHT_PAINT"
    assert menus["weight_paint_groups"] == [g + "_wp" for g in SORTED_GROUPS] and menus["weight_paint_source_groups"] == []
    refused = menus["weight_paint_no_source"]
    assert refused["result"] == ["CANCELLED"] and refused["unchanged"] and "Weight Paint" in refused["error"]


def the_source_field_names_the_source(out):
    menus = out["menus"]
    assert menus["source_field"]["result"] == ["FINISHED"], menus["source_field"]["error"]
    assert menus["source_field_groups"] == [g + "_field" for g in SORTED_GROUPS]


def the_panel_shows_what_automatic_chose_and_why_and_the_maps_figures(out):
    auto = out["preview"]["auto_summary"]["targets"][0]
    assert auto["status"] == "done" and auto["map_mode"] == "spatial" and auto["why"] == "the surfaces overlap"
    intrinsic = out["preview"]["intrinsic_summary"]["targets"][0]
    assert intrinsic["map_mode"] == "intrinsic" and intrinsic["why"] == ""
    for key in ("coverage", "stretch", "trusted", "received"):
        assert intrinsic[key] is not None, key
    assert 0 < intrinsic["trusted"] < 1 and intrinsic["warnings"]
    panel = out["preview"]["result_panel"]
    assert panel["poll"] and panel["unknown"] == []


def the_trust_preview_is_a_color_attribute_that_does_not_take_the_active_color(out):
    preview = out["preview"]
    trust = preview["trust"]
    assert trust["domain"] == "POINT" and trust["active_after_run"] == "Own"
    assert trust["red_is_one_minus_green"] < 1e-6 and 0.0 <= trust["range"][0] < trust["range"][1] <= 1.0
    assert preview["show"]["result"] == ["FINISHED"] and preview["shown"] == "IB Map Trust"
    assert preview["clear"]["result"] == ["FINISHED"] and preview["after_clear"] == ["Own", ["IB Segments", "Own"]]


def select_untrusted_vertices_selects_them_in_edit_mode(out):
    preview = out["preview"]
    for threshold in ("0.999", "0.5"):
        assert preview[f"select_{threshold}"]["result"] == ["FINISHED"]
        assert preview[f"select_{threshold}_mode"] == "EDIT"
        assert preview[f"select_{threshold}_matches"]
    assert 0 < preview["select_0.5_count"] < preview["select_0.999_count"]
    refused = preview["select_without_trust"]
    assert refused["result"] == ["CANCELLED"] and refused["unchanged"]


def mix_modes_combine_with_the_targets_weights(out, case):
    mixed = out["mix_and_mask"]["mix"][case]
    assert mixed["result"] == ["FINISHED"]
    assert mixed["error"] < 1e-5  # float32 in Blender
    assert mixed["changed"] > 0.01


def the_mask_limits_which_target_vertices_receive_weights(out):
    mix = out["mix_and_mask"]
    assert mix["mask"]["result"] == ["FINISHED"]
    assert mix["mask_inside_error"] < 1e-5 and mix["mask_outside_error"] < 1e-5
    missing = mix["mask_missing"]
    assert missing["result"] == ["CANCELLED"] and missing["unchanged"] and "Only Group" in missing["error"]


def a_locked_output_group_is_left_as_it_was_and_named(out):
    mix = out["mix_and_mask"]
    assert mix["locked"]["result"] == ["FINISHED"], mix["locked"]["error"]
    assert mix["locked_top"] == 0.0 and mix["locked_band_error"] < 1e-5
    assert "top_l" not in mix["locked_recorded"] and "band_l" in mix["locked_recorded"]
    messages = mix["locked"]["report"]["messages"]
    assert any(line.startswith("Warning (Target): the locked group(s) 'top_l' were left as they were") for line in messages)
    assert mix["locked"]["report"]["details"]["targets"]["Target"]["locked"]["left"] == ["top_l"]
    refused = mix["all_locked"]
    assert refused["result"] == ["CANCELLED"] and refused["unchanged"] and "are locked" in refused["error"]


def the_first_run_names_results_with_the_suffix_only_for_a_source_without_an_armature(out):
    first = out["first_run"]
    assert first["default_preset"] == "FROM_SELECTION"
    assert first["unrigged"]["result"] == ["FINISHED"], first["unrigged"]["error"]
    assert first["unrigged_groups"] == sorted(g + "_ib" for g in SORTED_GROUPS)
    assert first["unrigged_settings"] == ["FROM_SELECTION", False, False]


def the_first_run_from_a_rigged_source_gives_skin_weights_the_armature_finds(out):
    first = out["first_run"]
    assert first["rigged"]["result"] == ["FINISHED"], first["rigged"]["error"]
    rigged = first["rigged_result"]
    assert rigged["map"] == "spatial"  # another topology: the method ran
    assert rigged["groups"] == sorted(SORTED_GROUPS)  # the bones' names, no suffix
    assert rigged["sum_error"] < 1e-6 and rigged["most_per_vertex"] <= 4
    assert rigged["armature"] == ["SphereRig"] and rigged["active_color"] == "Paint"
    assert rigged["scene"] == ["FROM_SELECTION", True, False, True]


def a_rerun_replaces_existing_groups_only_when_asked(out):
    first = out["first_run"]
    rerun = first["rerun"]
    assert rerun["result"] == ["CANCELLED"] and rerun["unchanged"]
    assert "already has the vertex group(s) 'top', 'bottom', 'side', 'band'" in rerun["error"] and "enable Replace Existing" in rerun["error"]
    assert first["rerun_replacing"]["result"] == ["FINISHED"], first["rerun_replacing"]["error"]
    assert first["rerun_replacing_groups"] == sorted(SORTED_GROUPS)
    assert first["preset_after_given"] == "CUSTOM"


def picking_from_selection_sets_the_rigging_values_and_the_panel_says_why(out):
    first = out["first_run"]
    assert first["picked"] == [True, True, True, False]
    assert first["main_unknown"] == []
    assert "Skin weights: SphereRig deforms Source, names kept" in first["main_labels"]


#: The mix cases of :func:`mix_and_mask`, one check each.
MIX_CASES = ["REPLACE_1.0", "MULTIPLY_1.0", "ADD_0.5", "BLEND_0.25", "MULTIPLY_0.5"]


def scenario_panel(check, library_path: str = "") -> None:
    out = run(library_path)
    for function in (
        every_part_ran_to_its_end,
        the_operator_mirrors_every_setting_and_does_not_save_its_own,
        a_call_takes_the_scenes_settings_and_the_scene_remembers_the_call,
        a_failed_run_leaves_the_scene_and_its_settings,
        adjusting_the_last_run_replaces_its_result,
        basis_and_advanced_start_closed_under_the_main_panel,
        the_main_panel_holds_the_artists_choices_only,
        labels_and_tooltips_are_plain_language,
        the_redo_panel_draws_the_operators_properties,
        each_preset_sets_its_values_and_an_edit_makes_it_custom,
        a_rigging_preset_keeps_names_replaces_groups_and_finishes_skin_weights,
        the_segments_preset_shows_its_colors_at_once,
        a_rerun_replaces_the_color_attribute_it_wrote_but_not_another,
        a_failing_target_is_reported_and_skipped_while_the_others_are_done,
        stop_at_first_failure_cancels_and_changes_nothing,
        a_collection_gives_the_targets,
        the_operator_is_in_the_link_transfer_and_weights_menus,
        weight_paint_sends_the_selected_meshs_groups_to_the_active_one,
        the_source_field_names_the_source,
        the_panel_shows_what_automatic_chose_and_why_and_the_maps_figures,
        the_trust_preview_is_a_color_attribute_that_does_not_take_the_active_color,
        select_untrusted_vertices_selects_them_in_edit_mode,
        the_mask_limits_which_target_vertices_receive_weights,
        a_locked_output_group_is_left_as_it_was_and_named,
        the_first_run_names_results_with_the_suffix_only_for_a_source_without_an_armature,
        the_first_run_from_a_rigged_source_gives_skin_weights_the_armature_finds,
        a_rerun_replaces_existing_groups_only_when_asked,
        picking_from_selection_sets_the_rigging_values_and_the_panel_says_why,
    ):
        check.run(function.__name__, function, out)
    for case in MIX_CASES:
        check.run(f"mix_modes_combine_with_the_targets_weights[{case}]", mix_modes_combine_with_the_targets_weights, out, case)
