"""What every Blender scenario shares: the installed extension, operator calls, summaries of groups and colors,
and :class:`Checks`, which runs a scenario's assertions in the Blender process."""

from __future__ import annotations

import importlib
import json
import time
import traceback

import bpy
import numpy as np

import scenes

PACKAGE = "indicator_basis_transfer"
MODULE = f"bl_ext.user_default.{PACKAGE}"

GROUPS = ["top", "bottom", "side", "band"]
OUTPUTS = [g + "_ib" for g in GROUPS]


class Checks:
    """A scenario's checks, each a function run where it is defined (``@checks``), named after the behaviour
    it asserts. A failed assertion is recorded with its traceback, and the scenario goes on to the next check;
    :meth:`payload` is what the ``IB_RESULT`` line carries: ``{"checks": {name: None | message}}``."""

    def __init__(self):
        self.outcomes: dict[str, str | None] = {}

    def run(self, name: str, function, *args) -> None:
        if name in self.outcomes:
            raise ValueError(f"check {name!r} twice")
        try:
            function(*args)
        except Exception:
            self.outcomes[name] = traceback.format_exc(limit=-3)
        else:
            self.outcomes[name] = None

    def __call__(self, function):
        self.run(function.__name__, function)
        return function

    def payload(self) -> dict:
        return {"checks": self.outcomes}


def enable() -> None:
    bpy.ops.preferences.addon_enable(module=MODULE)


def core(name: str):
    """A module of the installed extension's core (``ib_addon``)."""
    return importlib.import_module(f"{MODULE}.ib_addon.{name}")


def extension(name: str):
    """A module of the installed extension's Blender layer (``operators.jobs``, ...)."""
    return importlib.import_module(f"{MODULE}.{name}")


def settings():
    return bpy.context.scene.ib_settings


def sphere_settings() -> None:
    s = settings()
    s.k_source = 30
    s.k_target = 30
    s.sample_ratio = 0.1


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


def reported_call(operator, *args, **properties) -> dict:
    """:func:`call`, with ``reports``: each ``(level, message)`` the operator passed to ``self.report``, as
    Blender in background mode prints them (``Warning: message``) on the process's standard output, which is
    read from a file for the call."""
    import ctypes
    import os
    import sys
    import tempfile

    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    libc.fflush(None)
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as printed:
        os.dup2(printed.fileno(), 1)
        try:
            out = call(operator, *args, **properties)
        finally:
            sys.stdout.flush()
            libc.fflush(None)
            os.dup2(saved, 1)
            os.close(saved)
        printed.seek(0)
        lines = printed.read().decode("utf-8", "replace").splitlines()
    levels = {"Info": "INFO", "Warning": "WARNING", "Error": "ERROR"}
    out["reports"] = [(levels[line.split(": ", 1)[0]], line.split(": ", 1)[1]) for line in lines
                      if line.split(": ", 1)[0] in levels and ": " in line]
    return out


def checked_call(operator, *args, **properties) -> dict:
    """A call whose scene must stay unchanged (for failures): ``unchanged`` compares snapshots before and after."""
    before = scenes.snapshot()
    out = call(operator, *args, **properties)
    out["unchanged"] = scenes.snapshot() == before
    return out


def assert_finished(out: dict) -> None:
    assert out["result"] == ["FINISHED"], out["error"]
    assert out["report"]["result"] == "FINISHED", out["report"]


def assert_refused(out: dict, message: str, recorded: bool = True) -> None:
    """A call refused with an error naming ``message``, the scene as it was; ``recorded``: the operator ran and
    recorded its refusal (else ``poll`` refused it, with ``message`` as the poll message)."""
    assert out["result"] == ["CANCELLED"], out
    if recorded:
        assert out["report"] is not None and out["report"]["result"] == "CANCELLED", out["report"]
    assert message in out["error"], out["error"]
    assert out["unchanged"], "the scene changed"


def warnings_of(out: dict, target: str) -> list[str]:
    """The WARNING lines a finished transfer reported for ``target``."""
    return [line for line in out["report"]["messages"] if line.startswith(f"Warning ({target}): ")]


def warning_naming(out: dict, target: str, phrase: str) -> str:
    """The one warning line of ``target`` that contains ``phrase``; reported at WARNING level when the call
    recorded its reports (:func:`reported_call`)."""
    lines = [line for line in warnings_of(out, target) if phrase in line]
    assert len(lines) == 1, (phrase, out["report"]["messages"])
    if "reports" in out:
        assert ('WARNING', lines[0]) in out["reports"], out["reports"]
    return lines[0]


def weights_summary(obj, names) -> dict:
    out = {}
    for name in names:
        if obj.vertex_groups.get(name) is None:
            out[name] = None
            continue
        w = scenes.group_weights(obj, name)
        out[name] = {"min": float(w.min()), "max": float(w.max()), "sum": float(w.sum())}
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


def group_names_ending(obj, suffix: str) -> list[str]:
    return sorted(g.name for g in obj.vertex_groups if g.name.endswith(suffix))
