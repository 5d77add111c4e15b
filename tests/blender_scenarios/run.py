"""Scenarios run in a fresh Python process with the real ``bpy`` module.

    python run.py SCENARIO [ARGS...]

``BLENDER_USER_RESOURCES`` must point at the isolated user folder before
this starts (the caller sets it). The last line printed is
``IB_RESULT <json>``, which the pytest side asserts on.
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from pathlib import Path

import bpy
import numpy as np
from mathutils import Vector

sys.path.insert(0, str(Path(__file__).resolve().parent))
import scenes  # noqa: E402

PACKAGE = "indicator_basis_transfer"
MODULE = f"bl_ext.user_default.{PACKAGE}"


def enable() -> None:
    bpy.ops.preferences.addon_enable(module=MODULE)


def core(name: str):
    """A module of the installed extension's core (``ib_addon``)."""
    return importlib.import_module(f"{MODULE}.ib_addon.{name}")


def settings():
    return bpy.context.scene.ib_settings


def call(operator, *args, **properties) -> dict:
    """Run an operator; an ERROR report surfaces as RuntimeError in scripts."""
    bpy.context.window_manager.ib_last_report = ""
    start = time.perf_counter()
    try:
        result, error = sorted(operator(*args, **properties)), None
    except RuntimeError as exc:
        result, error = ["CANCELLED"], str(exc)
    raw = bpy.context.window_manager.ib_last_report
    return {
        "result": result,
        "error": error,
        "report": json.loads(raw) if raw else None,
        "seconds": round(time.perf_counter() - start, 3),
    }


def checked_call(operator, *args, **properties) -> dict:
    """A call whose scene must stay unchanged (for failures): records both snapshots."""
    before = scenes.snapshot()
    out = call(operator, *args, **properties)
    out["unchanged"] = scenes.snapshot() == before
    return out


def weights_summary(obj, names) -> dict:
    out = {}
    for name in names:
        if obj.vertex_groups.get(name) is None:
            out[name] = None
            continue
        w = scenes.group_weights(obj, name)
        out[name] = {"min": float(w.min()), "max": float(w.max()), "sum": float(w.sum()), "values": sorted(set(np.round(w, 6).tolist()))[:5]}
    return out


def color_summary(obj, name: str, group_names: list[str]) -> dict | None:
    """The attribute's layout, and how far its colors are from the core's rendering of the groups."""
    mesh = obj.data
    attribute = mesh.color_attributes.get(name)
    if attribute is None:
        return None
    colors = np.empty(len(attribute.data) * 4, dtype=np.float32)
    attribute.data.foreach_get("color", colors)
    colors = colors.reshape(-1, 4)
    weights = np.stack([scenes.group_weights(obj, g) for g in group_names], axis=1)
    output = core("colors")
    expected = output.segment_colors(weights)
    palette = output.group_palette(len(group_names))
    return {
        "domain": attribute.domain,
        "data_type": attribute.data_type,
        "active": mesh.color_attributes.active_color_name,
        "render": mesh.color_attributes[mesh.color_attributes.render_color_index].name,
        "count": len(attribute.data),
        "max_difference": float(np.abs(colors - expected).max()),
        "distinct_group_colors": int(len({tuple(np.round(c, 4)) for c in palette})),
        "alpha_min": float(colors[:, 3].min()),
    }


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.corrcoef(a, b)[0, 1])


# Scenarios.


def scenario_install(zip_path: str) -> dict:
    result = sorted(bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True))
    repo = next(r for r in bpy.context.preferences.extensions.repos if r.module == "user_default")
    package = Path(repo.directory) / PACKAGE
    site = Path(repo.directory).parent / ".local" / "lib" / "python3.11" / "site-packages"
    return {
        "result": result,
        "enabled": MODULE in bpy.context.preferences.addons,
        "files": sorted(str(p.relative_to(package)) for p in package.rglob("*") if p.is_file() and "__pycache__" not in p.parts),
        "site_packages": sorted(p.name for p in site.iterdir()) if site.is_dir() else [],
        "operators": [hasattr(bpy.types, c) for c in ("OBJECT_OT_ib_compute_basis", "OBJECT_OT_ib_approximate_groups", "OBJECT_OT_ib_transfer_groups", "OBJECT_OT_ib_clear_cache", "OBJECT_OT_ib_mark_landmark")],
    }


def sphere_settings() -> None:
    s = settings()
    s.k_source = 30
    s.k_target = 30
    s.sample_ratio = 0.1


GROUPS = ["top", "bottom", "side", "band"]


def scenario_operators() -> dict:
    import scipy

    enable()
    out = {"scipy": [scipy.__version__, scipy.__file__]}
    source, target, target2 = scenes.sphere_scene()
    sphere_settings()
    s = settings()
    out["defaults"] = {
        "taus": len(s.taus), "gamma": s.gamma, "map_mode": s.map_mode, "suffix": s.output_suffix,
        "replace": s.replace_existing, "weight_mode": s.weight_mode, "color": s.use_color_attribute,
        "mesh_source": s.mesh_source, "coefficients": s.coefficients, "group_selection": s.group_selection,
        "output_rule": s.output_rule, "automatic_landmarks": s.automatic_landmarks,
        "both_directions": s.both_directions, "proxy": s.proxy, "swap_sides": s.swap_sides,
    }

    scenes.select(source, target)
    for tau in (0.001, 0.005, 0.01):
        s.taus.add().value = tau
    s.gamma = 0.7
    out["basis"] = call(bpy.ops.object.ib_compute_basis)
    out["basis_again"] = call(bpy.ops.object.ib_compute_basis)
    s.gamma = 0.6
    out["basis_new_gamma"] = call(bpy.ops.object.ib_compute_basis)
    moved = scenes.positions(target)
    moved[0] += 0.05
    scenes.set_positions(target, moved)
    out["basis_moved_vertex"] = call(bpy.ops.object.ib_compute_basis)
    moved[0] -= 0.05
    scenes.set_positions(target, moved)
    s.gamma = 0.7

    scenes.select(source, target, target2)
    out["transfer"] = call(bpy.ops.object.ib_transfer_groups)
    outputs = [g + "_ib" for g in GROUPS]
    out["targets"] = {}
    for obj in (target, target2):
        out["targets"][obj.name] = {
            "groups": [g.name for g in obj.vertex_groups],
            "weights": weights_summary(obj, outputs),
            "colors": color_summary(obj, "IB Segments", outputs),
            "correlation": {g: correlation(scenes.group_weights(source, g), scenes.group_weights(obj, g + "_ib")) for g in GROUPS},
        }
    out["source_after_transfer"] = [g.name for g in source.vertex_groups]

    # Existing outputs: refused unless Replace Existing is on.
    out["transfer_again"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.replace_existing = True
    before = scenes.weights_digest(target)
    out["transfer_replace"] = call(bpy.ops.object.ib_transfer_groups)
    out["replace_groups"] = [g.name for g in target.vertex_groups]
    out["replace_same_weights"] = scenes.weights_digest(target) == before
    s.replace_existing = False
    s.use_color_attribute = False

    # Weight modes.
    for mode, suffix in (("HARD", "_hard"), ("PARTITION", "_part")):
        s.weight_mode, s.output_suffix = mode, suffix
        scenes.select(source, target)
        result = call(bpy.ops.object.ib_transfer_groups)
        w = np.stack([scenes.group_weights(target, g + suffix) for g in GROUPS], axis=1)
        out[mode.lower()] = {
            "result": result["result"],
            "values": sorted(set(np.round(w, 6).ravel().tolist())),
            "max_row_sum": float(w.sum(axis=1).max()),
            "covered": float((w.sum(axis=1) > 0).mean()),
        }
    s.weight_mode = 'SOFT'

    # Output rules: the default hybrid copies the groups through the identity; the paper's rule approximates them.
    out["rules"] = {"hybrid_difference": max(
        float(np.abs(scenes.group_weights(source, g) - scenes.group_weights(target, g + "_ib")).max()) for g in GROUPS
    )}
    s.output_rule, s.output_suffix = 'IB', "_paper"
    scenes.select(source, target)
    out["rules"]["ib_result"] = call(bpy.ops.object.ib_transfer_groups)["result"]
    out["rules"]["ib_difference"] = max(
        float(np.abs(scenes.group_weights(source, g) - scenes.group_weights(target, g + "_paper")).max()) for g in GROUPS
    )
    out["rules"]["ib_correlation"] = min(
        correlation(scenes.group_weights(source, g), scenes.group_weights(target, g + "_paper")) for g in GROUPS
    )
    s.output_rule, s.output_suffix = 'HYBRID', "_ib"

    # Group selection.
    s.group_selection, s.group_filter, s.output_suffix = 'FILTER', "b*", "_f"
    scenes.select(source, target)
    out["filter"] = call(bpy.ops.object.ib_transfer_groups)
    out["filter_groups"] = sorted(g.name for g in target.vertex_groups if g.name.endswith("_f"))
    s.group_selection, s.output_suffix = 'LIST', "_l"
    item = s.group_list.add()
    item.name = "side"
    out["list"] = call(bpy.ops.object.ib_transfer_groups)
    out["list_groups"] = sorted(g.name for g in target.vertex_groups if g.name.endswith("_l"))
    s.group_selection = 'ALL'

    # Map modes: one the core offers runs; the same one taken out of the core's list is refused by the core,
    # and the refusal reaches the user with the scene unchanged.
    correspondence = core("correspondence")
    offered = correspondence.MAP_MODES
    out["core_map_modes"] = list(offered)
    s.map_mode, s.output_suffix = 'SPATIAL', "_sp"
    out["spatial"] = checked_call(bpy.ops.object.ib_transfer_groups)
    correspondence.MAP_MODES = tuple(mode for mode in offered if mode != "spatial")
    s.output_suffix = "_sp_missing"
    try:
        out["spatial_missing"] = checked_call(bpy.ops.object.ib_transfer_groups)
    finally:
        correspondence.MAP_MODES = offered
    s.map_mode, s.output_suffix = 'IDENTITY', "_ib"

    # Evaluated mesh: a modifier that adds vertices cannot be written back; one that keeps them can, and the
    # method then works on the deformed mesh (the paper's rule through an intrinsic map, which the bend changes).
    s.mesh_source, s.output_suffix = 'EVALUATED', "_eval"
    subsurf = target.modifiers.new("Subdivision", 'SUBSURF')
    out["evaluated_subsurf"] = checked_call(bpy.ops.object.ib_transfer_groups)
    target.modifiers.remove(subsurf)
    s.map_mode, s.output_rule = 'INTRINSIC', 'IB'
    bent = target.modifiers.new("Bend", 'SIMPLE_DEFORM')
    bent.deform_method, bent.angle = 'BEND', 2.0
    scenes.select(source, target)
    out["evaluated_twist"] = call(bpy.ops.object.ib_transfer_groups)
    out["evaluated_groups"] = sorted(g.name for g in target.vertex_groups if g.name.endswith("_eval"))
    s.mesh_source, s.output_suffix = 'BASE', "_base"
    out["base_intrinsic"] = call(bpy.ops.object.ib_transfer_groups)
    target.modifiers.remove(bent)
    out["evaluated_against_base"] = max(
        float(np.abs(scenes.group_weights(target, g + "_eval") - scenes.group_weights(target, g + "_base")).max()) for g in GROUPS
    )
    s.map_mode, s.output_rule, s.output_suffix = 'IDENTITY', 'HYBRID', "_ib"

    # Approximation on the active mesh.
    s.use_color_attribute = True
    scenes.select(source)
    out["approximate"] = call(bpy.ops.object.ib_approximate_groups)
    out["approximate_reference"] = core_approximation(source)
    out["approximate_weights"] = weights_summary(source, outputs)
    out["approximate_colors"] = color_summary(source, "IB Segments", outputs)
    out["approximate_correlation"] = {g: correlation(scenes.group_weights(source, g), scenes.group_weights(source, g + "_ib")) for g in GROUPS}

    out["clear_cache"] = call(bpy.ops.object.ib_clear_cache)

    # Invoked as from a button: in background mode it runs at once.
    s.output_suffix, s.use_color_attribute = "_inv", False
    scenes.select(source, target)
    out["invoke"] = call(bpy.ops.object.ib_transfer_groups, 'INVOKE_DEFAULT')
    out["invoke_groups"] = sorted(g.name for g in target.vertex_groups if g.name.endswith("_inv"))
    out["jobs"] = worker_jobs()

    # Transferred groups are ordinary inputs on their new mesh; approximations are not.
    s.group_selection, s.group_filter, s.output_suffix = 'FILTER', "*_ib", "_chain"
    scenes.select(target, target2)
    out["chain"] = call(bpy.ops.object.ib_transfer_groups)
    out["chain_groups"] = sorted(g.name for g in target2.vertex_groups if g.name.endswith("_chain"))
    scenes.select(source, target2)
    out["chain_from_approximations"] = checked_call(bpy.ops.object.ib_transfer_groups)
    return out


def core_approximation(obj) -> dict:
    """The same approximation computed by the core directly from the mesh's arrays."""
    from ib_addon import Settings, Shape, approximate_groups

    faces = []
    obj.data.calc_loop_triangles()
    faces = np.array([tuple(t.vertices) for t in obj.data.loop_triangles])
    world = np.array(obj.matrix_world)
    vertices = scenes.positions(obj) @ world[:3, :3].T + world[:3, 3]
    groups = {g: scenes.group_weights(obj, g) for g in GROUPS}
    settings = Settings(k=30, k_target=30, taus=(0.001, 0.005, 0.01), gamma=0.7, sample_ratio=0.1)
    report = approximate_groups(Shape(vertices, faces), groups, settings).report
    return {"parameters": report["parameters"], "errors": {g: report["groups"][g]["approximation_error"] for g in GROUPS}}


def worker_jobs() -> dict:
    """The worker-thread runner used in the UI: progress, completion and cancellation."""
    jobs = importlib.import_module(f"{MODULE}.operators.jobs")

    class Steps(jobs.Plan):
        def compute(self, progress):
            for i in range(50):
                progress("step", i / 50)
                time.sleep(0.01)
            return "done"

    finished = jobs.Job(Steps())
    finished.start()
    finished.thread.join(10)
    cancelled = jobs.Job(Steps())
    cancelled.start()
    time.sleep(0.05)
    cancelled.cancel_requested.set()
    cancelled.thread.join(10)
    return {
        "finished": [finished.finished, finished.outcome, finished.error is None, finished.fraction],
        "cancelled": [cancelled.finished, cancelled.outcome, type(cancelled.error).__name__, cancelled.fraction < 1.0],
        "modal": modal_runs(jobs),
    }


class FakeWindowManager:
    """Records what a modal operator asks of the window manager."""

    def __init__(self):
        self.calls = []
        self.ib_last_report = ""

    def event_timer_add(self, step, window=None):
        self.calls.append("timer_add")
        return "timer"

    def event_timer_remove(self, timer):
        self.calls.append("timer_remove")

    def modal_handler_add(self, operator):
        self.calls.append("modal_handler")

    def progress_begin(self, low, high):
        self.calls.append("progress_begin")

    def progress_update(self, value):
        self.calls.append(f"progress {value}")

    def progress_end(self):
        self.calls.append("progress_end")


class FakeWorkspace:
    def __init__(self, log):
        self.log = log

    def status_text_set(self, text):
        self.log.append(text)


def modal_runs(jobs) -> dict:
    """The UI path (invoke → worker thread → modal timer → apply), driven with stand-in context and events."""
    import threading
    from types import SimpleNamespace

    main_thread = threading.get_ident()

    class Steps(jobs.Plan):
        def compute(self, progress):
            self.compute_thread = threading.get_ident()
            for i in range(40):
                progress("step", i / 40)
                time.sleep(0.01)
            return "outcome"

        def apply(self, context, outcome):
            self.apply_thread = threading.get_ident()
            return [f"applied {outcome}"], {"outcome": outcome}

    class Runner(jobs.JobOperator):
        bl_idname = "TEST_OT_runner"
        bl_label = "Runner"

        def __init__(self):
            self.reports = []
            self.plan = Steps()

        def report(self, level, message):
            self.reports.append((sorted(level)[0], message))

        def prepare(self, context):
            return self.plan

    def drive(cancel_after: int | None):
        status = []
        context = SimpleNamespace(window="window", window_manager=FakeWindowManager(), workspace=FakeWorkspace(status))
        runner = Runner()
        first = runner.invoke(context, SimpleNamespace(type="NONE", value="NOTHING"))
        busy_while_running = jobs.busy()
        poll_while_running = bpy.ops.object.ib_transfer_groups.poll()
        result, ticks = None, 0
        while result is None or result == {'PASS_THROUGH'}:
            ticks += 1
            time.sleep(0.02)
            event = "ESC" if cancel_after is not None and ticks > cancel_after else "TIMER"
            result = runner.modal(context, SimpleNamespace(type=event, value="PRESS"))
            if ticks > 500:
                break
        return {
            "invoke": sorted(first),
            "busy_while_running": busy_while_running,
            "busy_after": jobs.busy(),
            "poll_while_running": poll_while_running,
            "poll_after": bpy.ops.object.ib_transfer_groups.poll(),
            "result": sorted(result),
            "reports": runner.reports,
            "calls": [c for c in context.window_manager.calls if not c.startswith("progress ")],
            "progress_updates": sum(c.startswith("progress ") for c in context.window_manager.calls),
            "status_cleared": status[-1] is None,
            "status_shown": any(text and "Esc to cancel" in text for text in status),
            "compute_on_worker": getattr(runner.plan, "compute_thread", main_thread) != main_thread,
            "apply_on_main": getattr(runner.plan, "apply_thread", None) == main_thread,
            "last_report": json.loads(context.window_manager.ib_last_report)["result"],
        }

    original = jobs.runs_synchronously
    jobs.runs_synchronously = lambda context: False
    try:
        return {"completed": drive(None), "cancelled": drive(3)}
    finally:
        jobs.runs_synchronously = original


def scenario_failures(library_path: str) -> dict:
    enable()
    source, target, target2 = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = settings()
    out = {}

    bpy.ops.object.empty_add()
    empty = bpy.context.active_object
    empty.name = "Empty"
    scenes.select(empty, target)
    out["non_mesh_source"] = checked_call(bpy.ops.object.ib_transfer_groups)
    out["non_mesh_approximate"] = checked_call(bpy.ops.object.ib_approximate_groups)
    scenes.select(source, empty)
    out["non_mesh_target"] = checked_call(bpy.ops.object.ib_transfer_groups)
    out["non_mesh_basis"] = checked_call(bpy.ops.object.ib_compute_basis)

    scenes.select(target, target2)
    target.vertex_groups.clear()
    out["no_source_groups"] = checked_call(bpy.ops.object.ib_transfer_groups)
    scenes.select(source)
    out["no_targets"] = checked_call(bpy.ops.object.ib_transfer_groups)

    points = scenes.mesh_object("Points", np.random.default_rng(0).normal(size=(20, 3)), [])
    scenes.select(source, points)
    out["no_faces_target"] = checked_call(bpy.ops.object.ib_transfer_groups)
    points.vertex_groups.new(name="g").add(list(range(20)), 1.0, 'REPLACE')
    scenes.select(points)
    out["no_faces_approximate"] = checked_call(bpy.ops.object.ib_approximate_groups)

    # Linked library data as target.
    linked = scenes.linked_copy(source, library_path)
    scenes.select(source, linked)
    out["linked_target"] = checked_call(bpy.ops.object.ib_transfer_groups)
    out["linked_is_linked"] = linked.library is not None

    # Edit mode.
    scenes.select(source, target)
    bpy.ops.object.mode_set(mode='EDIT')
    out["edit_mode"] = checked_call(bpy.ops.object.ib_transfer_groups)
    out["edit_mode_approximate"] = checked_call(bpy.ops.object.ib_approximate_groups)
    bpy.ops.object.mode_set(mode='OBJECT')

    # Parameters out of range.
    scenes.select(source, target)
    for key, attribute, value in (
        ("k_too_large", "k_source", 100000),
        ("gamma_one", "gamma", 1.0),
        ("sample_ratio_zero", "sample_ratio", 0.0),
    ):
        old = getattr(s, attribute)
        setattr(s, attribute, value)
        out[key] = checked_call(bpy.ops.object.ib_transfer_groups)
        setattr(s, attribute, old)
    s.taus.add().value = 0.0
    out["tau_zero"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.taus.clear()
    s.output_suffix = "_" + "x" * 70
    out["name_too_long"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.output_suffix = "_ib"
    s.map_mode = 'IDENTITY'
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=2, location=(0.0, 3.0, 0.0))
    scenes.select(source, bpy.context.active_object)
    out["identity_count_mismatch"] = checked_call(bpy.ops.object.ib_transfer_groups)

    # Color attribute name taken by a non-color attribute.
    target.data.attributes.new("IB Segments", 'FLOAT', 'POINT')
    s.replace_existing = True
    scenes.select(source, target)
    out["attribute_not_color"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.replace_existing = False

    # Color attribute names Blender refuses: a vertex group's name (an output or an existing one), too long.
    s.replace_existing = False
    scenes.select(source, target)
    target.vertex_groups.new(name="painted")
    for key, name in (("color_name_is_an_output", "top_ib"), ("color_name_is_a_group", "painted"), ("color_name_too_long", "C" * 70)):
        s.color_attribute_name = name
        out[key] = checked_call(bpy.ops.object.ib_transfer_groups)
        out[key + "_approximate"] = checked_call(bpy.ops.object.ib_approximate_groups) if key == "color_name_too_long" else None
    s.color_attribute_name = "IB Segments"

    # A landmark ticked in the chosen list.
    s.group_selection = 'LIST'
    s.group_list.clear()
    s.group_list.add().name = "landmark_north"
    out["landmark_in_list"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.group_list.clear()
    s.group_selection = 'ALL'

    # An output group that exists and is locked, with Replace Existing on.
    locked = target.vertex_groups.new(name="top_ib")
    locked.lock_weight = True
    s.replace_existing = True
    scenes.select(source, target)
    out["locked_output"] = checked_call(bpy.ops.object.ib_transfer_groups)
    s.replace_existing = False
    target.vertex_groups.remove(locked)

    # Two landmark groups of the target marking one vertex.
    s.map_mode, s.use_landmarks, s.use_color_attribute = 'AUTO', True, False
    south = int(np.argmin(scenes.positions(source)[:, 2]))
    scenes.add_group(source, "landmark_twin", np.eye(len(source.data.vertices))[south])
    for name in ("landmark_north", "landmark_twin"):
        scenes.add_group(target, name, np.eye(len(target.data.vertices))[0])
    out["landmarks_on_one_vertex"] = checked_call(bpy.ops.object.ib_transfer_groups)
    for obj, names in ((source, ["landmark_twin"]), (target, ["landmark_north", "landmark_twin"])):
        for name in names:
            obj.vertex_groups.remove(obj.vertex_groups[name])
    s.map_mode, s.use_color_attribute = 'IDENTITY', True

    # The target renamed during a run and another object of the same vertex count given its name.
    bridge = importlib.import_module(f"{MODULE}.operators.bridge")
    common = importlib.import_module(f"{MODULE}.operators.common")
    read = bridge.read_mesh(target, bpy.context.evaluated_depsgraph_get(), False)
    impostor = bpy.data.objects.new("Impostor", target.data.copy())
    bpy.context.scene.collection.objects.link(impostor)
    original_name = target.name
    target.name = "Renamed"
    impostor.name = original_name
    try:
        common.object_again(read.object_name, read.vertex_count, read.pointer)
        out["impostor"] = "accepted"
    except Exception as error:
        out["impostor"] = str(error)
    bpy.data.objects.remove(impostor)
    target.name = original_name

    # A shared mesh: the target is a linked duplicate of the source.
    duplicate = bpy.data.objects.new("Duplicate", source.data)
    bpy.context.scene.collection.objects.link(duplicate)
    scenes.select(source, duplicate)
    out["shared_mesh"] = checked_call(bpy.ops.object.ib_transfer_groups)
    return out


def scenario_undo() -> dict:
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    names = {"source": source.name, "target": target.name}
    out = {"undo_flags": {c: sorted(getattr(bpy.types, c).bl_options) for c in ("OBJECT_OT_ib_transfer_groups", "OBJECT_OT_ib_approximate_groups")}}
    scenes.select(source, target)
    bpy.ops.ed.undo_push(message="scene ready")
    before = scenes.snapshot()
    out["transfer"] = call(bpy.ops.object.ib_transfer_groups, 'EXEC_DEFAULT', True)
    after = scenes.snapshot()
    bpy.ops.ed.undo()
    undone = scenes.snapshot()
    bpy.ops.ed.redo()
    redone = scenes.snapshot()
    out.update(
        changed=after != before,
        undone_equals_before=undone == before,
        redone_equals_after=redone == after,
        target_groups_after=[name for name, _ in after["objects"][names["target"]]["groups"]],
        target_groups_undone=[name for name, _ in undone["objects"][names["target"]]["groups"]],
    )
    scenes.select(bpy.data.objects[names["source"]])
    bpy.ops.ed.undo_push(message="before approximation")
    before = scenes.snapshot()
    out["approximate"] = call(bpy.ops.object.ib_approximate_groups, 'EXEC_DEFAULT', True)
    changed = scenes.snapshot() != before
    bpy.ops.ed.undo()
    out.update(approximate_changed=changed, approximate_undone=scenes.snapshot() == before)
    return out


def registered() -> dict:
    return {
        "scene_property": hasattr(bpy.types.Scene, "ib_settings"),
        "operators": [hasattr(bpy.types, c) for c in ("OBJECT_OT_ib_compute_basis", "OBJECT_OT_ib_transfer_groups")],
        "panel": hasattr(bpy.types, "VIEW3D_PT_ib_main"),
        "load_handlers": sum(getattr(h, "__name__", "") == "clear_on_load" for h in bpy.app.handlers.load_post),
    }


def scenario_reload() -> dict:
    enable()
    out = {"enabled": registered()}
    bpy.ops.preferences.addon_disable(module=MODULE)
    out["disabled"] = registered()
    enable()
    out["enabled_again"] = registered()
    module = sys.modules[MODULE]
    operator_class = bpy.types.OBJECT_OT_ib_transfer_groups
    module.unregister()
    importlib.reload(module)
    module.register()
    out["reloaded"] = registered()
    out["new_classes"] = bpy.types.OBJECT_OT_ib_transfer_groups is not operator_class
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    scenes.select(source, target)
    out["transfer_after_reload"] = call(bpy.ops.object.ib_transfer_groups)
    return out


def scenario_human(render_path: str = "") -> dict:
    """The body parts onto a posed copy whose vertices come in another order: the automatic map is estimated."""
    enable()
    human, posed, names, labels, _ = scenes.human_scene(reindex=True)
    s = settings()
    s.k_source = s.k_target = 30
    s.weight_mode = 'PARTITION'
    scenes.select(human, posed)
    out = {"transfer": call(bpy.ops.object.ib_transfer_groups), "parts": names}
    got = np.stack([scenes.group_weights(posed, n + "_ib") for n in names], axis=1)
    out["accuracy"] = float(np.mean(np.argmax(got, axis=1) == labels))
    out["covered"] = float(np.mean(got.sum(axis=1) > 0))
    out["colors"] = color_summary(posed, "IB Segments", [n + "_ib" for n in names])
    if render_path:
        out["render"] = render(posed, render_path)
    return out


def scenario_pieces() -> dict:
    """A sphere with three beads of its own: a bead's group crosses with the paper's rule and the automatic map."""
    enable()
    vertices, faces, n_body = scenes.sphere_with_beads(3)
    source = scenes.mesh_object("Source", vertices, faces)
    scenes.add_group(source, "cap", np.clip(vertices[:, 2], 0.0, 1.0) * (np.arange(len(vertices)) < n_body))
    scenes.add_group(source, "bead", (np.arange(len(vertices)) >= n_body + 42) & (np.arange(len(vertices)) < n_body + 84))
    copy = scenes.mesh_object("Copy", vertices, faces, location=(4.0, 0.0, 0.0))
    kept = n_body + 84  # the first two beads only: another topology, so the automatic map is spatial
    fewer = scenes.mesh_object("Fewer", vertices[:kept], [f for f in faces if max(f) < kept])
    sphere_settings()
    s = settings()
    s.output_rule = 'IB'
    scenes.select(source, copy)
    out = {"identity": call(bpy.ops.object.ib_transfer_groups)}
    out["identity_bead"] = scenes.group_weights(copy, "bead_ib").tolist()
    s.output_rule = 'HYBRID'
    scenes.select(source, fewer)
    out["auto"] = call(bpy.ops.object.ib_transfer_groups)
    out["auto_bead"] = scenes.group_weights(fewer, "bead_ib").tolist()
    out["n_body"] = n_body
    return out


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


def scenario_panels() -> dict:
    """Draw every panel of the sidebar in each state of its switches."""
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=2)
    scenes.select(source, target)
    module = importlib.import_module(f"{MODULE}.panels.sidebar")
    s = settings()
    log = []
    for selection in ("ALL", "LIST", "FILTER"):
        s.group_selection = selection
        for panel in (module.VIEW3D_PT_ib_main, module.VIEW3D_PT_ib_basis, module.VIEW3D_PT_ib_map, module.VIEW3D_PT_ib_groups):
            holder = type("Holder", (), {"layout": RecordingLayout(log)})()
            panel.draw(holder, bpy.context)
    lists = {}
    bpy.ops.scene.ib_tau_add()
    lists["add_to_empty"] = [round(t.value, 6) for t in s.taus]
    bpy.ops.scene.ib_tau_add()
    lists["add"] = [round(t.value, 6) for t in s.taus]
    s.taus_index = 0
    bpy.ops.scene.ib_tau_remove()
    lists["remove_first"] = [round(t.value, 6) for t in s.taus]
    bpy.ops.scene.ib_taus_reset()
    lists["reset"] = [round(t.value, 6) for t in s.taus]
    s.group_list.add().name = "top"
    s.group_list[0].use = False
    bpy.ops.scene.ib_group_list_load()
    lists["group_list"] = [(item.name, item.use) for item in s.group_list]
    return {
        "lists": lists,
        "drawn": sorted({entry[1] for entry in log}),
        "unknown": sorted({entry[1] for entry in log if not entry[2]}),
        "panels": [hasattr(bpy.types, name) for name in ("VIEW3D_PT_ib_main", "VIEW3D_PT_ib_basis", "VIEW3D_PT_ib_map", "VIEW3D_PT_ib_groups")],
    }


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


def scenario_landmarks(library_path: str) -> dict:
    """Mark Landmark in Object and Edit Mode, its refusals, and a transfer that pairs what it marked."""
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    sphere_settings()
    s = settings()
    out = {"flags": sorted(bpy.types.OBJECT_OT_ib_mark_landmark.bl_options)}
    tip = int(np.argmax(scenes.positions(source)[:, 0]))  # +X: far from both poles

    scenes.select(source, target)
    select_only_vertex(source, tip)
    s.landmark_name = "tip"
    out["object_mode"] = call(bpy.ops.object.ib_mark_landmark)
    out["object_mode_group"] = group_members(source, "landmark_tip")

    # the target in Edit Mode: the selection made there counts, and the mode stays
    scenes.select(target, source)
    select_only_vertex(target, tip + 1)
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='DESELECT')
    bpy.ops.object.mode_set(mode='OBJECT')
    select_only_vertex(target, tip)
    bpy.ops.object.mode_set(mode='EDIT')
    out["edit_mode"] = call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="landmark_tip")
    out["edit_mode_after"] = target.mode
    bpy.ops.object.mode_set(mode='OBJECT')
    out["edit_mode_group"] = group_members(target, "landmark_tip")

    # marked again elsewhere: the group now holds the new vertex alone
    select_only_vertex(target, tip + 2)
    out["again"] = call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="tip")
    out["again_group"] = group_members(target, "landmark_tip")
    select_only_vertex(target, tip)
    call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="tip")

    # refusals, each leaving the scene as it was
    select_only_vertex(target, None)
    out["none_selected"] = checked_call(bpy.ops.object.ib_mark_landmark)
    flags = np.zeros(len(target.data.vertices), dtype=bool)
    flags[[tip, tip + 1]] = True
    target.data.vertices.foreach_set("select", flags)
    out["two_selected"] = checked_call(bpy.ops.object.ib_mark_landmark)
    north = int(np.argmax(scenes.group_weights(target, "landmark_north")))
    select_only_vertex(target, north)
    out["vertex_taken"] = checked_call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="pole")
    select_only_vertex(target, tip + 3)
    out["empty_name"] = checked_call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="  ")
    out["name_too_long"] = checked_call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="x" * 70)
    target.vertex_groups["landmark_tip"].lock_weight = True
    out["locked"] = checked_call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="tip")
    target.vertex_groups["landmark_tip"].lock_weight = False
    bpy.ops.object.empty_add()
    empty = bpy.context.active_object
    out["not_a_mesh"] = checked_call(bpy.ops.object.ib_mark_landmark)
    bpy.data.objects.remove(empty)
    linked = scenes.linked_copy(source, library_path)
    scenes.select(linked)
    out["linked"] = checked_call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', landmark_name="tip")
    bpy.data.objects.remove(linked)

    # the transfer pairs the marked vertices with the others
    scenes.select(source, target)
    s.map_mode, s.use_landmarks, s.use_color_attribute = 'INTRINSIC', True, False
    out["transfer"] = call(bpy.ops.object.ib_transfer_groups)
    # automatic landmarks: a star and a curled copy, the star's arms their extremities
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    import shapes

    points, faces = shapes.star()
    curled, _ = shapes.star(bend=0.1)
    star = scenes.mesh_object("Star", points, faces)
    scenes.add_group(star, "arm", (points[:, 0] > 1.5).astype(float))
    copy = scenes.mesh_object("Curled", curled, faces, location=(8.0, 0.0, 0.0))
    scenes.select(star, copy)
    s.use_landmarks, s.k_source, s.k_target = False, 30, 30
    for flag in ('AUTO', 'OFF'):
        s.automatic_landmarks, s.output_suffix = flag, f"_{flag.lower()}"
        out[f"automatic_{flag}"] = call(bpy.ops.object.ib_transfer_groups)
    s.automatic_landmarks, s.both_directions, s.output_suffix = 'AUTO', 'OFF', "_one_way"
    out["one_way"] = call(bpy.ops.object.ib_transfer_groups)
    s.both_directions = 'AUTO'
    s.swap_sides, s.output_suffix = True, "_swapped"
    out["swapped"] = call(bpy.ops.object.ib_transfer_groups)
    s.swap_sides = False

    # undo removes a new landmark group
    scenes.select(source)
    select_only_vertex(source, tip + 3)
    before = sorted(g.name for g in source.vertex_groups)
    bpy.ops.ed.undo_push(message="before")
    out["undo_mark"] = call(bpy.ops.object.ib_mark_landmark, 'EXEC_DEFAULT', True, landmark_name="spare")
    bpy.ops.ed.undo()
    out["undone"] = sorted(g.name for g in bpy.data.objects["Source"].vertex_groups) == before
    # (undo replaces the scene's data: no reference from before it is used again)

    return out


def batch_call(good, bad, suffix: str) -> dict:
    """Transfer to a good and a bad target: the result, which groups each got, and whether the bad one changed."""
    before = [(g.name, g.index) for g in bad.vertex_groups], len(bad.data.attributes)
    out = call(bpy.ops.object.ib_transfer_groups)
    out["good_groups"] = sorted(g.name for g in good.vertex_groups if g.name.endswith(suffix))
    out["bad_unchanged"] = ([(g.name, g.index) for g in bad.vertex_groups], len(bad.data.attributes)) == before
    return out


def scenario_batch() -> dict:
    """Several targets with one bad among them; the warnings a finished transfer reports; a real transfer run the
    UI way (worker thread, modal timer), once to the end and once cancelled with Esc."""
    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    bpy.data.objects.remove(bpy.data.objects["Target2"])
    sphere_settings()
    s = settings()
    out = {}

    # One target of two is bad: found while reading the selection (no faces), or only in the computation
    # (fewer vertices than k); either way the message names it, the bad target is skipped, the good one done.
    points = scenes.mesh_object("Points", np.random.default_rng(0).normal(size=(20, 3)), [])
    scenes.select(source, target, points)
    s.output_suffix = "_reading"
    out["bad_at_reading"] = batch_call(target, points, "_reading")
    bpy.data.objects.remove(points)
    small_co, small_faces = scenes.icosphere(1)  # 12 vertices: k = 45 must be smaller than a mesh's vertex count
    small = scenes.mesh_object("Small", small_co, small_faces.tolist(), location=(0.0, 4.0, 0.0))
    s.k_source = s.k_target = 45
    s.map_mode = 'SPATIAL'  # a mode asked for: the core checks k before any map is estimated
    s.output_suffix = "_computation"
    scenes.select(source, target, small)
    out["bad_in_computation"] = batch_call(target, small, "_computation")
    bpy.data.objects.remove(small)
    sphere_settings()
    s.output_suffix = "_ib"
    out["batch_names"] = {"good": target.name, "at_reading": "Points", "in_computation": "Small"}

    # Warnings: a spatial map onto a sphere far from the source (closest points mean little there); a
    # one-vertex group at a high price comes out empty.
    far_co, far_faces = scenes.icosphere(3)
    far = scenes.mesh_object("Far", far_co, far_faces.tolist(), location=(0.0, 0.0, 6.0))
    s.map_mode, s.output_suffix, s.use_color_attribute = 'SPATIAL', "_far", False
    scenes.select(source, far)
    out["apart"] = call(bpy.ops.object.ib_transfer_groups)
    bpy.data.objects.remove(far)
    speck = np.zeros(len(source.data.vertices))
    speck[0] = 1.0
    scenes.add_group(source, "speck", speck)
    s.map_mode, s.output_rule, s.rho, s.output_suffix = 'IDENTITY', 'IB', 1e9, "_costly"
    scenes.select(source, target)
    out["empty_group"] = call(bpy.ops.object.ib_transfer_groups)
    source.vertex_groups.remove(source.vertex_groups["speck"])
    s.output_rule, s.rho, s.output_suffix, s.use_color_attribute = 'HYBRID', 0.75, "_ib", True

    # The real transfer through the UI path: the paper's rule through an intrinsic map, so the worker has
    # seconds of work to be cancelled in.
    s.map_mode, s.output_rule, s.output_suffix = 'INTRINSIC', 'IB', "_ui"
    scenes.select(source, target)
    out["modal"] = real_modal_runs()
    out["modal_groups"] = sorted(g.name for g in target.vertex_groups if g.name.endswith("_ui"))
    return out


def real_modal_runs() -> dict:
    """``object.ib_transfer_groups``'s own prepare and plan, driven through invoke → modal with stand-in window events."""
    import threading
    from types import SimpleNamespace

    jobs = importlib.import_module(f"{MODULE}.operators.jobs")
    transfer = importlib.import_module(f"{MODULE}.operators.transfer")
    main_thread = threading.get_ident()

    class Watched(jobs.Plan):
        """The operator's real plan, noting which thread computes and which applies."""

        def __init__(self, plan):
            self.plan, self.compute_thread, self.apply_thread = plan, None, None

        def compute(self, progress):
            self.compute_thread = threading.get_ident()
            return self.plan.compute(progress)

        def apply(self, context, outcome):
            self.apply_thread = threading.get_ident()
            return self.plan.apply(context, outcome)

    class Runner(jobs.JobOperator):
        bl_idname = transfer.OBJECT_OT_ib_transfer_groups.bl_idname
        bl_label = transfer.OBJECT_OT_ib_transfer_groups.bl_label

        #: The real operator's own properties (``source``, ``collection``) for a call given none.
        source = collection = ""
        target_input = transfer.OBJECT_OT_ib_transfer_groups.target_input

        def __init__(self):
            self.reports = []
            self.watched = None

        def __getattr__(self, name):
            # the real operator's properties mirror the scene's settings: a call given none takes the scene's
            return getattr(bpy.context.scene.ib_settings, name)

        def report(self, level, message):
            self.reports.append((sorted(level)[0], message))

        def prepare(self, context):
            self.watched = Watched(transfer.OBJECT_OT_ib_transfer_groups.prepare(self, context))
            return self.watched

    def drive(cancel_after: int | None):
        status = []
        real = bpy.context
        context = SimpleNamespace(
            window="window", window_manager=FakeWindowManager(), workspace=FakeWorkspace(status),
            active_object=real.active_object, selected_objects=list(real.selected_objects), scene=real.scene,
            evaluated_depsgraph_get=real.evaluated_depsgraph_get, screen=getattr(real, "screen", None),
        )
        before = scenes.snapshot()
        runner = Runner()
        first = runner.invoke(context, SimpleNamespace(type="NONE", value="NOTHING"))
        busy_while_running = jobs.busy()
        result, ticks = (None if first == {'RUNNING_MODAL'} else first), 0
        while result is None or result == {'PASS_THROUGH'}:
            ticks += 1
            time.sleep(0.05)
            event = "ESC" if cancel_after is not None and ticks > cancel_after else "TIMER"
            result = runner.modal(context, SimpleNamespace(type=event, value="PRESS"))
            if ticks > 2400:
                break
        job = runner._job
        if job is not None:
            job.thread.join(120)  # a cancelled worker stops at its next progress report
        return {
            "invoke": sorted(first),
            "busy_while_running": busy_while_running,
            "busy_after": jobs.busy(),
            "result": sorted(result),
            "reports": runner.reports,
            "worker_error": type(job.error).__name__ if job is not None and job.error is not None else None,
            "worker_stopped": job is not None and not job.thread.is_alive(),
            "calls": [c for c in context.window_manager.calls if not c.startswith("progress ")],
            "progress_updates": sum(c.startswith("progress ") for c in context.window_manager.calls),
            "compute_on_worker": runner.watched is not None and runner.watched.compute_thread not in (None, main_thread),
            "apply_on_main": runner.watched is not None and runner.watched.apply_thread == main_thread,
            "unchanged": scenes.snapshot() == before,
            "last_report": json.loads(context.window_manager.ib_last_report)["result"],
        }

    original = jobs.runs_synchronously
    jobs.runs_synchronously = lambda context: False
    try:
        return {"cancelled": drive(2), "completed": drive(None)}
    finally:
        jobs.runs_synchronously = original


def scenario_readme(script_path: str) -> dict:
    """The README's Blender example as written, on a scene with its ``Body`` (groups, landmarks) and ``Scan`` (a bent copy)."""
    import contextlib
    import io

    enable()
    source, target, _ = scenes.sphere_scene(subdivisions=3)
    bpy.data.objects.remove(bpy.data.objects["Target2"])
    source.name, target.name = "Body", "Scan"
    sphere_settings()
    bpy.context.view_layer.update()  # as in a file opened with the objects in it: the view layer lists them
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        exec(compile(Path(script_path).read_text(), script_path, "exec"), {})
    report = json.loads(bpy.context.window_manager.ib_last_report)
    return {
        "result": report["result"],
        "printed": printed.getvalue().strip().splitlines()[-1],  # the script's print; Blender echoes its reports before it
        "scan_groups": [g.name for g in target.vertex_groups],
        "correlation": {g: correlation(scenes.group_weights(source, g), scenes.group_weights(target, g + "_ib")) for g in GROUPS},
    }


SCENARIOS = {
    "readme": scenario_readme,
    "batch": scenario_batch,
    "landmarks": scenario_landmarks,
    "panels": scenario_panels,
    "install": scenario_install,
    "operators": scenario_operators,
    "failures": scenario_failures,
    "undo": scenario_undo,
    "reload": scenario_reload,
    "human": scenario_human,
    "pieces": scenario_pieces,
    "rigging": lambda: __import__("rigging").scenario_rigging(enable, settings, call),
    "panel": lambda *args: importlib.import_module("panel").run(*args),
}


if __name__ == "__main__":
    name, *arguments = sys.argv[1:]
    payload = SCENARIOS[name](*arguments)
    print("IB_RESULT " + json.dumps(payload, default=str), flush=True)
