"""The UI path of a transfer: a worker thread computes, a modal timer polls it, the main thread writes; Esc cancels.

Blender in background mode has no window, so the window manager and the events are stand-ins that record what
the operator asks of them; the plans are the operator's own, or a plan of timed steps for the runner itself."""

from __future__ import annotations

import json
import threading
import time
from types import SimpleNamespace

import bpy

import scenes
from common import Checks, extension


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


CALLS = ["timer_add", "modal_handler", "progress_begin", "timer_remove", "progress_end"]


def check_worker_jobs(check: Checks) -> None:
    """The worker-thread runner: progress, completion and cancellation of a plan of timed steps."""
    jobs = extension("operators.jobs")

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

    @check
    def worker_jobs_finish_and_cancel():
        assert [finished.finished, finished.outcome, finished.error] == [True, "done", None]
        assert abs(finished.fraction - 49 / 50) < 1e-9, finished.fraction
        assert cancelled.finished and cancelled.outcome is None
        assert type(cancelled.error).__name__ == "JobCancelled" and cancelled.fraction < 1.0

    runs = step_runs(jobs)

    @check
    def ui_runs_on_a_worker_thread_and_writes_on_the_main_thread():
        done = runs["completed"]
        assert done["invoke"] == ["RUNNING_MODAL"] and done["busy_while_running"] and not done["busy_after"]
        assert done["result"] == ["FINISHED"] and done["last_report"] == "FINISHED"
        assert done["compute_on_worker"] and done["apply_on_main"]
        assert not done["poll_while_running"] and done["poll_after"]  # one run at a time
        assert done["calls"] == CALLS, done["calls"]
        assert done["progress_updates"] >= 2 and done["status_shown"] and done["status_cleared"]
        assert done["reports"] == [("INFO", "applied outcome")], done["reports"]

    @check
    def esc_cancels_the_ui_run_without_applying():
        cancelled = runs["cancelled"]
        assert cancelled["result"] == ["CANCELLED"] and cancelled["last_report"] == "CANCELLED"
        assert not cancelled["apply_on_main"]  # apply never ran
        assert cancelled["reports"][0][0] == "WARNING" and "cancelled" in cancelled["reports"][0][1]
        assert cancelled["calls"][-2:] == ["timer_remove", "progress_end"] and not cancelled["busy_after"]


def step_runs(jobs) -> dict:
    """The UI path (invoke → worker thread → modal timer → apply), driven with stand-in context and events."""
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


def check_real_modal_runs(check: Checks, target) -> None:
    """``object.ib_transfer_groups``'s own prepare and plan through invoke → modal: cancelled with Esc, then to the end.

    The scene's settings must give the worker seconds of work (the paper's rule through an intrinsic map)."""
    runs = real_modal_runs()

    @check
    def esc_cancels_a_real_transfer_and_leaves_the_scene_as_it_was():
        cancelled = runs["cancelled"]
        assert cancelled["invoke"] == ["RUNNING_MODAL"] and cancelled["busy_while_running"]
        assert cancelled["result"] == ["CANCELLED"] and cancelled["last_report"] == "CANCELLED"
        assert cancelled["reports"][0][0] == "WARNING", cancelled["reports"]
        assert "cancelled; nothing was changed" in cancelled["reports"][0][1], cancelled["reports"]
        assert cancelled["worker_stopped"] and cancelled["worker_error"] == "JobCancelled", cancelled  # the worker stopped itself
        assert cancelled["compute_on_worker"] and not cancelled["apply_on_main"] and cancelled["unchanged"]
        assert cancelled["calls"][-2:] == ["timer_remove", "progress_end"] and not cancelled["busy_after"]

    @check
    def a_real_transfer_runs_on_a_worker_and_writes_on_the_main_thread():
        done = runs["completed"]
        assert done["invoke"] == ["RUNNING_MODAL"] and done["busy_while_running"] and not done["busy_after"]
        assert done["result"] == ["FINISHED"] and done["last_report"] == "FINISHED"
        assert done["compute_on_worker"] and done["apply_on_main"] and not done["unchanged"]
        assert done["calls"] == CALLS, done["calls"]
        assert done["progress_updates"] >= 2
        suffix = bpy.context.scene.ib_settings.output_suffix
        assert sorted(g.name for g in target.vertex_groups if g.name.endswith(suffix)) == sorted(
            g + suffix for g in ("top", "bottom", "side", "band"))
        assert any(level == "INFO" and "matched by shape" in message for level, message in done["reports"]), done["reports"]


def real_modal_runs() -> dict:
    """``object.ib_transfer_groups``'s own prepare and plan, driven through invoke → modal with stand-in window events."""
    jobs = extension("operators.jobs")
    transfer = extension("operators.transfer")
    main_thread = threading.get_ident()

    class Watched(jobs.Plan):
        """The operator's real plan, noting which thread computes and which applies.

        With ``hold`` (an event), each of the worker's progress reports first waits for it: the driver sets it
        once it has sent Esc, so the worker is still at work when Esc comes, however fast the machine."""

        def __init__(self, plan, hold=None):
            self.plan, self.compute_thread, self.apply_thread, self.hold = plan, None, None, hold

        def compute(self, progress):
            self.compute_thread = threading.get_ident()
            if self.hold is None:
                return self.plan.compute(progress)

            def held(stage, fraction):
                self.hold.wait(120)
                progress(stage, fraction)

            return self.plan.compute(held)

        def apply(self, context, outcome):
            self.apply_thread = threading.get_ident()
            return self.plan.apply(context, outcome)

    class Runner(jobs.JobOperator):
        bl_idname = transfer.OBJECT_OT_ib_transfer_groups.bl_idname
        bl_label = transfer.OBJECT_OT_ib_transfer_groups.bl_label

        #: The real operator's own properties (``source``, ``collection``) for a call given none.
        source = collection = ""
        target_input = transfer.OBJECT_OT_ib_transfer_groups.target_input

        def __init__(self, hold=None):
            self.reports = []
            self.watched = None
            self.hold = hold

        def __getattr__(self, name):
            # the real operator's properties mirror the scene's settings: a call given none takes the scene's
            return getattr(bpy.context.scene.ib_settings, name)

        def report(self, level, message):
            self.reports.append((sorted(level)[0], message))

        def prepare(self, context):
            self.watched = Watched(transfer.OBJECT_OT_ib_transfer_groups.prepare(self, context), self.hold)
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
        hold = threading.Event() if cancel_after is not None else None  # the worker waits for Esc at its reports
        runner = Runner(hold)
        first = runner.invoke(context, SimpleNamespace(type="NONE", value="NOTHING"))
        busy_while_running = jobs.busy()
        result, ticks = (None if first == {'RUNNING_MODAL'} else first), 0
        while result is None or result == {'PASS_THROUGH'}:
            ticks += 1
            time.sleep(0.05)
            event = "ESC" if cancel_after is not None and ticks > cancel_after else "TIMER"
            result = runner.modal(context, SimpleNamespace(type=event, value="PRESS"))
            if event == "ESC":
                hold.set()
            if ticks > 2400:
                break
        if hold is not None:
            hold.set()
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
