"""The sidebar drawn headless in each state of its switches, and the operators of its lists."""

from __future__ import annotations

import importlib

import bpy

import scenes
from common import MODULE, Checks, enable, settings


class RecordingLayout:
    """Stands in for ``UILayout`` when drawing panels headless: checks every property and operator named."""

    def __init__(self, log: list):
        self.log = log

    def __getattr__(self, name):
        if name in ("row", "column", "box", "split", "column_flow"):
            return lambda *args, **kwargs: RecordingLayout(self.log)
        return lambda *args, **kwargs: None

    def __setattr__(self, name, value):
        object.__setattr__(self, name, value)

    def prop(self, data, name, **kwargs):
        self.log.append(("prop", name, name in data.bl_rna.properties))

    def operator(self, idname, **kwargs):
        category, name = idname.split(".")
        known = hasattr(bpy.types, f"{category.upper()}_OT_{name}")
        self.log.append(("operator", idname, known))
        properties = getattr(getattr(bpy.ops, category), name).get_rna_type().properties if known else {}
        return OperatorSettings(self.log, idname, properties)

    def template_list(self, list_type, list_id, data, prop, active_data, active_prop, **kwargs):
        ok = hasattr(bpy.types, list_type) and prop in data.bl_rna.properties and active_prop in active_data.bl_rna.properties
        self.log.append(("template_list", prop, ok))


class OperatorSettings:
    """Stands in for the properties ``layout.operator`` returns: checks that each one set exists."""

    def __init__(self, log: list, idname: str, properties):
        object.__setattr__(self, "_seen", (log, idname, properties))

    def __setattr__(self, name, value):
        log, idname, properties = self._seen
        log.append(("operator property", f"{idname}.{name}", name in properties))


PANELS = ("VIEW3D_PT_ib_main", "VIEW3D_PT_ib_basis", "VIEW3D_PT_ib_map", "VIEW3D_PT_ib_groups")


def scenario_panels(check: Checks) -> None:
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=2)
    scenes.select(source, target)
    module = importlib.import_module(f"{MODULE}.panels.sidebar")
    s = settings()
    log = []
    for selection in ("ALL", "LIST", "FILTER"):
        s.group_selection = selection
        for name in PANELS:
            holder = type("Holder", (), {"layout": RecordingLayout(log)})()
            getattr(module, name).draw(holder, bpy.context)

    @check
    def sidebar_draws_only_known_properties_and_operators():
        assert all(hasattr(bpy.types, name) for name in PANELS)
        unknown = sorted({entry[1] for entry in log if not entry[2]})
        assert unknown == [], unknown
        drawn = {entry[1] for entry in log}
        for name in ("object.ib_transfer_groups", "object.ib_approximate_groups", "object.ib_compute_basis",
                     "object.ib_clear_cache", "taus", "gamma", "k_source", "k_target", "map_mode", "weight_mode",
                     "group_filter", "group_list", "output_suffix", "replace_existing", "use_color_attribute", "mesh_source",
                     "object.ib_mark_landmark", "object.ib_mark_landmark.landmark_name", "landmark_name"):
            assert name in drawn, name

    def taus():
        return [round(t.value, 6) for t in s.taus]

    @check
    def the_spread_list_adds_removes_and_resets():
        bpy.ops.scene.ib_tau_add()
        assert taus() == [0.001, 0.005, 0.01]  # added to an empty list: the paper's three first
        bpy.ops.scene.ib_tau_add()
        assert taus() == [0.001, 0.005, 0.01, 0.02]
        s.taus_index = 0
        bpy.ops.scene.ib_tau_remove()
        assert taus() == [0.005, 0.01, 0.02]
        bpy.ops.scene.ib_taus_reset()
        assert taus() == [0.001, 0.005, 0.01]

    @check
    def the_group_list_loads_the_sources_groups_keeping_choices():
        s.group_list.add().name = "top"
        s.group_list[0].use = False
        bpy.ops.scene.ib_group_list_load()
        items = [(item.name, item.use) for item in s.group_list]
        assert [name for name, _ in items] == ["top", "bottom", "side", "band", "landmark_north", "landmark_south"], items
        assert dict(items)["top"] is False and dict(items)["bottom"] is True
