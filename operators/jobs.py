"""Running an operator's computation: at once in scripts, on a worker thread in the UI.

An operator built on :class:`JobOperator` does three things in order:

1. ``prepare(context)`` reads everything it needs from Blender into a
   :class:`Plan` (and raises ``InputError`` for bad input);
2. ``plan.compute(progress)`` does the numerical work with the core and
   never touches ``bpy``;
3. ``plan.apply(context, outcome)`` checks that the objects are still as
   they were and only then writes to the scene.

A failure in any step leaves the scene unchanged. ``execute`` (scripts,
background mode) runs the steps one after another. ``invoke`` (buttons and
menus in the UI) runs step 2 on a worker thread while a modal timer shows
progress; Esc cancels.
"""

from __future__ import annotations

import json
import threading
from typing import Callable

import bpy

from ..ib_addon import InputError

Progress = Callable[[str, float], None]


class JobCancelled(Exception):
    """Raised inside a worker's progress callback once the user cancelled."""


class Plan:
    """Inputs read from Blender and the steps that follow; see the module docstring."""

    def compute(self, progress: Progress):
        raise NotImplementedError

    def apply(self, context, outcome) -> tuple[list, dict]:
        """Write the outcome; returns report lines (text, or ``(level, text)``) and a JSON-ready summary."""
        raise NotImplementedError


def ignore_progress(_stage: str, _fraction: float) -> None:
    return None


class Job:
    """A plan's computation on a daemon thread, with progress and cancellation."""

    def __init__(self, plan: Plan):
        self.plan = plan
        self.stage = "starting"
        self.fraction = 0.0
        self.outcome = None
        self.error: BaseException | None = None
        self.cancel_requested = threading.Event()
        self.thread = threading.Thread(target=self.run, name="indicator-basis-job", daemon=True)

    def progress(self, stage: str, fraction: float) -> None:
        if self.cancel_requested.is_set():
            raise JobCancelled()
        self.stage, self.fraction = stage, min(max(fraction, 0.0), 1.0)

    def run(self) -> None:
        try:
            self.outcome = self.plan.compute(self.progress)
        except BaseException as error:  # handed to the main thread, which reports it
            self.error = error

    def start(self) -> None:
        self.thread.start()

    @property
    def finished(self) -> bool:
        return not self.thread.is_alive()


_running: list[Job] = []


def busy() -> bool:
    """True while a job started from the UI is running (one at a time)."""
    return bool(_running)


def runs_synchronously(context) -> bool:
    """Background mode and calls without a window compute at once, on the calling thread."""
    return bpy.app.background or context.window is None


def error_message(error: BaseException) -> str:
    if isinstance(error, InputError):
        return str(error)
    return f"computation failed ({type(error).__name__}: {error})"


def record_report(context, operator: str, result: str, lines: list[str], details: dict) -> None:
    """``window_manager.ib_last_report``: the operator's outcome as JSON, for scripts and tests."""
    context.window_manager.ib_last_report = json.dumps(
        {"operator": operator, "result": result, "messages": lines, "details": details}
    )


class JobOperator:
    """Mix-in for operators that follow prepare → compute → apply."""

    _job: Job | None = None
    _timer = None

    @classmethod
    def ready(cls, has_input: bool, hint: str) -> bool:
        """Shared ``poll``: no other run going, and the operator's input present (else ``hint``)."""
        if busy():
            cls.poll_message_set("An Indicator Basis computation is running")
            return False
        if not has_input:
            cls.poll_message_set(hint)
            return False
        return True

    def prepare(self, context) -> Plan:
        raise NotImplementedError

    # Outcome and reports.

    def record(self, context, result: str, lines: list[str], details: dict) -> None:
        record_report(context, self.bl_idname, result, lines, details)

    def fail(self, context, message: str, level: str = 'ERROR') -> set[str]:
        self.report({level}, message)
        self.record(context, "CANCELLED", [message], {})
        return {'CANCELLED'}

    def finish(self, context, plan: Plan, outcome) -> set[str]:
        try:
            lines, details = plan.apply(context, outcome)
        except InputError as error:
            return self.fail(context, str(error))
        except Exception as error:  # never a traceback in the user's face
            return self.fail(
                context, f"writing the results failed ({type(error).__name__}: {error}); Edit > Undo removes any part written"
            )
        levels = [line if isinstance(line, tuple) else ('WARNING' if line.startswith("Warning") else 'INFO', line) for line in lines]
        for level, line in levels:
            self.report({level}, line)
        self.record(context, "FINISHED", [line for _level, line in levels], details)
        return {'FINISHED'}

    # Synchronous run.

    def execute(self, context):
        try:
            plan = self.prepare(context)
            outcome = plan.compute(ignore_progress)
        except Exception as error:
            return self.fail(context, error_message(error))
        return self.finish(context, plan, outcome)

    # Run on a worker thread with a modal timer.

    def invoke(self, context, event):
        if runs_synchronously(context):
            return self.execute(context)
        try:
            plan = self.prepare(context)
        except Exception as error:
            return self.fail(context, error_message(error))
        self._job = Job(plan)
        _running.append(self._job)
        self._job.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        wm.progress_begin(0, 100)
        self.show_status(context)
        return {'RUNNING_MODAL'}

    def show_status(self, context) -> None:
        job = self._job
        percent = int(round(job.fraction * 100))
        context.window_manager.progress_update(percent)
        if context.workspace is not None:
            context.workspace.status_text_set(f"{self.bl_label}: {job.stage} ({percent}%), Esc to cancel")

    def stop(self, context) -> None:
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)
        if self._job in _running:
            _running.remove(self._job)

    def modal(self, context, event):
        job = self._job
        if event.type == 'ESC' and event.value == 'PRESS':
            job.cancel_requested.set()
            self.stop(context)
            return self.fail(context, f"{self.bl_label} cancelled; nothing was changed", 'WARNING')
        if event.type == 'TIMER':
            if not job.finished:
                self.show_status(context)
                return {'PASS_THROUGH'}
            self.stop(context)
            if job.error is not None:
                return self.fail(context, error_message(job.error))
            return self.finish(context, job.plan, job.outcome)
        return {'PASS_THROUGH'}

    def cancel(self, context):
        """Blender ends the modal run (for example when the file is closed)."""
        if self._job is not None:
            self._job.cancel_requested.set()
        self.stop(context)
