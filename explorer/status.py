"""The explorer's status line (explorer/app.py's Explorer inherits it): what is on screen and what is being computed,
with progress on every wait, and the moment the page is ready.

* Progress. Every background job the user waits for (a case, a model, a root locus, the direct reference response:
  WAIT_KINDS) is timed from its submission (it may wait behind another job): once the wait has lasted SHOW_AFTER
  seconds the status line shows its elapsed time, renewed every
  HEARTBEAT seconds, with whatever the job reports itself (Newton steps, the tuning's passes, the eigenmodes
  converged, direct solves k/n), and the progress bar is shown. ``status_log`` keeps what the line showed and when
  (the tests check that no wait goes unreported for more than HEARTBEAT seconds).
* Ready. ``page_ready`` is set, and the command line's progress callback told "ready", only when the page can be
  used: the case computed and its model on screen with the readouts, the flutter point of its root locus included
  (a provisional model shown while the shift is tuned does not count). ``ready_seconds`` is the time from the start
  of the explorer. Each later case says "ready" again when its model is on screen.
"""
from __future__ import annotations

import collections
import math
import threading
import time
from typing import Callable

from .analysis import METHODS

__all__ = ["StatusMixin", "WAIT_KINDS", "SHOW_AFTER", "HEARTBEAT"]

WAIT_KINDS = ("case", "model", "locus", "direct")  # background jobs the page waits for (not the prefetch)
SHOW_AFTER = 2.0  # seconds of a wait after which its elapsed time is shown
HEARTBEAT = 1.0  # seconds between renewals of the status line during a wait


class StatusMixin:
    """The status line, the wait timer and readiness (module docstring). Needs ``status_md``, ``progress_bar``,
    ``worker`` and ``_extra_progress`` (the command line's progress callback or None) of the Explorer."""

    def _init_status(self) -> None:
        self.status = "starting"
        self.status_log: collections.deque = collections.deque(maxlen=5000)  # (time.monotonic(), text shown)
        self.page_ready = threading.Event()
        self.ready_seconds = math.nan  # seconds from the start to the first ready page
        self._t_start = time.monotonic()
        self._ready_for = None  # the Analysis whose model was last reported ready
        self._running: tuple[str, float] | None = None  # (kind, monotonic start) of the job running
        self._submitted: dict[str, float] = {}  # kind -> monotonic time its pending job was first submitted
        self._status_base = "starting"
        self._status_lock = threading.Lock()
        self._status_stop = threading.Event()
        self._status_thread = threading.Thread(target=self._heartbeat, name="explorer-status", daemon=True)
        self._status_thread.start()

    def _stop_status(self) -> None:
        self._status_stop.set()
        if self._status_thread.is_alive():
            self._status_thread.join(timeout=2)

    def _set_status(self, text: str) -> None:
        """Set the status line (the elapsed time of a wait is added to it)."""
        with self._status_lock:
            self._status_base = text
            self._render_status()

    def _status_text(self, what: str) -> str:
        """``what`` is being done, and what is on screen (the case, and the method, states and shift of the model)."""
        an, view = self.analysis, self.view
        shown = an.spec.describe() if an is not None else "nothing yet"
        model = ""
        if view is not None:
            s = view.model.shift
            model = (f"; {METHODS[view.spec.method]}, {view.n_states} states, shift {s.real:.4g}{s.imag:+.4g}j"
                     + (" (tuned)" if view.spec.tuned else ""))
        return f"{what}. On screen: {shown}{model}"

    def _render_status(self) -> None:
        text = self._status_base
        t0 = self._wait_started()
        if t0 is not None and time.monotonic() - t0 >= SHOW_AFTER:
            text = f"{text} [{time.monotonic() - t0:.0f} s]"
        self.status = text
        self.status_md.content = f"**Status:** {text}"
        self.status_log.append((time.monotonic(), text))

    def _heartbeat(self) -> None:
        while not self._status_stop.wait(HEARTBEAT / 2):
            t0 = self._wait_started()
            if t0 is None or time.monotonic() - t0 < SHOW_AFTER:
                continue
            with self._status_lock:
                last = self.status_log[-1][0] if self.status_log else 0.0
                if time.monotonic() - last >= HEARTBEAT / 2:
                    self._render_status()
            if not self.progress_bar.visible:
                self.progress_bar.visible = True

    def _submit(self, kind: str, fn: Callable[[], None]) -> None:
        """Queue a job on the background worker (latest wins per kind), timed while it runs."""
        def timed():
            with self.worker._cv:  # the wait for this job began when it was submitted
                self._running = (kind, self._submitted.pop(kind, time.monotonic()))
            try:
                fn()
            finally:
                self._running = None
                with self._status_lock:
                    self._render_status()  # without the elapsed time
                if not self.waiting() and self.progress_bar.visible:  # no wait left: no progress bar
                    self.progress_bar.visible = False

        with self.worker._cv:  # a job of this kind already pending is replaced: the wait goes on
            if kind not in self.worker._pending:
                self._submitted[kind] = time.monotonic()
            self.worker.submit(kind, timed)

    def _wait_started(self) -> float | None:
        """When the page's present wait began (the earliest WAIT_KINDS job running or pending), None if none."""
        starts = []
        run = self._running
        if run is not None and run[0] in WAIT_KINDS:
            starts.append(run[1])
        with self.worker._cv:
            starts += [self._submitted.get(k, time.monotonic()) for k in self.worker._pending if k in WAIT_KINDS]
        return min(starts) if starts else None

    def waiting(self) -> bool:
        """Whether the page is waiting for a background job (WAIT_KINDS, running or pending)."""
        return self._wait_started() is not None

    def _mark_ready(self, an) -> None:
        """The model of the case ``an`` is on screen with its readouts and flutter point: the page is ready."""
        if self._ready_for is an:
            return
        self._ready_for = an
        if not self.page_ready.is_set():
            self.ready_seconds = time.monotonic() - self._t_start
            self.page_ready.set()
        if self._extra_progress is not None:
            self._extra_progress("ready: the page shows the case, its model and its flutter point", 1.0)

    def wait_ready(self, timeout: float = 120.0) -> bool:
        """Wait until the page is ready (module docstring); whether it became so within ``timeout`` seconds."""
        return self.page_ready.wait(timeout)
